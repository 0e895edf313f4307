"""Numerical stability on hard cases, with the real decks and LIGGGHTS (and the reference DEM)."""

import copy
import math

import numpy as np
import pytest

from settings.config import ConfigError, load_config
from decks.params import STABLE_FRACTION, derive
from decks.refdem import scenes as S
from decks.render import write_deck
from decks.run import RunError, run_deck
from runfiles.avalanches import run_table
from runfiles.parsers import iter_dump_frames, read_reinjections

from conftest import REPO, TINY_CONFIG


@pytest.fixture(scope="module")
def p():
    return derive(load_config(REPO / "config.yaml", "paper"), 3.6, 1)


def pair_limit(p):
    """2/ω of the scenes' pair (class-centre disks): velocity Verlet is unstable beyond it."""
    d, _ = S.centre_class(p)
    m = p.density * math.pi * d**2 / 4
    return 2.0 / math.sqrt(p.kn / (m / 2))


def test_the_time_step_bound_is_where_collisions_stop_gaining_energy(p):
    """The config refuses dt >= STABLE_FRACTION (0.35) of the velocity-Verlet limit 2/ω: measured
    here, a collision keeps restitution < 1 up to there (it rises and falls with dt: 0.92 at 0.25,
    0.97 at 0.35) and gains energy from 0.40 of the limit on (1.03 at 0.43), before the linear
    instability at 1."""
    limit = pair_limit(p)
    for engine in (S.run_liggghts, S.run_reference):
        for frac, bounded in ((0.25, True), (STABLE_FRACTION, True), (0.43, False), (0.7, False), (1.1, False)):
            sc = S.disk_disk(p, p.v0, dt=frac * limit)
            e = S.collision_observables(engine(sc, p), sc)["restitution_n"]
            assert (e < 1.0) == bounded, (engine.__name__, frac, e)


def test_the_config_refuses_dt_from_the_stable_fraction_on_and_keeps_it_below(p):
    """The refusal starts at STABLE_FRACTION = 0.35 of the velocity-Verlet limit, not before: a dt just
    below it is the dt the deck gets, a dt just above it (and one past the limit itself) is refused."""
    assert STABLE_FRACTION == 0.35
    cfg = copy.deepcopy(load_config(REPO / "config.yaml", "paper"))
    for frac in (0.351, 0.36, 1.01):
        cfg["time"]["dt_over_tcoll"] = frac * p.dt_stable / p.t_coll
        with pytest.raises(ConfigError, match="stability limit"):
            derive(cfg, 3.6, 1)
    for frac in (0.1, 0.34, 0.349):
        cfg["time"]["dt_over_tcoll"] = frac * p.dt_stable / p.t_coll
        q = derive(cfg, 3.6, 1)
        assert q.dt_stable == p.dt_stable
        assert q.dt == pytest.approx(frac * p.dt_stable, rel=1e-11), frac  # as asked, to the deck's 12 digits


def test_the_speed_bound_stops_runs_before_a_disk_could_tunnel_through_a_wall(p):
    """At v_tunnel a head-on impact of the smallest disk overlaps a wall by a whole radius."""
    for preset in ("paper", "quick"):
        q = derive(load_config(REPO / "config.yaml", preset), 3.0, 1)
        m = q.density * math.pi * q.d_min**2 / 4
        from decks.springdashpot import SpringDashpot

        sd = SpringDashpot(q.kn, m, q.gamman[0][q.wall_type - 1])
        assert sd.max_overlap(q.v_blowup) <= q.d_min / 2 * (1 + 1e-9)


@pytest.mark.parametrize("speed", [10.0, 30.0, 45.0])
def test_violent_impacts_stay_bounded_and_never_tunnel(p, speed):
    for make in (S.disk_disk, S.disk_wall):
        sc = make(p, speed * p.v0)
        traj = S.run_liggghts(sc, p)
        ob = S.collision_observables(traj, sc)
        an = S.collision_analytic(p, sc, speed * p.v0)
        assert ob["max_overlap"] == pytest.approx(an["max_overlap_head_on"], rel=5e-3)  # linear, bounded
        assert ob["restitution_n"] == pytest.approx(p.restitution, rel=5e-3)
        if make is S.disk_disk:
            assert (traj.x[:, 0, 0] < traj.x[:, 1, 0]).all()  # disk 0 stays on its side of disk 1
        else:
            assert (traj.x[:, 0, 1] > 0).all() and traj.v[-1, 0, 1] > 0  # above the floor, bouncing back


def test_a_tall_column_never_gains_energy_and_rests_at_m_g_over_kappa(p):
    sc = S.column(p, 30, settle_tc=1500, frames=100, start=0.9)
    traj = S.run_liggghts(sc, p)
    energy = S.column_energy(traj, sc, p)
    assert (np.diff(energy) <= 1e-9 * abs(energy[0])).all()
    w = float(sc.state.mass[0]) * p.gravity / p.kn
    assert np.allclose(S.static_overlaps(traj, sc) / w, np.arange(30, 0, -1), rtol=5e-3)


def test_a_disk_on_the_sharp_edge_of_the_opening_rolls_off_the_same_in_both_engines(p):
    sc = S.corner(p)
    lig, ref = S.run_liggghts(sc, p), S.run_reference(sc, p)
    assert np.abs(lig.x - ref.x).max() < 1e-6 * p.d_ave
    assert lig.x[-1, 0, 1] < 0  # it fell through the opening
    fall = math.sqrt(2 * p.gravity * (sc.state.x[0, 1] - lig.x[-1, 0, 1]))
    assert np.linalg.norm(lig.v, axis=-1).max() <= 1.01 * fall  # no energy from the corner contact


def tiny(**changes):
    cfg = load_config(TINY_CONFIG)
    cfg["sweep"]["segment_avalanches"] = cfg["sweep"]["avalanches"]
    for key, value in changes.items():
        section, name = key.split("__")
        cfg[section][name] = value
    return cfg


def overlaps_ok(run, p, bound=0.05):
    for f in iter_dump_frames(run / "jams.dump"):
        xy, r = np.c_[f["x"], f["y"]], f["radius"]
        d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
        ov = r[:, None] + r[None] - d
        np.fill_diagonal(ov, -np.inf)
        assert ov.max() < bound * p.d_ave
        assert sorted(f["id"]) == list(range(1, p.n + 1))


def test_a_violent_tap_keeps_every_disk_in_the_silo(tmp_path):
    p = derive(tiny(protocol__tap_frequency=32.0), 2.8, 1)  # wall speed A ω = 121 cm/s = 5.5 v0, suddenly
    run = run_deck(write_deck(p, tmp_path / "deck"), tmp_path / "run", log=open(tmp_path / "log", "w"))
    assert len(run_table(run)) == p.avalanches
    overlaps_ok(run, p)
    for f in iter_dump_frames(run / "jams.dump"):
        on_floor = np.abs(f["x"]) > p.hole / 2 + f["radius"]
        assert (f["y"][on_floor] > 0).all()  # nobody pushed through the bottom


def test_reinjection_into_a_crowded_top(tmp_path):
    """Checks every 4 t0 instead of 0.1 t0: more disks are re-injected at once than there are slots."""
    p = derive(tiny(protocol__check_every=4.0), 2.8, 1)
    run = run_deck(write_deck(p, tmp_path / "deck"), tmp_path / "run", log=open(tmp_path / "log", "w"))
    rj = read_reinjections(run / "reinjected.txt")
    burst = rj.groupby("time").size().max()
    assert burst > p.n_slots  # more than one row of slots was needed at once
    for _, grp in rj.groupby("time"):
        xy = grp[["x", "y"]].to_numpy()
        for i in range(len(xy)):
            dx, dy = np.abs(xy[:i] - xy[i]).T
            assert ((dx >= p.d_max - 1e-9) | (dy >= p.d_max - 1e-9)).all()
    overlaps_ok(run, p, bound=p.max_overlap / p.d_ave)  # the packing is compressed more, ~5 %


def test_a_top_too_crowded_for_the_walls_is_a_clear_error(tmp_path):
    """The walls are made tall enough for the packing; a silo filled beyond them (here: the deck's
    ceiling for re-injection lowered by hand to just above the packing) must stop with a clear error."""
    p = derive(tiny(), 2.8, 1)
    deck = write_deck(p, tmp_path / "deck")
    text = (deck / "inject.in").read_text()
    ceiling = f'"${{ys}} > {p.ys_max:.12g}"'
    assert ceiling in text
    (deck / "inject.in").write_text(text.replace(ceiling, f'"${{ys}} > {p.surface0 + p.reinject_gap:.12g}"'))
    with pytest.raises(RunError, match="no free re-injection slot below the top of the silo walls"):
        run_deck(deck, tmp_path / "run", log=open(tmp_path / "log", "w"))


def test_the_widest_polydispersity(tmp_path):
    cfg = tiny(disks__delta_d=0.2, silo__width=5.0)  # diameters from 0.3 to 0.7 cm
    p = derive(cfg, 2.8, 1)
    run = run_deck(write_deck(p, tmp_path / "deck"), tmp_path / "run", log=open(tmp_path / "log", "w"))
    assert len(run_table(run)) == p.avalanches
    overlaps_ok(run, p)
    wider = copy.deepcopy(cfg)
    wider["disks"]["delta_d"] = 0.5
    with pytest.raises(ConfigError, match="disks.delta_d"):
        derive(wider, 2.8, 1)
