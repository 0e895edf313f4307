"""The benchmark command on the tiny silo: it runs, measures and compares (correctness only)."""

import json
import subprocess
import sys

import pandas as pd
import pytest

from settings.config import deep_merge, load_config
from decks.params import derive
from decks.provenance import cpu_model
from decks.refdem import scenes as S
from decks.refdem.crosscheck import phase_mean_restitution

from conftest import REPO, TINY_CONFIG


def test_benchmark_measures_cost_and_error(tmp_path):
    out = subprocess.run([sys.executable, "-m", "decks.benchmark", "--config", str(TINY_CONFIG), "--base", "tiny",
                          "--R", "2.8", "--avalanches", "2", "--only", "dt = 0.05 t_coll", "no jam dumps",
                          "--out", str(tmp_path)], cwd=REPO, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    tab = pd.read_csv(tmp_path / "table.csv")
    assert list(tab.setting) == ["reference", "dt = 0.05 t_coll", "no jam dumps"]
    ref, dt, nodump = (tab.iloc[i] for i in range(3))
    # each setting's collision is the one of its own time step: recomputed here with the reference DEM
    p = derive(load_config(TINY_CONFIG), 2.8, 1)
    for row in (ref, dt):
        sc = S.disk_disk(p, p.v0, dt=row["dt"])
        assert row.restitution_one_phase == pytest.approx(
            S.collision_observables(S.run_reference(sc, p), sc)["restitution_n"], rel=1e-9)
    # the restitution the front uses is the mean over where contacts start between steps
    q = derive(deep_merge(load_config(TINY_CONFIG), {"time": {"dt_over_tcoll": 0.05}}), 2.8, 1)
    assert dt.restitution == pytest.approx(phase_mean_restitution(q, False, S.run_reference), rel=1e-9)
    assert abs(dt.restitution - dt.restitution_one_phase) > 1e-4  # the one phase is not the mean
    assert dt.dt_over_tcoll == pytest.approx(0.05, rel=1e-9)
    assert dt.err_restitution == pytest.approx(abs(dt.restitution - ref.restitution) / ref.restitution, rel=1e-9)
    assert dt.err_restitution_one_phase > 1e-3  # a coarser step changes the one collision ...
    assert dt.err_restitution < dt.err_restitution_one_phase / 3  # ... far more than the phase mean
    # without jam dumps the physics is that of the reference to the last digit
    assert nodump.err_restitution == 0 and nodump.mean_s == ref.mean_s and nodump.discharge_rate == ref.discharge_rate
    # each run's own CPU, not its neighbour's too (two run at a time; a single-rank run uses ≤ 1 core)
    assert ((tab.cpu_share > 0.05) & (tab.cpu_share < 1.05)).all(), tab.cpu_share.tolist()
    assert (tab.core_s_per_sim_s > 0).all() and (tab.disk_steps_per_s > 1e4).all()
    assert 0.3 < tab.packing_fraction.min() <= tab.packing_fraction.max() < 0.95
    md = (tmp_path / "table.md").read_text()
    assert "throughput ratio" in md and (tmp_path / "cost_error.png").stat().st_size > 10_000


def test_the_engines_benchmark_prices_both_engines_against_the_straightforward_deck(tmp_path):
    out = subprocess.run([sys.executable, "-m", "decks.benchmark", "--config", str(TINY_CONFIG), "--engines",
                          "--engine-bases", "tiny", "tiny", "--R", "2.8", "--avalanches", "1", "--out", str(tmp_path)],
                         cwd=REPO, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    tab = pd.read_csv(tmp_path / "table.csv")
    assert list(tab.engine) == ["liggghts", "lammps", "lammps", "liggghts", "lammps", "lammps"]
    assert (tab.core_s_per_avalanche > 0).all() and (tab.disk_steps_per_s > 0).all()
    # the LAMMPS decks' collisions are LAMMPS': the same normal law, so the same restitution as LIGGGHTS'
    assert tab.restitution_one_phase[1] == pytest.approx(tab.restitution_one_phase[0], rel=1e-9)
    # the classic kernel's head-on collision is pair granular's with one damping; that one damping widens
    # the restitution's range over the disk pairs, which a damping per size-class pair keeps narrow
    assert tab.setting[5].endswith("classic gran/hooke/history, one damping")
    assert tab.restitution_one_phase[5] == pytest.approx(tab.restitution_one_phase[2], rel=1e-9)
    spread = tab.restitution_pairs_max - tab.restitution_pairs_min
    assert spread[5] > 3 * spread[1] and spread[5] == pytest.approx(spread[2], rel=1e-9)
    md = (tmp_path / "table.md").read_text()
    assert "against the straightforward LAMMPS deck" in md and "Workflow overhead" not in md
    # the CPU the costs were measured on, as each ledger run records its own (costs of two CPUs differ)
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert meta["machine"].startswith(f"{cpu_model()}, ") and f"on {meta['machine']}" in md
