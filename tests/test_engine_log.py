"""The engines' timing logs (runfiles.parsers.read_engine_log): real log excerpts of both engines parse,
and a cut or garbled one fails naming its line."""

import pytest

from conftest import DATA
from runfiles.parsers import EngineLogFormatError, read_engine_log

LOGS = DATA / "engine_logs"  # the first two runs of each engine's log of a profiled published deck, R = 3.6
TIMED = ["pair", "neigh", "comm", "output", "modify", "other"]


def test_a_real_liggghts_log_gives_each_runs_loop_and_breakdown():
    runs = read_engine_log(LOGS / "liggghts.log").runs
    assert list(runs.line) == [14, 37] and list(runs.steps) == [15, 15] and list(runs.atoms) == [2000, 2000]
    assert runs.loop_s.iloc[0] == pytest.approx(0.0247473)
    assert runs.pair.iloc[0] == pytest.approx(0.0187505) and runs.other.iloc[0] == pytest.approx(0.00563059)
    # LIGGGHTS prints no Modify section and no CPU share; its Other is the loop's remainder
    assert runs.modify.isna().all() and runs.cpu_use.isna().all()
    assert (runs[TIMED].sum(axis=1) - runs.loop_s).abs().max() < 1e-6


def test_a_real_lammps_log_gives_each_runs_loop_breakdown_and_cpu_share():
    runs = read_engine_log(LOGS / "lammps.log").runs
    assert list(runs.line) == [38, 66] and list(runs.steps) == [15, 15]
    assert runs.loop_s.iloc[0] == pytest.approx(0.0410325)
    assert runs.modify.iloc[0] == pytest.approx(0.040142)  # the avg column
    assert runs.other.iloc[0] == pytest.approx(0.00015)
    assert list(runs.cpu_use) == pytest.approx([0.246, 0.216])
    assert (runs[TIMED].sum(axis=1) - runs.loop_s).abs().max() < 1e-5


def _cut(tmp_path, engine, upto):
    """The fixture's lines up to and with the first line that starts with `upto` (newline kept)."""
    lines = (LOGS / f"{engine}.log").read_text().splitlines(keepends=True)
    k = next(i for i, line in enumerate(lines) if line.startswith(upto))
    path = tmp_path / f"{engine}.log"
    path.write_text("".join(lines[: k + 1]))
    return path, lines


@pytest.mark.parametrize("engine, upto, began", [("liggghts", "Neigh time", "Pair  time"),
                                                  ("lammps", "Neigh   |", "MPI task timing breakdown:")])
def test_a_log_cut_inside_a_breakdown_fails_naming_the_line_the_breakdown_began(tmp_path, engine, upto, began):
    path, lines = _cut(tmp_path, engine, upto)
    line = next(i for i, text in enumerate(lines, 1) if text.startswith(began))
    with pytest.raises(EngineLogFormatError, match=rf"{engine}\.log, line {line}: the file ends inside the timing breakdown"):
        read_engine_log(path)


def test_a_log_whose_last_line_is_cut_fails_naming_it(tmp_path):
    text = (LOGS / "lammps.log").read_text()
    path = tmp_path / "lammps.log"
    path.write_text(text[:-8])
    with pytest.raises(EngineLogFormatError, match=r"line 90: last line has no newline: the file is truncated"):
        read_engine_log(path)


def test_a_garbled_loop_line_or_breakdown_row_fails_naming_its_line(tmp_path):
    lines = (LOGS / "liggghts.log").read_text().splitlines(keepends=True)
    path = tmp_path / "liggghts.log"
    bad = list(lines)
    bad[13] = "Loop time of 0.02 on 1 procs for 15 steps\n"  # the atoms lost
    path.write_text("".join(bad))
    with pytest.raises(EngineLogFormatError, match=r"line 14: malformed loop line"):
        read_engine_log(path)
    bad[13] = "Loop time of 0.02x on 1 procs for 15 steps with 2000 atoms\n"
    path.write_text("".join(bad))
    with pytest.raises(EngineLogFormatError, match=r"line 14: loop time '0.02x' is not a number"):
        read_engine_log(path)
    bad = list(lines)
    bad[17] = "Neigh time (%) = 0.000227666\n"  # the percentage lost
    path.write_text("".join(bad))
    with pytest.raises(EngineLogFormatError, match=r"line 18: the timing breakdown begun at line 17 is cut short"):
        read_engine_log(path)
    lammps = (LOGS / "lammps.log").read_text().replace("Modify  |", "Fixes   |", 1)
    path.write_text(lammps)
    with pytest.raises(EngineLogFormatError, match=r"line 49: unknown section 'Fixes'"):
        read_engine_log(path)
