"""Speed against error: every knob that trades one for the other, measured side by side.

    python -m decks.benchmark [--base paper] [--R 3.6] [--avalanches 6] [--jobs 2] --out results/benchmark
    python -m decks.benchmark --engines [--R 3.6] [--avalanches 6] --out results/benchmark_engines

Each setting is the base preset with one change (time step, stiffness, neighbour skin, check
interval, jam constant c, jam dumps, and κ with dt together). All settings run the
real silo deck at R with the same seed, `--jobs` at a time, so that every timing is taken
under the same load in one invocation. For each setting:

- cost: core-seconds per simulated second of the discharging silo (after the relaxation),
  disk-steps per core-second, core-seconds per avalanche: CPU seconds of LIGGGHTS (the wall
  interval times the segment's CPU share), so that a machine shared with other work still
  prices each setting by the cores it used;
- error against the base setting: normal restitution of a head-on binary collision averaged over
  where the contact starts between two steps (16 phases, as in a packing, where contacts start
  anywhere), the restitution and contact time of the cross-check's one scene (all LIGGGHTS at the
  setting's κ, dt and damping), mean and maximum overlap in the jammed
  packings, discharge rate during avalanches, packing fraction near the bottom, and ⟨s⟩ with
  its statistical error (a difference within the combined error says so);
- the workflow's overhead: disk-steps per second of a silo segment against a bare LIGGGHTS
  run (contacts, walls, gravity, integration only) from the same restart file.

With --engines the settings are instead LIGGGHTS and LAMMPS at config.yaml's roles.validation and
roles.stated (`paper` and `fast14`), the deck a user of LAMMPS would write straightforwardly from the paper (STRAIGHTFORWARD: one damping for all
pairs, the paper's dt, no calibration), and the kernel ceiling (KERNEL_CEILING: LAMMPS' classic
gran/hooke/history at the campaign's settings, one damping); the reference is LIGGGHTS at `paper`, and
each setting's cost is also given as a ratio to the straightforward deck's.  Each row gives the head-on
restitution's range over every disk pair its dampings allow.

Writes table.csv, table.md and cost_error.png (cost against error, Pareto front marked).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import math
import re
import shutil
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from runfiles.atomic import replace_with
from runfiles.names import TIMING

from settings.config import REPO, STATED, VALIDATION, deep_merge, load_config
from .params import derive, restitution_over_pairs
from .provenance import machine
from .refdem import scenes as S
from .refdem.crosscheck import phase_mean_restitution
from .render import contact_tables, environment, write_deck
from .run import RunError, liggghts_command, liggghts_environment, pair_overlaps, run_deck, run_measured

# soft contacts compress the 2000-disk packing beyond the runs' safety bound on overlaps (0.1 d_ave):
# raised here so that the benchmark measures the overlap instead of refusing the run
SOFT = {"max_overlap": 0.5, "max_wall_overlap": 0.5}
SETTINGS = [
    ("reference", {}),
    ("dt = 0.02 t_coll", {"time": {"dt_over_tcoll": 0.02}}),
    ("dt = 0.05 t_coll", {"time": {"dt_over_tcoll": 0.05}}),
    ("dt = 0.1 t_coll", {"time": {"dt_over_tcoll": 0.1}}),
    ("dt = 0.14 t_coll (edge)", {"time": {"dt_over_tcoll": 0.14}}),
    ("dt = 0.1 t_coll, calibrated", {"time": {"dt_over_tcoll": 0.1, "calibrate_damping": True}}),
    ("dt = 0.14 t_coll, calibrated", {"time": {"dt_over_tcoll": 0.14, "calibrate_damping": True}}),
    ("κ = 1.3e6", {"contact": {"kn": 1.3e6}}),
    ("κ = 4e5", {"contact": {"kn": 4e5}, "protocol": SOFT}),
    ("κ = 1.3e5", {"contact": {"kn": 1.3e5}, "protocol": SOFT}),
    ("κ = 4e4", {"contact": {"kn": 4e4}, "protocol": SOFT}),
    ("skin = 0.1 d_ave", {"time": {"neighbor_skin": 0.1}}),
    ("skin = 0.5 d_ave", {"time": {"neighbor_skin": 0.5}}),
    ("checks every 0.05 t0", {"protocol": {"check_every": 0.05}}),
    ("checks every 0.3 t0", {"protocol": {"check_every": 0.3}}),
    ("no jam dumps", {"output": {"jam_dump_every": 100000}}),
    ("c = 4", {"protocol": {"jam_c": 4.0}}),
    ("κ = 4e5 and dt = 0.05 t_coll", {"contact": {"kn": 4e5}, "time": {"dt_over_tcoll": 0.05}, "protocol": SOFT}),
]
# --engines: both engines at the paper's and the campaign's settings, and the deck a LAMMPS user would write
# straightforwardly from the paper (one damping for all pairs: one size class; the paper's dt; no calibration)
# (setting, the role of its base: the paper's or the campaign's settings, overrides); the bases are
# config.yaml's roles.validation and roles.stated unless --engine-bases names others
STRAIGHTFORWARD = f"LAMMPS {VALIDATION}, one damping for all pairs"
# the fastest stock kernel on the campaign's packing and step: LAMMPS' classic gran/hooke/history, which
# holds one damping for every pair (so one size class, and walls of one fix each)
KERNEL_CEILING = f"LAMMPS {STATED}, classic gran/hooke/history, one damping"
ENGINE_SETTINGS = [
    (f"LIGGGHTS {VALIDATION}", "paper", {}),
    (f"LAMMPS {VALIDATION}", "paper", {"engine": "lammps"}),
    (STRAIGHTFORWARD, "paper", {"engine": "lammps", "disks": {"size_classes": 1}}),
    (f"LIGGGHTS {STATED}", "campaign", {}),
    (f"LAMMPS {STATED}", "campaign", {"engine": "lammps"}),
    (KERNEL_CEILING, "campaign", {"engine": "lammps", "disks": {"size_classes": 1},
                                  "contact": {"lammps_pair": "hooke_history"}}),
]
OVERHEAD_REPEATS = 3
BAND_D = (2.0, 12.0)  # packing fraction measured in this band above the bottom, in d_ave


def slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_").lower()


def setting_config(base: dict, override: dict, avalanches: int) -> dict:
    cfg = deep_merge(base, override)
    cfg["sweep"] = dict(cfg["sweep"], avalanches=avalanches, segment_avalanches=avalanches)
    return cfg


def run_setting(name: str, cfg: dict, R: float, seed: int, out: Path, reuse: bool = False) -> dict:
    """Run one setting (or, with reuse, take its finished run from an earlier invocation)."""
    from runfiles.parsers import ParseError, read_events

    p = derive(cfg, R, seed)
    work = out / "runs" / slug(name)
    run, log = work / "run", work / "log.txt"
    if reuse and run.exists():
        try:
            done = read_events(run / "events.txt").reason.iloc[-1] == "done"
        except (ParseError, IndexError):
            done = False
        if done and json.loads((run / "params.json").read_text()) == json.loads(p.to_json()):
            return {"name": name, "params": p, "run": run, "log": log, "wall": float("nan")}
    if work.exists():
        shutil.rmtree(work)
    deck = write_deck(p, work / "deck")
    start = time.monotonic()
    try:
        with open(log, "w", encoding="utf-8") as fh:
            run = run_deck(deck, run, log=fh)
    except RunError as exc:
        return {"name": name, "params": p, "error": exc.reason}
    return {"name": name, "params": p, "run": run, "log": log, "wall": time.monotonic() - start}


def event_wall(timing: dict, kind: str, index: int | None = None) -> float:
    """Wall seconds into the segment at which its first event `kind` (with `index`) was reported."""
    for wall, k, i in timing["events"]:
        if k == kind and (index is None or i == index):
            return wall
    raise RunError(f"no '{kind}' event in the segment's timing.json")


def core_seconds(timing: dict, wall0: float, wall1: float) -> float:
    """CPU seconds spent between two wall stamps of a segment: the interval times the segment's
    CPU share (cpu_s / wall_s, all ranks), so that a machine shared with other work (a campaign
    under nice) still prices each setting by the cores it used, not by the wall clock."""
    return (wall1 - wall0) * timing["cpu_s"] / timing["wall_s"]


def measure(res: dict) -> dict:
    """Cost and physics observables of one finished setting."""
    from runfiles.avalanches import run_table
    from runfiles.parsers import iter_dump_frames, read_events, read_reinjections

    p, run = res["params"], res["run"]
    ev = read_events(run / "events.txt")
    timing = json.loads((run / TIMING).read_text(encoding="utf-8"))
    wall_relaxed = event_wall(timing, "relaxed")
    wall_first = event_wall(timing, "jam", 1)
    wall_end = timing["events"][-1][0]
    t_open = float(ev.loc[ev.kind == "open", "time"].iloc[0])
    t_first = float(ev.loc[ev.kind == "jam", "time"].iloc[0])
    t_end = float(ev.time.iloc[-1])
    tab = run_table(run)
    sizes = tab["size"].to_numpy()
    nz = sizes[sizes > 0]
    # discharge rate: exits over flowing time (end of the tap to the last exit before the jam)
    rj = read_reinjections(run / "reinjected.txt")
    tapends = ev[ev.kind == "tapend"].time.to_numpy()
    flow_time = exits = 0.0
    for k, row in tab.iterrows():
        if row["size"] == 0:
            continue
        t0, t1 = tapends[k], row.end
        inside = rj[(rj.time > t0) & (rj.time <= t1)]
        if len(inside):
            flow_time += float(inside.time.max()) - t0
            exits += len(inside)
    # jammed packings: overlaps and packing fraction near the bottom
    ov_max, ov_all, phis = 0.0, [], []
    lo, hi = BAND_D[0] * p.d_ave, BAND_D[1] * p.d_ave
    frames = iter_dump_frames(run / "jams.dump") if (run / "jams.dump").exists() else []
    for f in frames:
        xy, r = np.c_[f["x"], f["y"]], f["radius"]
        ov = pair_overlaps(xy, r)
        ov_max = max(ov_max, float(ov.max()) if len(ov) else 0.0)
        ov_all.append(float(ov.mean()) if len(ov) else 0.0)
        band = (f["y"] > lo) & (f["y"] < hi)
        phis.append(float(np.sum(np.pi * r[band] ** 2)) / (p.width * (hi - lo)))
    sc = S.disk_disk(p, p.v0)
    col = S.collision_observables(scene_engine(p)(sc, p), sc)
    phase_mean = _phase_mean(p)
    flow_core = core_seconds(timing, wall_relaxed, wall_end)
    flow_sim = t_end - t_open
    return {
        "setting": res["name"], "engine": p.engine, "kn": p.kn, "dt": p.dt, "dt_over_tcoll": p.dt / p.t_coll, "skin_d": p.skin / p.d_ave,
        "check_every_t0": p.check_steps * p.dt / p.t0, "jam_c": p.jam_c,
        "core_s_per_sim_s": flow_core / flow_sim,
        "disk_steps_per_s": p.n * flow_sim / p.dt / flow_core,
        "core_s_per_avalanche": core_seconds(timing, wall_first, wall_end) / max(1, len(tab)),
        "cpu_share": timing["cpu_s"] / timing["wall_s"],
        "sim_s_per_avalanche": (t_end - t_first) / max(1, len(tab)),
        "avalanches": len(tab), "null_prob": float(np.mean(sizes == 0)) if len(sizes) else np.nan,
        "mean_s": float(nz.mean()) if len(nz) else np.nan,
        "sem_s": float(nz.std(ddof=1) / math.sqrt(len(nz))) if len(nz) > 1 else np.nan,
        "discharge_rate": exits / flow_time if flow_time > 0 else np.nan,
        "packing_fraction": float(np.mean(phis)) if phis else np.nan,
        "max_overlap_d": ov_max / p.d_ave if ov_all else np.nan, "mean_overlap_d": float(np.mean(ov_all)) / p.d_ave if ov_all else np.nan,
        "restitution": phase_mean, "restitution_one_phase": col["restitution_n"], "contact_time": col["contact_time"],
        # the head-on restitution's range over every possible disk pair and disk on the wall, with the deck's
        # dampings at its step (params.restitution_over_pairs): what one damping for all pairs changes
        **dict(zip(("restitution_pairs_min", "restitution_pairs_max"), restitution_over_pairs(p))),
        "damping_calibrated": p.damping_calibrated,
        "wall_s": res["wall"],
    }


_PHASE_MEANS: dict = {}


def scene_engine(p):
    """The cross-check scenes in the setting's own engine."""
    return S.run_lammps if p.engine == "lammps" else S.run_liggghts


def _phase_mean(p) -> float:
    """The phase-averaged head-on restitution (LIGGGHTS), once per contact law and time step: the
    settings that change only the protocol share the reference's collisions."""
    key = (p.engine, p.kn, p.dt, json.dumps(p.gamman), json.dumps(p.gammat))
    if key not in _PHASE_MEANS:
        _PHASE_MEANS[key] = phase_mean_restitution(p, False, scene_engine(p))
    return _PHASE_MEANS[key]


ERROR_COLUMNS = ("restitution", "restitution_one_phase", "contact_time", "mean_overlap_d", "max_overlap_d",
                 "discharge_rate", "packing_fraction")
COLLISION_COLUMNS = ("restitution", "restitution_one_phase", "contact_time")
# the cost-error front uses the errors that a run of 8 avalanches measures well; the maximum overlap
# (one contact in a few jams) and the discharge rate (a few avalanches) mostly show chaos: their
# spread over the settings that leave the physics alone (skin, checks, c, dumps) is the noise floor
PARETO_ERRORS = ("restitution", "mean_overlap_d", "packing_fraction")
SAME_PHYSICS = ("skin", "checks", "no jam dumps", "c = ")


def errors(table: pd.DataFrame) -> pd.DataFrame:
    if "failed" not in table.columns:
        table = table.assign(failed="")
    table = table.assign(failed=table.failed.fillna(""))
    ref = table.iloc[0]
    out = table.copy()
    for c in ERROR_COLUMNS:
        out[f"err_{c}"] = (table[c] - ref[c]).abs() / abs(ref[c])
    out["worst_error"] = out[[f"err_{c}" for c in PARETO_ERRORS]].max(axis=1)
    comb = np.sqrt(table.sem_s**2 + ref.sem_s**2)
    out["mean_s_diff"] = table.mean_s - ref.mean_s
    out["mean_s_within_stat_error"] = (out.mean_s_diff.abs() <= comb)
    out["speedup_per_avalanche"] = ref.core_s_per_avalanche / table.core_s_per_avalanche
    out["speedup_per_sim_s"] = ref.core_s_per_sim_s / table.core_s_per_sim_s
    front, best = [], np.inf
    for i in out[out.failed == ""].sort_values("core_s_per_sim_s").index:
        if out.loc[i, "worst_error"] < best:
            front.append(i)
            best = out.loc[i, "worst_error"]
    out["pareto"] = out.index.isin(front)
    return out


def overhead(base: dict, R: float, seed: int, out: Path) -> dict:
    """The workflow's own cost: the silo deck's relaxation (chunked runs, checks, outputs) against a
    bare LIGGGHTS run of the same packing for the same steps (contacts, walls, gravity, integration
    only). Both start from data.silo with the opening closed and integrate the same trajectory
    (the final maximum speeds are compared to show it), so the difference in CPU seconds is
    overhead."""
    from runfiles.parsers import read_events

    cfg = setting_config(base, {}, 1)
    p = derive(cfg, R, seed)
    work = out / "overhead"
    if work.exists():
        shutil.rmtree(work)
    deck = write_deck(p, work / "deck")
    env = environment()
    bare = work / "bare"
    bare.mkdir()
    for f in ("data.silo", "silo.stl", "lid.stl"):
        shutil.copy(deck / f, bare / f)
    silo_cpus, bare_cpus = [], []
    for k in range(OVERHEAD_REPEATS):  # interleaved; the fastest of each is the least disturbed
        with open(work / f"log{k}.txt", "w", encoding="utf-8") as log:
            run_deck(deck, work / f"silo{k}", log=log)
        timing = json.loads((work / f"silo{k}" / TIMING).read_text(encoding="utf-8"))
        silo_cpus.append(core_seconds(timing, 0.0, event_wall(timing, "relaxed")))
        ev = read_events(work / f"silo{k}" / "events.txt")
        relaxed = ev[ev.kind == "relaxed"].iloc[0]
        nsteps = int(round(relaxed.time / p.dt))
        (bare / "in.silo").write_text(env.get_template("bare.in.j2").render(p=p, ct=contact_tables(p), nsteps=nsteps))
        status, stdout, cpu = run_measured(liggghts_command(1), bare, liggghts_environment())
        bare_cpus.append(cpu)
        if status != 0 or "ERROR" in stdout:
            raise RuntimeError(f"bare run failed: {stdout[-2000:]}")
    silo_cpu, bare_cpu = min(silo_cpus), min(bare_cpus)
    last = [line.split() for line in stdout.splitlines() if line.strip().startswith(str(nsteps) + " ")]
    return {"steps": nsteps, "silo_cpu_s": silo_cpu, "bare_cpu_s": bare_cpu,
            "silo_cpus_s": silo_cpus, "bare_cpus_s": bare_cpus,
            "silo_vmax_end": float(relaxed.vmax), "bare_vmax_end": float(last[-1][3]) if last else float("nan"),
            "silo_disk_steps_per_s": p.n * nsteps / silo_cpu, "bare_disk_steps_per_s": p.n * nsteps / bare_cpu,
            "ratio": bare_cpu / silo_cpu}


def markdown(tab: pd.DataFrame, ov: dict, meta: dict) -> str:
    out = [f"# Speed against error ({meta['base']} preset, R = {meta['R']}, seed {meta['seed']}, "
           f"{meta['avalanches']} avalanches per setting, {meta['jobs']} runs at a time)", "",
           f"Measured {meta['date']} on {meta['machine']}. Errors are relative to the reference setting; "
           "⟨s⟩ is compared with the combined statistical error.", "",
           "| setting | core-s / sim-s | speed-up / sim-s | disk-steps/s | core-s / avalanche | restitution (16 phases) | "
           "restitution err | one-phase restitution err | "
           "mean overlap err | max overlap err | discharge-rate err | packing-fraction err | ⟨s⟩ ± s.e. | "
           "within stat. error | Pareto |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for _, r in tab.iterrows():
        if r.failed:
            out.append(f"| {r.setting} | failed: {r.failed} |" + " |" * 13)
            continue
        out.append(f"| {r.setting} | {r.core_s_per_sim_s:.3g} | {r.speedup_per_sim_s:.2f} | {r.disk_steps_per_s:.3g} | "
                   f"{r.core_s_per_avalanche:.3g} | {r.restitution:.5f} | {r.err_restitution:.2e} | "
                   f"{r.err_restitution_one_phase:.2e} | {r.err_mean_overlap_d:.2e} | "
                   f"{r.err_max_overlap_d:.2e} | {r.err_discharge_rate:.2e} | {r.err_packing_fraction:.2e} | "
                   f"{r.mean_s:.3g} ± {r.sem_s:.2g} | "
                   f"{'yes' if r.mean_s_within_stat_error else 'no'} | {'*' if r.pareto else ''} |")
    same = tab[tab.setting.str.startswith(SAME_PHYSICS)]
    floor = ", ".join(f"{c} {same[f'err_{c}'].max():.1e}" for c in ERROR_COLUMNS if c not in COLLISION_COLUMNS)
    out += ["", "Contact time error: " + ", ".join(f"{r.setting} {r.err_contact_time:.1e}" for _, r in tab.iterrows()
                                                 if not r.failed and r.err_contact_time > 0) + "."]
    if len(same):  # the knobs' benchmark has settings that leave the contact physics alone; --engines has none
        out += ["", f"Noise floor (largest error among the settings that leave the contact physics alone, whose runs "
                f"differ only by chaos): {floor}. Errors below it are not resolved by {meta['avalanches']} avalanches."]
    out += ["", "Pareto front (*): cost per simulated second against the largest of the restitution (16 phases), "
            "mean-overlap and packing-fraction errors. ⟨s⟩ of a few avalanches resolves only gross changes; whether "
            "a preset keeps ⟨s⟩ within 10 % is the campaign's validation (`python -m postproc.stats.compare`)."]
    if STRAIGHTFORWARD in set(tab.setting):
        base = tab[tab.setting == STRAIGHTFORWARD].iloc[0]
        for _, r in tab[(tab.failed == "") & (tab.setting != STRAIGHTFORWARD)].iterrows():
            out.append(f"{r.setting} against the straightforward LAMMPS deck: {base.core_s_per_avalanche / r.core_s_per_avalanche:.2f}x "
                       f"fewer core-seconds per avalanche, {base.core_s_per_sim_s / r.core_s_per_sim_s:.2f}x per simulated second.")
    if ov is None:
        return "\n".join(out)
    out += ["", f"Workflow overhead: the silo deck relaxed its packing at {ov['silo_disk_steps_per_s']:.4g} disk-steps/s, "
            f"a bare LIGGGHTS run of the same packing and steps ({ov['steps']}) at {ov['bare_disk_steps_per_s']:.4g}: "
            f"throughput ratio {ov['ratio']:.3f}, fastest of {OVERHEAD_REPEATS} interleaved runs each in CPU seconds (silo "
            f"{', '.join(f'{w:.1f}' for w in ov['silo_cpus_s'])} s, bare {', '.join(f'{w:.1f}' for w in ov['bare_cpus_s'])} s; "
            f"same trajectory: final v_max {ov['silo_vmax_end']:.6g} and {ov['bare_vmax_end']:.6g} cm/s).", ""]
    return "\n".join(out)


def figure(tab: pd.DataFrame, path: Path) -> None:
    """Cost against error, one numbered point per setting and a key beside the axes (no label can
    lie on another). The reference is a vertical line at its cost, not a point at an invented error;
    settings whose errors are all zero (the same physics to the last digit) sit on the bottom strip."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tab = tab[tab.failed == ""].reset_index(drop=True)
    ref = tab[tab.setting == "reference"]
    others = tab[tab.setting != "reference"].reset_index(drop=True)
    fig, (ax, key) = plt.subplots(1, 2, figsize=(11, 5.5), gridspec_kw={"width_ratios": [2.2, 1]})
    exact = others.worst_error <= 0
    floor = 0.5 * others.loc[~exact, "worst_error"].min() if (~exact).any() else 1e-3
    if len(ref):
        ax.axvline(float(ref.core_s_per_sim_s.iloc[0]), color="0.4", ls="--", lw=1)
        ax.text(float(ref.core_s_per_sim_s.iloc[0]), 0.98, "reference ", transform=ax.get_xaxis_transform(),
                va="top", ha="right", rotation=90, fontsize=8, color="0.3")
    y = np.where(exact, floor, others.worst_error)
    ax.loglog(others.core_s_per_sim_s, y, "o", color="tab:blue", ms=9, mfc="white")
    front = others[others.pareto & ~exact].sort_values("core_s_per_sim_s")
    ax.loglog(front.core_s_per_sim_s, front.worst_error, "-", color="tab:red", label="Pareto front", zorder=0)
    for i, r in others.iterrows():
        ax.annotate(str(i + 1), (r.core_s_per_sim_s, y[i]), fontsize=7, ha="center", va="center")
    if exact.any():
        ax.axhline(floor, color="0.8", lw=6, zorder=-1)
        ax.text(0.01, floor, " no change from the reference", transform=ax.get_yaxis_transform(), va="bottom",
                fontsize=7, color="0.4")
    ax.set_xlabel("core-seconds per simulated second (discharging silo)")
    ax.set_ylabel("largest relative error (restitution, mean overlap, packing fraction)")
    ax.set_title("Cost against error of each setting")
    ax.margins(x=0.08, y=0.12)  # no point on a frame
    key.axis("off")
    lines = [f"{i + 1:>2}  {r.setting}" for i, r in others.iterrows()]
    if len(front) > 1:  # in the key, where no legend box can cover a point
        lines += ["", "red line: Pareto front", "dashed: the reference's cost"]
    key.text(0.0, 1.0, "\n".join(lines), va="top", family="monospace", fontsize=8, transform=key.transAxes)
    fig.tight_layout()
    replace_with(path, lambda tmp: fig.savefig(tmp, dpi=120))
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default=str(REPO / "config.yaml"))
    ap.add_argument("--base", default="paper", help="preset the settings modify")
    ap.add_argument("--R", type=float, default=3.6)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--avalanches", type=int, default=6)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", nargs="*", default=None, help="names of settings to run (default: all)")
    ap.add_argument("--out", default="results/benchmark")
    ap.add_argument("--reuse", action="store_true", help="keep finished runs of an earlier invocation with the same parameters")
    ap.add_argument("--archive", default=None, metavar="DIR",
                    help="also keep this run's table.csv and meta.json in DIR/<date>_<digest>/ (archive_run)")
    ap.add_argument("--engines", action="store_true",
                    help="LIGGGHTS and LAMMPS at the paper's and the campaign's settings, and the straightforward "
                         "LAMMPS deck (not --base's knobs)")
    ap.add_argument("--engine-bases", nargs=2, default=(VALIDATION, STATED), metavar=("PAPER", "CAMPAIGN"),
                    help="with --engines: the presets that stand for the paper's settings and the campaign's")
    args = ap.parse_args(argv)
    base = None if args.engines else load_config(args.config, args.base)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.engines:
        bases = dict(zip(("paper", "campaign"), args.engine_bases))
        cfgs = [(n, setting_config(load_config(args.config, bases[b]), o, args.avalanches)) for n, b, o in ENGINE_SETTINGS]
    else:
        settings = [(n, o) for n, o in SETTINGS if args.only is None or n in args.only or n == "reference"]
        cfgs = [(n, setting_config(base, o, args.avalanches)) for n, o in settings]
    for n, c in cfgs:
        derive(c, args.R, args.seed)  # every setting must pass validation before anything runs
    with cf.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        results = list(pool.map(lambda nc: run_setting(nc[0], nc[1], args.R, args.seed, out, args.reuse), cfgs))
    if "error" in results[0]:
        raise SystemExit(f"the reference setting failed: {results[0]['error']}")
    rows = [measure(r) if "error" not in r else {"setting": r["name"], "failed": r["error"]} for r in results]
    presets = [bases[b] for _, b, _ in ENGINE_SETTINGS] if args.engines else [args.base] * len(rows)
    for row, preset in zip(rows, presets):
        row["preset"] = preset  # the base preset of the setting (its ledger prices an avalanche: docs/results.md)
    table = errors(pd.DataFrame(rows))
    ov = None if args.engines else overhead(base, args.R, args.seed, out)
    meta = {"base": f"{' and '.join(args.engine_bases)}, both engines" if args.engines else args.base, "R": args.R, "seed": args.seed, "avalanches": args.avalanches, "jobs": args.jobs,
            "date": time.strftime("%Y-%m-%d"), "machine": f"{_machine()}", "overhead": ov}
    table.to_csv(out / "table.csv", index=False)
    (out / "table.md").write_text(markdown(table, ov, meta) + "\n", encoding="utf-8")
    (out / "meta.json").write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
    figure(table, out / "cost_error.png")
    if args.archive:
        archive_run(out, Path(args.archive))
    print((out / "table.md").read_text())
    return 0


def archive_run(out: Path, runs: Path) -> Path:
    """Keep a benchmark's table.csv and meta.json in runs/<date>_<digest>/: the benchmark's committed runs,
    whose spread from one run to the next the results page gives beside the latest run's costs.  The digest
    is of the settings' costs per simulated second alone, so a table remade from reused runs (--reuse) is
    the run already kept, whatever its date, and is not kept twice."""
    import hashlib

    tab = pd.read_csv(out / "table.csv", keep_default_na=False)
    costs = "\n".join(f"{r['setting']}\t{r['core_s_per_sim_s']}" for _, r in tab.iterrows())
    digest = hashlib.sha256(costs.encode()).hexdigest()[:8]
    if kept := sorted(runs.glob(f"*_{digest}")):
        return kept[0]
    meta = json.loads((out / "meta.json").read_text())
    dest = runs / f"{meta['date']}_{digest}"
    dest.mkdir(parents=True, exist_ok=True)
    for name in ("table.csv", "meta.json"):
        shutil.copyfile(out / name, dest / name)
    return dest


def _machine() -> str:
    """The machine a benchmark ran on, its CPU model first: the ledger records each run's (cpu_model), and
    costs from two CPUs are not comparable."""
    import platform

    m = machine()
    return f"{m['cpu_model']}, {m['arch']}, {m['cores']} cores, {platform.platform()}"


if __name__ == "__main__":
    sys.exit(main())
