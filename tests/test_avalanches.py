import numpy as np
import pandas as pd
import pytest

from runfiles.avalanches import SequenceError, assign_crossings, avalanche_table, run_table
from runfiles.parsers import read_events, read_exits

from conftest import TINY_RUN


def events(rows):
    return pd.DataFrame([(k, i, t, n, 1.0, r) for k, i, t, n, r in rows],
                        columns=["kind", "index", "time", "exits", "vmax", "reason"])


OPEN = [("relaxed", 0, 0.5, 0, ""), ("open", 0, 0.5, 0, "")]


def test_real_run():
    tab = run_table(TINY_RUN)
    ev = read_events(TINY_RUN / "events.txt")
    jams = ev[ev.kind == "jam"].exits.to_numpy()
    assert list(tab["size"]) == list(np.diff(jams))
    assert list(tab["index"]) == [1, 2, 3, 4]
    assert (tab.R == 2.8).all() and (tab.seed == 1).all()
    assert (tab.end > tab.start).all()


def test_no_tap_means_no_avalanche():
    ev = events(OPEN + [("jam", 1, 2.0, 40, ""), ("end", 1, 2.0, 40, "done")])
    assert len(avalanche_table(ev, 3.6, 1)) == 0


def test_run_that_never_jams_has_no_avalanche():
    ev = events(OPEN + [("end", 0, 99.0, 5000, "max_time")])
    assert len(avalanche_table(ev, 3.6, 1)) == 0


def test_first_discharge_is_excluded_and_trailing_flow_is_dropped():
    ev = events(OPEN + [("jam", 1, 2.0, 40, ""), ("tap", 1, 2.0, 40, ""), ("tapend", 1, 2.06, 41, ""),
                        ("jam", 2, 3.0, 90, ""), ("tap", 2, 3.0, 90, ""), ("tapend", 2, 3.06, 90, ""),
                        ("end", 2, 9.0, 400, "max_time")])
    tab = avalanche_table(ev, 3.6, 1)
    assert list(tab["size"]) == [50]  # 40 of the first discharge and the 310 unfinished ones are not counted
    assert tab.start.iloc[0] == 2.0 and tab.end.iloc[0] == 3.0


def test_runs_of_null_avalanches_are_kept():
    rows = OPEN + [("jam", 1, 1.0, 10, "")]
    exits = [10, 10, 10, 25, 25, 30]
    for k, n in enumerate(exits[1:], start=1):
        rows += [("tap", k, k, exits[k - 1], ""), ("tapend", k, k + 0.06, exits[k - 1], ""), ("jam", k + 1, k + 1.0, n, "")]
    tab = avalanche_table(events(rows), 3.4, 2)
    assert list(tab["size"]) == [0, 0, 15, 0, 5]
    assert list(tab["null"]) == [True, True, False, True, False]


def test_failed_run_is_refused():
    ev = events(OPEN + [("jam", 1, 2.0, 40, ""), ("error", 1, 2.1, 40, "lost_disks")])
    with pytest.raises(SequenceError, match="the run failed \\(lost_disks"):
        avalanche_table(ev, 3.6, 1)


def test_missing_tap_is_refused():
    ev = events(OPEN + [("jam", 1, 2.0, 40, ""), ("jam", 2, 3.0, 50, ""), ("jam", 3, 4.0, 60, "")])
    with pytest.raises(SequenceError, match="3 jams but 0 taps"):
        avalanche_table(ev, 3.6, 1)


def test_crossings_are_assigned_by_count_not_by_low_precision_time():
    # two jams at 12345.6 s and 12345.9 s: the massflow file prints both as 1.235e+04
    ev = events(OPEN + [("jam", 1, 12345.6, 3, ""), ("tap", 1, 12345.6, 3, ""), ("jam", 2, 12345.9, 5, ""),
                        ("tap", 2, 12345.9, 5, "")])
    ex = pd.DataFrame({"id": [1, 2, 3, 4, 5, 6], "time": [1.235e4] * 6})
    assert list(assign_crossings(ex, ev)) == [0, 0, 0, 1, 1, -1]


def test_real_crossings_per_avalanche_match_the_sizes():
    ev = read_events(TINY_RUN / "events.txt")
    ex = read_exits(TINY_RUN / "exits.txt")
    k = assign_crossings(ex, ev)
    tab = run_table(TINY_RUN)
    counts = k.value_counts()
    for _, row in tab.iterrows():
        assert counts.get(row["index"], 0) == row["size"]


TINY_CHAIN = TINY_RUN.parent / "tiny_chain"


def test_a_chain_of_segments_reads_as_the_whole_run():
    chained = run_table(None, [TINY_CHAIN / "seg000", TINY_CHAIN / "seg001"])
    found = run_table(TINY_CHAIN)  # seg* folders found inside
    whole = run_table(TINY_RUN)
    assert list(chained["size"]) == list(whole["size"]) == list(found["size"])
    assert np.allclose(chained.end, whole.end, rtol=1e-12)


def test_a_chain_with_a_gap_is_refused(tmp_path):
    import shutil
    for s in ("seg000", "seg001"):
        shutil.copytree(TINY_CHAIN / s, tmp_path / s)
    ev = (tmp_path / "seg000" / "events.txt").read_text().splitlines(keepends=True)
    tok = ev[-1].split()
    tok[2] = "3.5"  # segment 0 ends later than segment 1 resumes: simulated time would be lost
    ev[-1] = " ".join(tok) + "\n"
    (tmp_path / "seg000" / "events.txt").write_text("".join(ev))
    with pytest.raises(SequenceError, match=r"seg001: resumes at t = 2.91.* but segment 0 ended at t = 3.5, 171 exits"):
        run_table(tmp_path)
    with pytest.raises(SequenceError, match="segment 1 does not start with 'resume 1'"):
        run_table(None, [tmp_path / "seg000", tmp_path / "seg000"])
