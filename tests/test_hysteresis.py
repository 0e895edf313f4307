"""hooke/hysteresis without a dashpot (contact.normal_model = hysteresis): its closed forms, the
coefficients the decks give it, and both engines on its cross-check scenes."""

import copy
import math

import pytest

from decks import hysteresis as H
from settings.config import ConfigError, load_config
from decks.params import derive, disk_mass
from decks.refdem import scenes as S
from decks.refdem.hysteresis_check import hysteresis_crosscheck
from decks.render import render_files

from conftest import REPO


@pytest.fixture(scope="module")
def cfg():
    return load_config(REPO / "config.yaml", "fast_hyst")


@pytest.fixture(scope="module")
def p(cfg):
    return derive(cfg, 3.6, 1)


@pytest.mark.parametrize("kn,reff,meff,v", [(4e6, 0.125, 0.0785, 22.1), (4e5, 0.25, 0.157, 5.0), (1e8, 0.1, 0.01, 100.0)])
def test_youngs_modulus_inverts_hookes_stiffness(kn, reff, meff, v):
    y = H.yeff_for_kn(kn, reff, meff, v)
    assert H.hooke_kn(y, reff, meff, v) == pytest.approx(kn, rel=1e-12)
    yd, yw = H.youngs_moduli(y, 0.6 * y, 0.25)
    assert H.yeff_of(yd, yd, 0.25) == pytest.approx(y, rel=1e-12)
    assert H.yeff_of(yd, yw, 0.25) == pytest.approx(0.6 * y, rel=1e-12)


@pytest.mark.parametrize("K,eps", [(3.0, 0.9), (1.5, 0.9), (10.0, 0.5), (1.05, 0.99)])
def test_the_plasticity_depth_gives_epsilon_at_the_chosen_speed(K, eps):
    kn, meff, reff, v = 4e6, 0.08, 0.125, 22.0
    phi = H.phi_for_restitution(K, eps, kn, meff, reff, v)
    dlim = H.delta_lim(K, phi, reff)
    assert H.restitution(v, kn, meff, K, dlim) == pytest.approx(eps, rel=1e-12)
    # slower impacts are more elastic, faster ones less, up to δ_lim; continuous there
    assert H.restitution(0.1 * v, kn, meff, K, dlim) > eps > H.restitution(1.5 * v, kn, meff, K, dlim)
    v_lim = dlim / math.sqrt(meff / kn)
    assert H.restitution(v_lim * (1 - 1e-9), kn, meff, K, dlim) == pytest.approx(
        H.restitution(v_lim * (1 + 1e-9), kn, meff, K, dlim), rel=1e-6)
    assert H.restitution(v_lim, kn, meff, K, dlim) == pytest.approx(math.sqrt(1 / K), rel=1e-9)


def test_a_cap_below_one_over_epsilon_squared_is_refused(cfg):
    with pytest.raises(ValueError, match="must exceed 1/ε²"):
        H.phi_for_restitution(1.2, 0.9, 4e6, 0.08, 0.125, 22.0)
    c = copy.deepcopy(cfg)
    c["contact"]["hysteresis_kmax"] = 1.2
    with pytest.raises(ConfigError, match=r"contact.hysteresis_kmax = 1.2 must exceed 1/ε²"):
        derive(c, 3.6, 1)


@pytest.mark.parametrize("section,key,value,match", [
    ("contact", "kt_over_kn", 0.333333, r"contact.kt_over_kn = 0.333333: LIGGGHTS' hooke/hysteresis sets k_t = k_n"),
    ("time", "calibrate_damping", True, r"time.calibrate_damping calibrates the dashpot"),
    ("time", "dt_over_tcoll", 0.1, r"time.dt_over_tcoll = 0.1: .* stability limit"),
])
def test_settings_the_law_cannot_have_are_refused(cfg, section, key, value, match):
    c = copy.deepcopy(cfg)
    c[section][key] = value
    with pytest.raises(ConfigError, match=match):
        derive(c, 3.6, 1)


def test_the_mean_pair_and_the_mean_disk_on_the_wall_load_at_kappa(p):
    hy = p.hysteresis
    m = float(disk_mass(p.d_ave, p.density))
    pair = H.hooke_kn(H.yeff_of(hy["youngs_disk"], hy["youngs_disk"], hy["poisson"]), p.d_ave / 4, m / 2, p.v0)
    wall = H.hooke_kn(H.yeff_of(hy["youngs_disk"], hy["youngs_wall"], hy["poisson"]), p.d_ave / 2, m, p.v0)
    assert pair == pytest.approx(p.kn, rel=1e-12) and wall == pytest.approx(p.kn, rel=1e-12)
    lo, hi = hy["kn_range"]
    assert 0.85 * p.kn < lo < p.kn < hi < 1.15 * p.kn  # ±10 % diameters: r_eff^(2/5) m_eff^(1/5)
    lo, hi = hy["restitution_v0_range"]
    assert abs(lo - p.restitution) < 2e-3 and abs(hi - p.restitution) < 2e-3
    assert p.kt == p.kn and all(v == 0 for row in p.gamman for v in row) and all(v == 0 for row in p.gammat for v in row)


def test_the_deck_uses_the_law_everywhere(p):
    deck = render_files(p)["in.silo"]
    assert "pair_style      gran model hooke/hysteresis tangential history" in deck
    assert deck.count("wall/gran model hooke/hysteresis tangential history") == 3
    assert "hooke/stiffness" not in deck and "peratomtypepair 9 &" in deck
    for prop in ("youngsModulus peratomtype", "coefficientMaxElasticStiffness", "coefficientAdhesionStiffness",
                 "coefficientPlasticityDepth", "characteristicVelocity scalar", "soft_particles  yes"):
        assert prop in deck, prop


@pytest.fixture(scope="module")
def table(p):
    return hysteresis_crosscheck(p, quick=True)


def test_both_engines_integrate_the_law_and_match_its_closed_forms(table):
    assert len(table) >= 20
    bad = [f"{r['scene']}: {r['quantity']}" for r in table if not r["holds"]]
    assert not bad, bad
    assert max(r["engines_rel_diff"] for r in table) < 1e-6


def test_restitution_falls_with_speed_and_is_epsilon_at_v0(table, p):
    rows = {r["speed_v0"]: r["liggghts"] for r in table
            if r["scene"].startswith("7 ") and not r["wall"] and r["quantity"] == "restitution_n"}
    assert rows[1.0] == pytest.approx(p.restitution, abs=1e-3)
    assert rows[0.1] > 0.98 and rows[0.1] > rows[1.0] > rows[10.0]


def test_the_pressed_disk_reloads_on_its_unloading_line(table):
    """Plain Hooke would swing between 0.5 and 1.5 static overlaps about 1.0 and never stop there;
    the hysteresis law loads to 1.5 once, then swings between 1.1 and 1.5 elastically."""
    rows = {r["quantity"]: r for r in table if r["scene"].startswith("8 ")}
    assert rows["max_overlap"]["liggghts"] == pytest.approx(1.5, rel=1e-4)
    assert rows["min_overlap"]["liggghts"] == pytest.approx(1.1, rel=1e-3)
    assert rows["mean_overlap"]["liggghts"] == pytest.approx(1.3, rel=1e-3)
    assert rows["late_max / max (no decay)"]["liggghts"] == pytest.approx(1.0, abs=1e-4)


def test_a_frictionless_wall_keeps_the_tangential_velocity(cfg):
    c = copy.deepcopy(load_config(REPO / "config.yaml", "fast_wmu0"))
    q = derive(c, 3.6, 1)
    deck = render_files(q)["in.silo"]
    rows = deck.split("coefficientFriction peratomtypepair 9 &\n")[1].split("\n")[:9]
    assert all(row.split()[:-2] == ["0.5"] * 8 and row.split()[-2] == "0" for row in rows[:8])
    assert rows[8].split()[:9] == ["0"] * 9
    sc = S.disk_wall(q, q.v0, 45)
    for engine in (S.run_liggghts, S.run_reference):
        ob = S.collision_observables(engine(sc, q), sc)
        assert ob["restitution_t"] == pytest.approx(-1.0, abs=1e-9) and abs(ob["omega_after"][0]) < 1e-9
