"""A child's CPU seconds are its own, even when another thread's child ends while it runs."""

import sys
import threading
import time

from decks.run import run_measured

WORK = [sys.executable, "-c", "s = 0\nfor i in range(12_000_000): s += i"]


def test_a_child_is_charged_only_its_own_cpu():
    _, _, solo = run_measured(WORK, ".", None)
    out = {}

    def other():
        out["other"] = run_measured(WORK, ".", None)[2]
    t = threading.Thread(target=other)
    t.start()
    time.sleep(0.05)  # the other child starts first and ends while ours runs
    status, _, ours = run_measured([sys.executable, "-c", "s = 0\nfor i in range(24_000_000): s += i"], ".", None)
    t.join()
    assert status == 0 and out["other"] > 0.3 * solo
    # twice the work of `solo`: about 2 solo; with RUSAGE_CHILDREN-style accounting it would be about 3
    assert 1.5 * solo < ours < 2.6 * solo, (solo, ours, out["other"])
