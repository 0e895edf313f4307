"""The overhead cuts (decks/cuts.py, decks.render.CUTS): each cut edits only its own lines of the deck, a
cut that applies to no engine is refused by name, the speed page shows the committed table, and on the tiny
silo a cut that changes only overhead gives the same events while one that reorders the arithmetic does not."""

import difflib
import json

import pandas as pd
import pytest

from conftest import REPO, TINY_CONFIG
from decks import cuts as C
from decks.params import derive
from decks.render import CUTS, render_files
from prose import breaches
from settings.config import deep_merge, load_config


def deck_diff(engine: str, cut: str) -> tuple[list[str], list[str]]:
    """(lines removed, lines added) in in.silo by the cut, at `published`; every other file the same."""
    cfg = load_config(REPO / "config.yaml", "published")
    p = derive(deep_merge(cfg, {"engine": engine}), 3.6, 1)
    plain, cut_files = render_files(p), render_files(p, cuts={cut})
    assert {k: v for k, v in plain.items() if k != "in.silo"} == {k: v for k, v in cut_files.items() if k != "in.silo"}
    diff = list(difflib.unified_diff(plain["in.silo"].splitlines(), cut_files["in.silo"].splitlines(), n=0, lineterm=""))
    body = [line for line in diff if not line.startswith(("---", "+++", "@@"))]
    return [line[1:] for line in body if line[0] == "-"], [line[1:] for line in body if line[0] == "+"]


@pytest.mark.parametrize("engine", ["liggghts", "lammps"])
def test_thermo_minimal_edits_the_thermo_line_only(engine):
    removed, added = deck_diff(engine, "thermo_minimal")
    assert removed == ["thermo_style    custom step time atoms c_vmax ke"]
    assert added == ["thermo_style    custom step c_vmax"]


def test_tap_constant_moves_the_sine_into_the_tap_and_keeps_it():
    removed, added = deck_diff("lammps", "tap_constant")
    assert len(removed) == 1 and removed[0].startswith('variable        ytap equal "v_tapon*')
    sine = removed[0].split("v_tapon*", 1)[1]
    assert added == ["variable        ytap equal 0.0", f'variable        ytap equal "{sine}', "variable        ytap equal 0.0"]


def test_no_sort_adds_one_line():
    assert deck_diff("liggghts", "no_sort") == ([], ["atom_modify     sort 0 0.0"])


def test_a_cut_is_refused_by_name_where_it_does_not_apply():
    p = derive(load_config(REPO / "config.yaml", "published"), 3.6, 1)
    with pytest.raises(ValueError, match="'tap_constant' applies to lammps, not to liggghts"):
        render_files(p, cuts={"tap_constant"})
    with pytest.raises(ValueError, match="unknown deck cut 'faster'"):
        render_files(p, cuts={"faster"})
    assert C.cuts_of("liggghts") == [c for c in CUTS if c != "tap_constant"]


def test_first_difference_names_the_line():
    assert C.first_difference("a\nb\n", "a\nb\n") is None
    assert C.first_difference("a\nb\n", "a\nc\n") == 2
    assert C.first_difference("a\nb\n", "a\nb\nc\n") == 3


def test_the_speed_page_shows_the_committed_cuts_table():
    table = pd.read_csv(REPO / "docs" / "engines" / "cuts.csv")
    meta = json.loads((REPO / "docs" / "engines" / "cuts_meta.json").read_text())
    block = C.page_block(table, meta)
    page = (REPO / "docs" / "speed.md").read_text(encoding="utf-8")
    assert block in page, "docs/speed.md's cuts section is not what docs/engines/cuts.csv gives (snakemake --cores 2 cuts)"
    assert breaches(block, "docs/speed.md (cuts)") == []
    assert {(r.engine, r.cut) for r in table.itertuples()} == {
        (e, c) for e, engine in (("LIGGGHTS", "liggghts"), ("LAMMPS", "lammps")) for c in C.cuts_of(engine)}


def test_on_the_tiny_silo_an_overhead_cut_keeps_the_events_and_sorting_does_not(tmp_path):
    """Real LAMMPS runs, side by side: the constant tap variable gives the same events.txt through the taps
    and costs less; switching off the sorting of atoms changes the order of the sums, so the flow differs."""
    assert C.main(["run", "--config", str(TINY_CONFIG), "--preset", "tiny", "--R", "2.8", "--sim-time", "1.5",
                   "--repeats", "1", "--only", "tap_constant", "no_sort", "--out", str(tmp_path)]) == 0
    table = pd.read_csv(tmp_path / "table.csv").set_index(["engine", "cut"])
    events = (tmp_path / "runs" / "lammps_tap_constant_0" / "cut" / "run" / "events.txt").read_text()
    assert events.count("\ntapend ") >= 1, "the tiny silo must be tapped for the check to mean anything"
    assert bool(table.loc[("LAMMPS", "tap_constant"), "events_identical"])
    assert table.loc[("LAMMPS", "tap_constant"), "speedup"] > 1.0
    for engine in ("LIGGGHTS", "LAMMPS"):
        assert not bool(table.loc[(engine, "no_sort"), "events_identical"])
        assert table.loc[(engine, "no_sort"), "events_first_difference"] >= 2
    assert C.PAGE_BEGIN in (tmp_path / "table.md").read_text()
