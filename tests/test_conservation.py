"""Re-injection conserves the silo (runfiles.conservation): the real tiny run passes, and a lost disk,
a lost re-injection, a sinking fill and a flow that slows within an avalanche are each named."""

import shutil
from pathlib import Path

from runfiles.conservation import check_segment

TINY = Path(__file__).resolve().parent / "data" / "tiny_run"


def _copy(tmp_path):
    seg = tmp_path / "seg"
    shutil.copytree(TINY, seg)
    return seg


def test_the_real_tiny_run_conserves_its_disks_and_its_fill():
    m, problems = check_segment(TINY, 150, 0.5)
    assert problems == []
    assert m["jams"] == 5 and m["disks"] == [150] and m["exits"] == m["reinjected_to"] == 185


def test_a_jam_short_of_one_disk_is_named(tmp_path):
    seg = _copy(tmp_path)
    lines = (seg / "jams.dump").read_text().splitlines()
    i = lines.index("ITEM: NUMBER OF ATOMS")
    lines[i + 1] = "149"
    del lines[lines.index(next(l for l in lines if l.startswith("ITEM: ATOMS"))) + 1]
    (seg / "jams.dump").write_text("\n".join(lines) + "\n")
    _, problems = check_segment(seg, 150, 0.5)
    assert len(problems) == 1 and "jams with 149 disks, not 150" in problems[0]


def test_an_exit_that_was_not_reinjected_is_named(tmp_path):
    seg = _copy(tmp_path)
    lines = (seg / "reinjected.txt").read_text().splitlines()
    (seg / "reinjected.txt").write_text("\n".join(lines[:-1]) + "\n")
    _, problems = check_segment(seg, 150, 0.5)
    assert len(problems) == 1 and "re-injections reach exit 184, events.txt counts 185" in problems[0]


def test_a_fill_that_sinks_is_named(tmp_path):
    _, problems = check_segment(TINY, 150, 0.1)  # the same heights measured in a tenth of the diameter
    assert len(problems) == 1 and "the fill height moves" in problems[0]


def test_a_flow_that_slows_within_an_avalanche_is_named(tmp_path):
    seg = tmp_path / "seg"
    seg.mkdir()
    (seg / "events.txt").write_text("# silo-jamming events; kind index time[s] exits vmax[cm/s]\n"
                                    "relaxed 0 0 0 1\nopen 0 0 0 1\njam 1 10 1000 1\n")
    times = [i * 5.0 / 600 for i in range(600)] + [5.0 + i * 5.0 / 400 for i in range(400)]
    (seg / "exits.txt").write_text("# ID time  diameter x y z u v w  (ex ey ez, color)\n"
                                   + "".join(f"{i + 1} {t:.4g} 0.5 0 -0.5 0 0 -50 0\n" for i, t in enumerate(times)))
    (seg / "reinjected.txt").write_text("# silo-jamming re-injections; exits time[s] x y mass[g]\n"
                                        + "".join(f"{i + 1} {t:.6f} 0 30 0.16\n" for i, t in enumerate(times)))
    shutil.copy(TINY / "jams.dump", seg / "jams.dump")
    m, problems = check_segment(seg, 150, 0.5)
    assert m["longest_flow"]["exits"] == 1000
    assert len(problems) == 1 and "flow changed from 120 to 80 disks/s" in problems[0]


def test_a_harvested_record_sums_its_segments_conservation(tmp_path):
    from postproc.storage.ledger import run_conservation
    from runfiles.parsers import read_params
    seg = _copy(tmp_path)
    rec = run_conservation([TINY, seg], read_params(TINY))
    assert rec["jams"] == 10 and rec["disks"] == [150] and rec["problems"] == []
    (seg / "jams.dump").unlink()
    rec = run_conservation([TINY, seg], read_params(TINY))
    assert rec["jams"] == 5 and len(rec["problems"]) == 1 and "not measured" in rec["problems"][0]
