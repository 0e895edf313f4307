"""The overhead cuts (decks/cuts.py, decks.overhead.CUTS): each cut edits only its own lines of the deck, a
cut that applies to no engine is refused by name, the speed page shows the committed table, and on the tiny
silo a cut that changes only overhead gives the same events while one that reorders the arithmetic does not."""

import difflib
import json

import pandas as pd
import pytest

from conftest import REPO, TINY_CONFIG
from decks import cuts as C
from decks.params import derive
from decks.overhead import CUTS, PURE_OVERHEAD
from decks.provenance import physics_hash
from decks.render import render_files, write_deck
from postproc.storage import ledger as L
from prose import breaches
from settings.config import ConfigError, deep_merge, load_config, target_name


def deck_diff(engine: str, cut: str) -> tuple[list[str], list[str]]:
    """(lines removed, lines added) in in.silo by the cut, against the deck without cuts at `published`;
    every other file the same, but for the cut that params.json records."""
    cfg = load_config(REPO / "config.yaml", "published")
    p = derive(deep_merge(cfg, {"engine": engine}), 3.6, 1)
    plain, cut_files = render_files(p, cuts=()), render_files(p, cuts={cut})
    assert {k: v for k, v in plain.items() if k not in ("in.silo", "params.json")} == {
        k: v for k, v in cut_files.items() if k not in ("in.silo", "params.json")}
    assert json.loads(cut_files["params.json"])["cuts"] == [cut]  # the deck records the cut it renders
    assert dict(json.loads(cut_files["params.json"]), cuts=[]) == json.loads(plain["params.json"])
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


def test_a_kept_cut_is_rendered_into_the_runs_decks_but_not_into_the_physics_hash():
    cfg = deep_merge(load_config(REPO / "config.yaml", "published"), {"engine": "lammps"})
    kept = deep_merge(cfg, {"overhead": {"cuts": {"lammps": ["tap_constant", "thermo_minimal"]}}})
    none = deep_merge(cfg, {"overhead": {"cuts": {"lammps": []}}})
    assert derive(kept, 3.6, 1).cuts == ("thermo_minimal", "tap_constant")  # in CUTS' order
    assert render_files(derive(kept, 3.6, 1))["in.silo"] == render_files(derive(none, 3.6, 1), cuts=kept["overhead"]["cuts"]["lammps"])["in.silo"]
    assert render_files(derive(kept, 3.6, 1))["in.silo"] != render_files(derive(none, 3.6, 1))["in.silo"]
    version = "LAMMPS (29 Sep 2021 - Update 2)"
    assert physics_hash(kept, version) == physics_hash(none, version)


@pytest.mark.parametrize("cuts, message", [
    (["no_sort"], "overhead.cuts.lammps: 'no_sort' changes the events of a seed"),
    (["faster"], "overhead.cuts.lammps: unknown deck cut 'faster'"),
])
def test_a_cut_that_is_not_pure_overhead_cannot_be_kept(cuts, message):
    cfg = deep_merge(load_config(REPO / "config.yaml", "published"), {"engine": "lammps", "overhead": {"cuts": {"lammps": cuts}}})
    with pytest.raises(ConfigError, match=message):
        derive(cfg, 3.6, 1)


def test_the_campaign_takes_a_runs_deck_of_other_kept_cuts_as_the_same_physics(tmp_path):
    """A run rendered before a cut was kept (or after) is the data set's physics: the campaign's check of its
    deck renders it with the run's own cuts.  A deck with a cut that changes the events is refused."""
    from campaign.driver import Campaign
    from campaign.plan import load_plan
    from settings.config import read_raw

    plan, cfg = load_plan(read_raw(REPO / "config.yaml"), "quick")
    cfg = deep_merge(cfg, {"overhead": {"cuts": {"liggghts": ["thermo_minimal"]}}})
    c = Campaign(plan=plan, cfg=cfg, workdir=tmp_path, ledger=tmp_path / "data" / "quick", jobs=1, hours=0.01)
    p_none = derive(deep_merge(cfg, {"preset": target_name(cfg), "overhead": {"cuts": {"liggghts": []}}}), 3.0, 123)
    write_deck(p_none, c.deck_dir("3.00", 123))
    c.verify_deck("3.00", 123, whole=True)
    params = c.deck_dir("3.00", 123) / "params.json"
    assert json.loads(params.read_text())["cuts"] == []
    # a params.json without a `cuts` key is the deck without cuts
    params.write_text(json.dumps({k: v for k, v in json.loads(params.read_text()).items() if k != "cuts"}))
    c.verify_deck("3.00", 123)
    # a deck rendered with a cut that changes the events is refused by its params.json, which records it
    write_deck(p_none, c.deck_dir("3.00", 123), cuts={"no_sort"})
    assert json.loads(params.read_text())["cuts"] == ["no_sort"]
    with pytest.raises(L.LedgerError, match="are not all in decks.overhead.PURE_OVERHEAD"):
        c.verify_deck("3.00", 123)
    for bad, message in (("tap_constant", "applies to lammps, not to liggghts"), ("faster", "unknown deck cut")):
        params.write_text(json.dumps(dict(json.loads(params.read_text()), cuts=[bad])))
        with pytest.raises(L.LedgerError, match=message):
            c.verify_deck("3.00", 123)
    # a deck whose cuts are recorded but whose text is another physics is refused by its text
    write_deck(p_none, c.deck_dir("3.00", 123), cuts={"thermo_minimal"})
    deck = c.deck_dir("3.00", 123) / "in.silo"
    deck.write_text(deck.read_text().replace("neigh_modify    delay 0 every 1", "neigh_modify    delay 0 every 2"))
    with pytest.raises(L.LedgerError, match="not what the campaign's config renders"):
        c.verify_deck("3.00", 123)


def test_snakemakes_deck_parameters_carry_the_kept_cuts_of_the_targets_engine_only():
    """rules/common.smk renders every run's deck from deck_parameters: the kept cuts must reach it, and a
    config that keeps none for its engine gives no `overhead` key."""
    from settings.config import deck_parameters

    lammps = deep_merge(load_config(REPO / "config.yaml", "published"), {"engine": "lammps"})
    assert lammps["overhead"]["cuts"]["lammps"], "config.yaml keeps a LAMMPS cut: this test needs one"
    params = json.loads(json.dumps(deck_parameters(lammps)))  # as the render rule reads it
    assert derive(params, 3.6, 1).cuts == tuple(lammps["overhead"]["cuts"]["lammps"])
    assert params["overhead"] == {"cuts": {"lammps": lammps["overhead"]["cuts"]["lammps"]}}
    liggghts = load_config(REPO / "config.yaml", "published")
    assert not liggghts["overhead"]["cuts"]["liggghts"]
    assert "overhead" not in deck_parameters(liggghts)


def test_first_difference_names_the_line():
    assert C.first_difference("a\nb\n", "a\nb\n") is None
    assert C.first_difference("a\nb\n", "a\nc\n") == 2
    assert C.first_difference("a\nb\n", "a\nb\nc\n") == 3


def test_the_speed_page_shows_the_committed_cuts_table():
    table = pd.read_csv(REPO / "docs" / "engines" / "cuts.csv")
    meta = json.loads((REPO / "docs" / "engines" / "cuts_meta.json").read_text())
    block = C.page_block(table, meta, C.kept_line(load_config(REPO / "config.yaml")))
    page = (REPO / "docs" / "speed.md").read_text(encoding="utf-8")
    assert block in page, "docs/speed.md's cuts section is not what docs/engines/cuts.csv gives (snakemake --cores 2 cuts)"
    assert breaches(block, "docs/speed.md (cuts)") == []
    assert {(r.engine, r.cut) for r in table.itertuples()} == {
        (e, c) for e, engine in (("LIGGGHTS", "liggghts"), ("LAMMPS", "lammps")) for c in C.cuts_of(engine)}


def test_on_the_tiny_silo_each_pure_overhead_cut_keeps_the_events_and_sorting_does_not(tmp_path):
    """Real runs of both engines, side by side: every cut of PURE_OVERHEAD gives the same events.txt through
    jams and taps; switching off the sorting of atoms changes the order of the sums, so the flow differs."""
    assert C.main(["run", "--config", str(TINY_CONFIG), "--preset", "tiny", "--R", "2.8", "--sim-time", "1.5",
                   "--repeats", "1", "--out", str(tmp_path)]) == 0
    table = pd.read_csv(tmp_path / "table.csv").set_index(["engine", "cut"])
    for (engine, cut), row in table.iterrows():
        events = (tmp_path / "runs" / f"{engine.lower()}_{cut}_0" / "cut" / "run" / "events.txt").read_text()
        assert events.count("\ntapend ") >= 1, "the tiny silo must be tapped for the check to mean anything"
        assert bool(row.events_identical) == (cut in PURE_OVERHEAD), (engine, cut)
        if cut not in PURE_OVERHEAD:
            assert row.events_first_difference >= 2
    assert C.PAGE_BEGIN in (tmp_path / "table.md").read_text()
