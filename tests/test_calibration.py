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


def test_calibrated_presets_keep_the_decks_of_the_others():
    base = derive(paper(), 3.6, 1)
    assert base.gamman == base.gamman_analytic


def test_no_damping_reaches_epsilon_near_the_stability_edge():
    kn, meff = 4e6, 0.0785
    with pytest.raises(ValueError, match=r"no damping up to ζ = 0.6 .*ω_0 dt = 1.5"):
        calibrated_gamman(kn, meff, 0.9, 1.5 / math.sqrt(kn / meff))
    cfg = paper(dt_over_tcoll=0.2, calibrate_damping=True)
    with pytest.raises(ConfigError, match="time.dt_over_tcoll"):  # the time step bound comes first
        derive(cfg, 3.6, 1)
