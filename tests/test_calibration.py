"""Damping calibrated to the time step: the discrete map, both engines, and the config switch."""

import math

import numpy as np
import pytest

from settings.config import ConfigError, load_config
from decks.params import derive
from decks.refdem import scenes as S
from decks.refdem.crosscheck import CALIBRATED_TOL, calibration_rows
from decks.springdashpot import PHASES, calibrated_gamman, discrete_restitution

from conftest import REPO


def paper(**time):
    cfg = load_config(REPO / "config.yaml", "paper")
    cfg["time"].update(time)
    return cfg


@pytest.mark.parametrize("wall", [False, True])
def test_the_one_dimensional_map_is_what_both_engines_integrate(wall):
    """Each phase of decks.springdashpot's map against a LIGGGHTS and a reference-DEM collision
    starting at that phase (dt = 0.1 t_coll, where the phases differ by several %)."""
    p = derive(paper(dt_over_tcoll=0.1), 3.6, 1)
    d, t = S.centre_class(p)
    m = p.density * math.pi * d**2 / 4
    meff = m if wall else m / 2
    e = discrete_restitution(p.kn, meff, S.gamman_of(p, wall), p.dt)
    assert e.max() - e.min() > 0.03  # the phase matters at this dt
    for k in (0, 5, 11):
        sc = (S.disk_wall if wall else S.disk_disk)(p, p.v0, phase=(k + 0.5) / PHASES)
        for engine in (S.run_liggghts, S.run_reference):
            assert S.collision_observables(engine(sc, p), sc)["restitution_n"] == pytest.approx(e[k], rel=1e-8)


def test_calibrated_damping_gives_epsilon_within_0_2_percent_in_both_engines():
    rows = calibration_rows(paper(), 3.6, uncalibrated=())
    assert len(rows) == 6 and all(r["calibrated"] for r in rows)
    for r in rows:
        assert r["holds"], r
        assert abs(r["vs_epsilon"]) < CALIBRATED_TOL and r["engines_rel_diff"] < 1e-6


def test_switching_the_calibration_off_fails_the_tolerance_at_0_14_t_coll():
    """Without calibration the phase-averaged restitution at the largest allowed step is outside 0.2 %
    (the tolerance the calibrated rows meet), in both engines."""
    rows = calibration_rows(paper(), 3.6, fractions=(), uncalibrated=(0.14,))
    assert not all(r["calibrated"] for r in rows)
    worst = max(abs(r["vs_epsilon"]) for r in rows)
    assert worst > CALIBRATED_TOL
    assert max(abs(r["reference"] / 0.9 - 1) for r in rows) > CALIBRATED_TOL


def test_params_record_the_calibration_beside_the_continuous_damping():
    off, on = derive(paper(dt_over_tcoll=0.14), 3.6, 1), derive(paper(dt_over_tcoll=0.14, calibrate_damping=True), 3.6, 1)
    assert not off.damping_calibrated and on.damping_calibrated
    assert off.gamman == off.gamman_analytic and on.gamman_analytic == off.gamman
    assert np.allclose(np.asarray(on.gammat), 0.5 * np.asarray(on.gamman))
    lo, hi = on.restitution_discrete["phase_mean"]
    assert abs(lo - 0.9) < 1e-9 and abs(hi - 0.9) < 1e-9  # every class pair and wall, exactly
    lo, hi = off.restitution_discrete["phase_mean"]
    assert hi - 0.9 > CALIBRATED_TOL * 0.9
    a, b = on.restitution_discrete["phase_range"]
    assert a < 0.85 and b > 0.95  # what no damping can remove: the spread over phases


def head_on_restitution(w2: float, gamman: float, dt: float, phase: float) -> float:
    """Rebound speed over impact speed of a head-on collision integrated here, one step at a time, by
    velocity Verlet as LIGGGHTS' nve/sphere does it (the dashpot sees the half-step velocity); the
    overlap x, unit approach speed, first touch `phase` of a step after the start.  Written apart
    from decks.springdashpot, which the calibration solves with."""
    x, v, acc, touched = -phase * dt, 1.0, 0.0, False
    for _ in range(100_000):
        v += 0.5 * dt * acc
        x += dt * v
        acc = -w2 * x - gamman * v if x > 0 else 0.0
        v += 0.5 * dt * acc
        if x > 0:
            touched = True
        elif touched:
            return -v
    raise AssertionError("the collision did not end")


def class_pairs(p):
    """(row, column, m_eff) of every disk class against every class and against the wall (the last type)."""
    m = [p.density * math.pi * d * d / 4 for d in p.class_diameters]
    for a in range(p.n_classes):
        for b in range(p.n_classes):
            yield a, b, m[a] * m[b] / (m[a] + m[b])
        yield a, p.wall_type - 1, m[a]


def test_calibrated_presets_keep_the_decks_of_the_others():
    """The switch changes the damping and nothing else, and without it each pair keeps the continuous
    oscillator's γ_n: the one whose collision, integrated with a step of t_c/4000, rebounds with ε."""
    off, on = derive(paper(dt_over_tcoll=0.14), 3.6, 1), derive(paper(dt_over_tcoll=0.14, calibrate_damping=True), 3.6, 1)
    a, b = off.to_dict(), on.to_dict()
    assert {k for k in a if a[k] != b[k]} == {"gamman", "gammat", "damping_calibrated",  # and the damping's diagnostics:
                                              "restitution_discrete", "restitution_spread"}
    assert on.gamman_analytic == off.gamman == off.gamman_analytic
    for i, j, meff in class_pairs(off):
        w2 = off.kn / meff
        e = head_on_restitution(w2, off.gamman[i][j], math.pi / math.sqrt(w2) / 4000, 0.5)
        assert e == pytest.approx(0.9, abs=1e-5), (i, j)


def test_calibrated_damping_gives_epsilon_in_a_collision_integrated_here():
    """fast14's γ_n against this file's own velocity-Verlet collision at its dt (0.14 t_coll): averaged over
    the 16 contact phases it is calibrated on, ε to 1e-9 at every class pair and wall; averaged over 256
    phases (what a packing samples) within CALIBRATED_TOL, which the continuous γ_n misses."""
    p = derive(load_config(REPO / "config.yaml", "fast14"), 3.6, 1)
    assert p.damping_calibrated and p.dt / p.t_coll == pytest.approx(0.14)
    worst_on = worst_off = 0.0
    for i, j, meff in class_pairs(p):
        w2 = p.kn / meff
        e16 = np.mean([head_on_restitution(w2, p.gamman[i][j], p.dt, (k + 0.5) / 16) for k in range(16)])
        assert e16 == pytest.approx(0.9, abs=1e-9), (i, j)
        fine = lambda g: np.mean([head_on_restitution(w2, g, p.dt, (k + 0.5) / 256) for k in range(256)])  # noqa: E731
        worst_on = max(worst_on, abs(fine(p.gamman[i][j]) / 0.9 - 1))
        worst_off = max(worst_off, abs(fine(p.gamman_analytic[i][j]) / 0.9 - 1))
    assert worst_on < CALIBRATED_TOL < worst_off


def test_no_damping_reaches_epsilon_near_the_stability_edge():
    kn, meff = 4e6, 0.0785
    with pytest.raises(ValueError, match=r"no damping up to ζ = 0.6 .*ω_0 dt = 1.8"):
        calibrated_gamman(kn, meff, 0.9, 1.8 / math.sqrt(kn / meff))
    cfg = paper(dt_over_tcoll=0.2, calibrate_damping=True)
    with pytest.raises(ConfigError, match="time.dt_over_tcoll"):  # the time step bound comes first
        derive(cfg, 3.6, 1)


@pytest.mark.parametrize("omega_dt", [1.0, 1.23, 1.5])
def test_the_least_damping_that_reaches_epsilon_where_the_restitution_is_not_monotonic(omega_dt):
    """Towards the stability edge the discrete restitution falls with γ_n and then rises again: at
    ω_0 dt = 1 a collision damped to ζ = 0.6 does not even end, so that the bracket [0, ζ = 0.6] fails.
    The calibration takes the least γ_n that reaches ε.  Its phases then spread past 1 (a collision
    gains energy), which is why the config bounds the step (postproc.pages.speed tabulates it)."""
    kn, meff = 4e6, 0.0785
    w0 = math.sqrt(kn / meff)
    dt = omega_dt / w0
    g = calibrated_gamman(kn, meff, 0.9, dt)
    e = discrete_restitution(kn, meff, g, dt)
    assert e.mean() == pytest.approx(0.9, abs=1e-9)
    less = np.linspace(0.0, g, 40, endpoint=False)  # no smaller damping reaches it
    assert all(discrete_restitution(kn, meff, x, dt).mean() > 0.9 for x in less)
    assert (e.max() > 1.0) == (omega_dt > 1.1)


def test_the_restitution_over_disk_pairs_is_the_discrete_map_and_one_damping_widens_it():
    """restitution_over_pairs: at the paper's small step it is the continuous range (restitution_spread) to
    2e-4; at fast14's step the class-centre collisions lie inside it; one damping for all pairs widens it."""
    from settings.config import deep_merge, load_config
    from decks.params import derive, restitution_over_pairs
    paper = derive(load_config(REPO / "config.yaml", "paper"), 3.6, 1)
    lo, hi = restitution_over_pairs(paper)
    assert lo == pytest.approx(paper.restitution_spread[0], abs=2e-4) and hi == pytest.approx(paper.restitution_spread[1], abs=2e-4)
    fast = derive(load_config(REPO / "config.yaml", "fast14"), 3.6, 1)
    lo, hi = restitution_over_pairs(fast)
    centre = fast.restitution_discrete["phase_mean"]
    assert lo <= centre[0] <= centre[1] <= hi and lo < fast.restitution < hi
    one = derive(deep_merge(load_config(REPO / "config.yaml", "fast14"), {"disks": {"size_classes": 1}}), 3.6, 1)
    lo1, hi1 = restitution_over_pairs(one)
    assert hi1 - lo1 > 2 * (hi - lo)
