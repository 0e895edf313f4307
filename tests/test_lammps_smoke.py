"""Real LAMMPS runs of the tiny silo (engine: lammps) through the same templates, runner and parsers as
LIGGGHTS' (tests/test_liggghts_smoke.py): postproc does not know which engine ran."""

import numpy as np
import pytest

from settings.config import ConfigError, deep_merge, load_config
from decks.params import derive
from decks.provenance import engine_version, physics_hash
from decks.render import render_files
from runfiles.avalanches import chain_events, run_table
from runfiles.parsers import iter_dump_frames, read_exit_files, read_reinjections

from conftest import REPO, TINY_CONFIG, snakemake
from test_liggghts_smoke import run_chain, segments


def lammps_config(**over):
    return deep_merge(load_config(TINY_CONFIG), {"engine": "lammps", **over})


@pytest.fixture(scope="module")
def lammps_run(tmp_path_factory):
    base = tmp_path_factory.mktemp("lammps")
    p = derive(lammps_config(), 3.0, 3)
    with open(base / "log.txt", "w") as log:
        run = run_chain(p, base, log)
    return p, run


def test_a_lammps_run_ends_after_its_avalanches_across_segments(lammps_run):
    p, run = lammps_run
    ev = chain_events(segments(run))
    assert (ev.kind == "error").sum() == 0 and ev.kind.iloc[-1] == "end" and ev.reason.iloc[-1] == "done"
    assert (ev.kind == "jam").sum() == p.avalanches + 1 and len(run_table(run)) == p.avalanches
    taps, ends = ev[ev.kind == "tap"].time.to_numpy(), ev[ev.kind == "tapend"].time.to_numpy()
    assert ends - taps == pytest.approx(np.full(len(taps), p.tap_steps * p.dt), abs=1e-6)


def test_lammps_jams_are_jammed_keep_every_disk_and_carry_the_disks_masses(lammps_run):
    p, run = lammps_run
    for f in (f for s in segments(run) for f in iter_dump_frames(s / "jams.dump")):
        assert sorted(f["id"]) == list(range(1, p.n + 1))
        assert np.hypot(f["vx"], f["vy"]).max() < p.v_jam
        on_floor = np.abs(f["x"]) > p.hole / 2 + f["radius"]
        assert (f["y"][on_floor] - f["radius"][on_floor] > -p.max_wall_overlap).all()  # the guard the runner applies
    re = read_reinjections(segments(run)[0] / "reinjected.txt")
    d = 2.0 * np.sqrt(re["mass"].to_numpy() / (np.pi * p.density))  # σ π r², not a sphere's mass
    assert ((d >= p.d_min - 1e-9) & (d <= p.d_max + 1e-9)).all()
    exits = read_exit_files(segments(run)[1])
    assert len(exits) > 0 and (exits["y"] < p.y_reinject).all()


def test_the_engine_enters_the_physics_hash_and_the_deck():
    lig, lmp = load_config(TINY_CONFIG), lammps_config()
    assert physics_hash(lig, "v") != physics_hash(lmp, "v")
    assert engine_version("lammps").startswith("LAMMPS (")
    deck = render_files(derive(lmp, 3.0, 3))["in.silo"]
    assert "wall/gran/region granular hooke" in deck and "nve/sphere disc" in deck and "mesh/surface" not in deck
    assert "density/disc" in deck


def test_lammps_refuses_liggghts_only_physics():
    with pytest.raises(ConfigError, match="LAMMPS does not have"):
        derive(lammps_config(contact={"normal_model": "hysteresis", "kt_over_kn": 1.0}), 3.0, 3)


def test_the_repositorys_workflow_plans_a_lammps_sweep_beside_its_liggghts_ledgers():
    """`./run sweep --config engine=lammps` with the committed ledgers (of LIGGGHTS presets, whose analyses
    the variants and docs rules read at parse time): the plan is the default preset's @lammps folder."""
    out = snakemake(REPO, "-n", "--nolock", "--cores", "2", "--config", "engine=lammps", check=False)
    text = out.stdout + out.stderr
    assert out.returncode == 0, text[-3000:]
    assert "results/quick@lammps/" in text and "results/quick/" not in text


# ---- the classic kernel (contact.lammps_pair: hooke_history), the engines benchmark's kernel-ceiling row

def classic_config(**over):
    return deep_merge(lammps_config(disks={"size_classes": 1}, contact={"lammps_pair": "hooke_history"}), over)


def test_the_classic_kernel_is_one_pair_style_line_and_refuses_what_it_cannot_hold():
    p = derive(classic_config(), 3.0, 3)
    deck = render_files(p)["in.silo"]
    line = next(x for x in deck.splitlines() if x.startswith("pair_style"))
    style, *values = line.split()[1:]
    assert style == "gran/hooke/history" and values[-1] == "1"
    assert [float(v) for v in values[:-1]] == pytest.approx([p.kn, p.kt, p.gamman[0][0], p.gammat[0][0], p.friction],
                                                            rel=1e-9)
    assert "pair_coeff      * *" in deck and "pair_style      granular" not in deck
    assert physics_hash(classic_config(), "v") != physics_hash(lammps_config(disks={"size_classes": 1}), "v")
    with pytest.raises(ConfigError, match="use engine: lammps"):
        derive(deep_merge(load_config(TINY_CONFIG), {"contact": {"lammps_pair": "hooke_history"}}), 3.0, 3)
    with pytest.raises(ConfigError, match="disks.size_classes = 4 asks one per class pair"):
        derive(classic_config(disks={"size_classes": 4}), 3.0, 3)


def test_the_classic_kernel_collides_head_on_exactly_as_pair_granular_with_one_damping():
    """A head-on collision never reaches the Coulomb cap, where the two kernels differ: in real LAMMPS runs
    both give the same restitution and contact time, to rounding."""
    from decks.refdem import scenes as S
    out = []
    for cfg in (lammps_config(disks={"size_classes": 1}), classic_config()):
        p = derive(cfg, 3.0, 3)
        sc = S.disk_disk(p, p.v0, phase=0.5)
        out.append(S.collision_observables(S.run_lammps(sc, p), sc))
    assert 0.5 < out[0]["restitution_n"] < 1.0
    assert out[1]["restitution_n"] == pytest.approx(out[0]["restitution_n"], rel=1e-9)
    assert out[1]["contact_time"] == pytest.approx(out[0]["contact_time"], rel=1e-9)


def test_a_silo_run_with_the_classic_kernel_ends_after_its_avalanches(tmp_path):
    p = derive(classic_config(), 3.0, 3)
    with open(tmp_path / "log.txt", "w") as log:
        run = run_chain(p, tmp_path, log)
    ev = chain_events(segments(run))
    assert (ev.kind == "error").sum() == 0 and ev.reason.iloc[-1] == "done"
    assert len(run_table(run)) == p.avalanches
