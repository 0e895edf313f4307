"""Real LIGGGHTS runs of a tiny silo through the project's own templates and runner."""

import shutil

import numpy as np
import pytest

from decks.config import load_config
from decks.params import derive
from decks.render import write_deck
from decks.run import RunError, run_deck
from postproc.avalanches import run_table
from postproc.parsers import iter_dump_frames, read_events, read_exits, read_reinjections

from conftest import TINY_CONFIG


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    base = tmp_path_factory.mktemp("smoke")
    p = derive(load_config(TINY_CONFIG), 3.0, 3)
    deck = write_deck(p, base / "deck")
    log = base / "log.txt"
    with open(log, "w") as fh:
        run = run_deck(deck, base / "run", log=fh)
    return p, run, log


def test_run_ends_after_the_target_number_of_avalanches(tiny_run):
    p, run, log = tiny_run
    ev = read_events(run / "events.txt")
    assert ev.kind.iloc[-1] == "end" and ev.reason.iloc[-1] == "done"
    assert (ev.kind == "jam").sum() == p.avalanches + 1
    assert (ev.kind == "error").sum() == 0
    tab = run_table(run)
    assert len(tab) == p.avalanches
    text = log.read_text()
    assert text.count("silo: avalanche ") == p.avalanches  # one progress line per avalanche
    assert "wall] silo: avalanche 1 of 4" in text


def test_jammed_configurations_are_jammed_and_keep_every_disk(tiny_run):
    p, run, _ = tiny_run
    frames = list(iter_dump_frames(run / "jams.dump"))
    assert len(frames) == p.avalanches + 1
    for f in frames:
        assert sorted(f["id"]) == list(range(1, p.n + 1))  # N constant, IDs kept
        speed = np.hypot(f["vx"], f["vy"])
        assert speed.max() < p.v_jam
        assert (np.abs(f["x"]) + f["radius"] < p.width / 2 + 0.05 * p.d_ave).all()  # wall overlap
        on_floor = np.abs(f["x"]) > p.hole / 2 + f["radius"]
        assert (f["y"][on_floor] - f["radius"][on_floor] > -0.05 * p.d_ave).all()  # floor overlap


def test_no_two_disks_overlap_by_more_than_a_few_percent(tiny_run):
    p, run, _ = tiny_run
    for f in iter_dump_frames(run / "jams.dump"):
        pos = np.c_[f["x"], f["y"]]
        r = f["radius"]
        d = np.linalg.norm(pos[:, None] - pos[None], axis=-1)
        overlap = r[:, None] + r[None] - d
        np.fill_diagonal(overlap, -np.inf)
        # static compression at the soft test stiffness reaches ~4 % (m g/κ per disk weight above)
        assert overlap.max() < 0.05 * p.d_ave


def test_reinjections_never_share_a_slot(tiny_run):
    p, run, _ = tiny_run
    rj = read_reinjections(run / "reinjected.txt")
    ev = read_events(run / "events.txt")
    assert len(rj) == ev.exits.iloc[-1]
    for _, grp in rj.groupby("time"):
        xy = grp[["x", "y"]].to_numpy()
        for i in range(len(xy)):
            for j in range(i):
                dx, dy = np.abs(xy[i] - xy[j])
                assert dx >= p.d_max - 1e-9 or dy >= p.d_max - 1e-9
    # re-injected disks start reinject_gap above the packing, inside the silo
    assert (np.abs(rj.x) < p.width / 2 - p.d_max / 2).all()
    assert (rj.y < p.ys_max + 1e-9).all()
    # the diameters of the re-injected disks are the disks' own
    d = 2 * np.sqrt(rj.mass / (np.pi * p.density))
    assert (d > p.d_min - 1e-6).all() and (d < p.d_max + 1e-6).all()


def test_taps_break_most_jams(tiny_run):
    _, run, _ = tiny_run
    tab = run_table(run)
    assert tab["null"].mean() <= 0.5


def test_massflow_crossings_match_the_exact_count(tiny_run):
    _, run, _ = tiny_run
    ev = read_events(run / "events.txt")
    ex = read_exits(run / "exits.txt")
    final = ev.exits.iloc[-1]
    assert final <= len(ex) <= final + 10


def test_the_rendered_deck_runs_by_hand_and_is_deterministic(tiny_run, tmp_path):
    p, run, _ = tiny_run
    again = run_deck(run.parent / "deck", tmp_path / "again", log=open(tmp_path / "log", "w"))
    assert (again / "events.txt").read_text() == (run / "events.txt").read_text()


def test_a_crashing_deck_is_reported_and_keeps_earlier_output(tiny_run, tmp_path):
    p, run, _ = tiny_run
    deck = tmp_path / "deck"
    shutil.copytree(run.parent / "deck", deck)
    text = (deck / "in.silo").read_text().replace("pair_coeff      * *", "pair_coeff      * * bogus_argument")
    (deck / "in.silo").write_text(text)
    out = tmp_path / "run"
    out.mkdir()
    (out / "events.txt").write_text("precious\n")
    with pytest.raises(RunError, match="exists: a finished run is never replaced"):
        run_deck(deck, out, log=open(tmp_path / "log", "w"))
    with pytest.raises(RunError, match="LIGGGHTS"):
        run_deck(deck, out, log=open(tmp_path / "log", "w"), overwrite=True)
    assert (out / "events.txt").read_text() == "precious\n"
    assert (tmp_path / "run.failed" / "screen.tail").exists()
    assert "ERROR" in (tmp_path / "log").read_text()


def test_lost_disks_end_the_run_with_an_error(tiny_run, tmp_path):
    """A box bottom above the re-injection depth loses the exiting disks: the deck must notice."""
    p, run, _ = tiny_run
    deck = tmp_path / "deck"
    shutil.copytree(run.parent / "deck", deck)
    data = (deck / "data.silo").read_text().replace(f"{p.box['ylo']:.12g} {p.box['yhi']:.12g} ylo yhi",
                                                      f"-0.6 {p.box['yhi']:.12g} ylo yhi")
    (deck / "data.silo").write_text(data)
    with pytest.raises(RunError, match="disks in the box, expected 150"):
        run_deck(deck, tmp_path / "run", log=open(tmp_path / "log", "w"))
    ev = read_events(tmp_path / "run.failed" / "events.txt")
    assert ev.kind.iloc[-1] == "error" and ev.reason.iloc[-1] == "lost_disks"
