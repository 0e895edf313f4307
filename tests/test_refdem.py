"""The reference DEM against LIGGGHTS on every cross-check scene, and the contact law's invariants."""

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from settings.config import load_config
from decks.params import derive
from decks.refdem import crosscheck as X
from decks.refdem.contact import ContactParams, hooke_history
from decks.render import contact_tables

from conftest import REPO


@pytest.fixture(scope="module")
def p():
    return derive(load_config(REPO / "config.yaml", "paper"), 3.6, 1)


@pytest.fixture(scope="module")
def table(p):
    return X.crosscheck(p)


@pytest.fixture(scope="module")
def conv(p):
    return X.convergence(p)


def rows(table, prefix, quantity=None):
    sub = table[table.scene.str.startswith(prefix)]
    return sub if quantity is None else sub[sub.quantity.str.startswith(quantity)]


def test_every_crosscheck_holds(table):
    bad = table[~table.holds]
    assert bad.empty, bad[["scene", "quantity", "engines_rel_diff", "liggghts_vs_analytic"]].to_string()
    assert len(table) > 90


@pytest.mark.parametrize("prefix", ["1 ", "2 ", "3 "])
def test_collisions_agree_between_engines_within_0_1_percent(table, prefix):
    for q in ("restitution_n", "contact_time", "max_overlap"):
        sub = rows(table, prefix, q)
        assert len(sub) >= 3
        assert (sub.engines_rel_diff < 1e-3).all()
        assert (sub.engines_rel_diff < X.ENGINE_TOL).all()  # what is actually reached


def test_analytic_restitution_is_recovered_within_half_a_percent(table, p):
    for prefix in ("1 ", "3 disk-wall"):
        sub = rows(table, prefix, "restitution_n")
        assert np.allclose(sub.analytic, p.restitution)
        assert (sub.liggghts_vs_analytic < 5e-3).all() and (sub.reference_vs_analytic < 5e-3).all()


def test_oblique_collisions_span_sticking_and_sliding(table):
    beta = rows(table, "2 ", "restitution_t")
    assert beta.liggghts.max() > 0.8 and beta.liggghts.min() < -0.5  # rolling-back (sticking) to gross sliding
    assert (beta.engines_rel_diff < X.ENGINE_TOL).all()
    spin = rows(table, "2 ", "omega_after")
    assert (spin.engines_rel_diff < X.ENGINE_TOL).all() and (spin.liggghts.abs() > 1).all()


def test_static_overlaps_match_m_g_over_kappa(table):
    sub = rows(table, "4 column")
    assert len(sub) == 6
    assert (sub.liggghts_vs_analytic < 5e-3).all() and (sub.engines_rel_diff < X.ENGINE_TOL).all()


def test_liggghts_uses_the_disk_moment_of_inertia_in_2d(table):
    row = rows(table, "4 rolling").iloc[0]
    assert abs(row.liggghts - 0.5) < 1e-3  # a sphere (0.4) would give 0.4
    assert row.engines_rel_diff < X.ENGINE_TOL


def test_pile_trajectories_agree_over_the_first_collisions(table, p):
    row = rows(table, "5 pile").iloc[0]
    assert row.liggghts < 1e-6  # in units of d_ave
    steps, dev = np.asarray(row.pile_steps), np.asarray(row.pile_deviation)
    assert dev[steps <= X.COMPARE_STEPS].max() < 1e-6 * p.d_ave


def test_restitution_error_shrinks_with_the_time_step(conv):
    for engine in ("liggghts", "reference"):
        err = conv[conv.engine == engine].sort_values("dt_over_tcoll").restitution_error.to_numpy()
        assert (np.diff(err) > 0).all()  # larger dt, larger error
    order = X.convergence_order(conv)
    assert 0.8 < order < 2.5


def test_collide_cli_json():
    out = subprocess.run([sys.executable, "-m", "decks.refdem", "collide", "--vn", "1", "--angle", "30", "--json"],
                         cwd=REPO, capture_output=True, text=True, check=True)
    res = json.loads(out.stdout)
    assert {"restitution_n", "restitution_t", "contact_time", "max_overlap", "v_after", "omega_after"} <= set(res)
    assert res["analytic"]["restitution_n"] == pytest.approx(0.9)
    assert 0.85 < res["restitution_t"] < 0.9
    bad = subprocess.run([sys.executable, "-m", "decks.refdem", "collide", "--vn", "1", "--angle", "95"],
                         cwd=REPO, capture_output=True, text=True)
    assert bad.returncode == 2 and "--angle" in bad.stderr


def test_crosscheck_cli_writes_its_outputs(tmp_path):
    out = subprocess.run([sys.executable, "-m", "decks.refdem", "crosscheck", "--quick", "--out", str(tmp_path)],
                         cwd=REPO, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    for name in ("table.md", "table.csv", "convergence.csv", "crosscheck.png", "meta.json"):
        assert (tmp_path / name).stat().st_size > 100
    assert "| yes |" in (tmp_path / "table.md").read_text()


# ---- the contact law on its own

@pytest.fixture(scope="module")
def law(p):
    return ContactParams.from_tables(contact_tables(p)), p


@settings(max_examples=200, deadline=None)
@given(overlap=st.floats(1e-6, 1e-2), vn=st.floats(-50, 50), vt=st.floats(-50, 50), spin=st.floats(-50, 50),
       shear=st.floats(-1e-2, 1e-2), angle=st.floats(0, 2 * np.pi))
def test_coulomb_cap_and_tangent_plane(law, overlap, vn, vt, spin, shear, angle):
    params, p = law
    en = np.array([[np.cos(angle), np.sin(angle)]])
    tang = np.array([[-np.sin(angle), np.cos(angle)]])
    v = vn * en + vt * tang
    res = hooke_history(en, np.array([overlap]), v, np.array([spin]), np.array([0.08]), np.array([4]), np.array([4]),
                        shear * tang, params, p.dt)
    assert abs(res.shear[0] @ en[0]) < 1e-12 * max(1.0, np.abs(res.shear).max())  # spring stays in the tangent plane
    spring = p.kt * np.linalg.norm(res.shear[0])
    assert spring <= p.friction * abs(res.fn[0]) * (1 + 1e-9) + 1e-12  # the stored spring never exceeds Coulomb


def test_swapping_the_disks_flips_the_force(law):
    params, p = law
    en = np.array([[0.6, 0.8]])
    args = dict(overlap=np.array([1e-3]), spin=np.array([3.0]), meff=np.array([0.08]), itype=np.array([3]),
                jtype=np.array([5]), shear=np.array([[0.0, 0.0]]), params=params, dt=p.dt)
    a = hooke_history(en, v_rel=np.array([[-10.0, 4.0]]), **args)
    b = hooke_history(-en, v_rel=np.array([[10.0, -4.0]]), **dict(args, itype=np.array([5]), jtype=np.array([3])))
    assert np.allclose(a.force, -b.force) and np.allclose(a.tor, b.tor)
