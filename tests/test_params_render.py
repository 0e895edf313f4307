import json
import math
import os
import re
import subprocess
import sys

import numpy as np
from hypothesis import given, settings, strategies as st

from decks import geometry
from settings.config import load_config
from decks.params import _coprime_stride, derive
from decks.render import render_files, write_deck

from conftest import REPO, TINY_CONFIG


def paper(R=3.6, seed=1):
    return derive(load_config(REPO / "config.yaml", "paper"), R, seed)


def test_collision_time_and_time_step_follow_the_paper():
    p = paper()
    m = 0.8 * math.pi * 0.5**2 / 4.0  # σ π d²/4 with d = 0.5: 0.157 g
    assert math.isclose(p.m_ave, m)
    assert math.isclose(p.t_coll, math.pi * math.sqrt(m / 4e6))
    assert math.isclose(p.dt, 0.01 * p.t_coll)
    assert math.isclose(p.t0, math.sqrt(0.5 / 981.0)) and math.isclose(p.v0, 981.0 * p.t0)
    assert math.isclose(p.v_jam, p.v0 / 8) and math.isclose(p.jam_quiet_time, 8 * p.t0)


def test_damping_gives_the_configured_restitution_at_every_class_pair():
    p = paper()
    d = np.asarray(p.class_diameters)
    m = p.density * math.pi * d**2 / 4
    g = np.asarray(p.gamman)
    for a in range(p.n_classes):
        for b in range(p.n_types):
            meff = m[a] if b == p.wall_type - 1 else m[a] * m[b] / (m[a] + m[b])
            w0 = math.sqrt(p.kn / meff)
            z = g[a, b] / (2 * w0)
            e = math.exp(-math.pi * z / math.sqrt(1 - z * z))
            assert abs(e - 0.9) < 1e-12
    lo, hi = p.restitution_spread
    assert 0.895 < lo < 0.9 < hi < 0.905  # within a class the restitution stays within 0.5 %


def test_tap_lasts_half_a_period_minus_one_step():
    p = paper()
    assert p.tap_steps == round(0.5 / 8.0 / p.dt) - 1
    assert p.tap_period == 2 * (p.tap_steps + 1) * p.dt  # closes the wiggle (tests/test_tap.py)


@settings(deadline=None)  # a stall of the loaded machine is not a failure
@given(st.integers(min_value=1, max_value=400))
def test_slot_stride_visits_every_slot(n):
    s = _coprime_stride(n)
    assert sorted((k * s) % n for k in range(n)) == list(range(n))


def test_initial_grid_has_no_overlap_and_stays_in_the_silo():
    p = paper(seed=7)
    pk = geometry.initial_packing(p)
    assert len(pk.ids) == 2000
    r = pk.diameters / 2
    assert (pk.diameters >= p.d_min).all() and (pk.diameters <= p.d_max).all()
    assert (pk.x - r > -p.width / 2).all() and (pk.x + r < p.width / 2).all() and (pk.y - r > 0).all()
    pos = np.c_[pk.x, pk.y]
    dist = np.linalg.norm(pos[:, None] - pos[None], axis=-1)
    np.fill_diagonal(dist, np.inf)
    assert (dist > r[:, None] + r[None]).all()
    assert (pk.types >= 1).all() and (pk.types <= p.n_classes).all()


def test_seed_changes_the_packing_and_is_reproducible():
    a, b, c = (geometry.initial_packing(paper(seed=s)) for s in (1, 1, 2))
    assert np.array_equal(a.diameters, b.diameters)
    assert not np.array_equal(a.diameters, c.diameters)


def test_rendered_deck_is_complete_and_consistent(tmp_path):
    p = derive(load_config(TINY_CONFIG), 2.8, 1)
    out = write_deck(p, tmp_path / "deck")
    files = {f.name for f in out.iterdir()}
    assert files == {"in.silo", "inject.in", "data.silo", "silo.stl", "lid.stl", "count.stl", "params.json"}
    deck = (out / "in.silo").read_text()
    assert "{{" not in deck and "{%" not in deck
    assert "pair_style      gran model hooke/stiffness tangential history" in deck
    assert "dimension       2" in deck and "fix             twod all enforce2d" in deck
    assert f"timestep        {p.dt:.12g}" in deck
    assert f"wiggle amplitude 0.0 {p.tap_amplitude:.12g} 0.0 period {p.tap_period:.17g}\n" in deck
    data = (out / "data.silo").read_text()
    assert f"{p.n} atoms" in data and f"{p.n_types} atom types" in data
    atoms = data.split("Atoms\n\n")[1].split("\n\nVelocities")[0].strip().splitlines()
    assert len(atoms) == p.n
    # the gamman matrix of the deck is the one of params.json
    row = re.search(r"gamman peratomtypepair \d+ &\n(.*?)\n\n", deck, re.S).group(1)
    values = [float(v) for v in row.replace("&", " ").split()]
    assert np.allclose(values, np.ravel(p.gamman), rtol=1e-11)
    # walls: the opening is the hole
    stl = (out / "silo.stl").read_text()
    xs = sorted({round(float(l.split()[1]), 9) for l in stl.splitlines() if l.startswith("vertex") and abs(float(l.split()[2])) < 1e-12})
    inner = [x for x in xs if abs(x) < p.width / 2 - 1e-9]
    assert min(abs(x) for x in inner) == round(p.hole / 2, 9)
    assert json.loads((out / "params.json").read_text())["R"] == 2.8


RENDER_IN_A_FRESH_PROCESS = """
import sys
from pathlib import Path
from settings.config import load_config
from decks.params import derive
from decks.render import write_deck
write_deck(derive(load_config(sys.argv[1]), 2.8, 1), Path("deck"))
"""


def test_rendering_is_deterministic(tmp_path):
    """The deck folder is the same bytes whatever the process: two fresh interpreters with different hash
    seeds (set and dict-of-str order), working directories, time zones and locales, and this process."""
    decks = {}
    for seed, where, tz, lang in (("1", "a", "UTC", "C"), ("2", "b/c", "Asia/Kolkata", "C.UTF-8")):
        cwd = tmp_path / where
        cwd.mkdir(parents=True)
        env = dict(os.environ, PYTHONHASHSEED=seed, PYTHONPATH=str(REPO), TZ=tz, LC_ALL=lang, LANG=lang)
        out = subprocess.run([sys.executable, "-c", RENDER_IN_A_FRESH_PROCESS, str(TINY_CONFIG)], cwd=cwd, env=env,
                             capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        decks[where] = {f.name: f.read_bytes() for f in sorted((cwd / "deck").iterdir())}
    here = {name: text.encode("utf-8") for name, text in render_files(derive(load_config(TINY_CONFIG), 2.8, 1)).items()}
    assert set(decks["a"]) == set(here) == {"in.silo", "inject.in", "data.silo", "silo.stl", "lid.stl", "count.stl", "params.json"}
    for name in sorted(here):
        assert decks["a"][name] == decks["b/c"][name], f"{name} differs between PYTHONHASHSEED=1 in a/ and =2 in b/c/"
        assert decks["a"][name] == here[name], f"{name} differs between a fresh process and the test's"


def test_wall_segments_are_short_and_cover_the_panels():
    p = paper()
    segs = geometry.silo_segments(p)
    lengths = [math.hypot(x1 - x0, y1 - y0) for x0, y0, x1, y1 in segs]
    assert max(lengths) <= p.mesh_segment + 1e-12
    bottom = sum(L for (x0, y0, x1, y1), L in zip(segs, lengths) if y0 == y1 == 0.0)
    assert math.isclose(bottom, p.width - p.hole)
