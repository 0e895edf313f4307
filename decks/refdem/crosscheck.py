"""Every cross-check scene in both engines, beside the linear spring-dashpot's closed forms.

`crosscheck(p)` returns a DataFrame, one row per (scene, quantity): the LIGGGHTS value, the
reference DEM's, the analytic one where there is one, the relative differences, the
tolerance and whether it holds.  `write_outputs` writes table.csv, table.md and
crosscheck.png.  Tolerances:

- engines against each other (scenes 1-4): 1e-6 relative.  Both integrate the same
  equations in the same order in double precision; what is left is round-off (measured
  ~1e-11), so 1e-6 is far tighter than the issue's 0.1 % and still safe.
- scene 5 (pile): positions within 1e-6 d_ave over the first COMPARE_STEPS steps (the first
  collisions); after that one stick/slip or contact decision taken differently at round-off
  level separates the chaotic trajectories.
- scene 6 (calibrated damping, time.calibrate_damping): the head-on restitution averaged over
  PHASES contact starts within a step, disk-disk and disk-wall, at dt = 0.05, 0.1, 0.14 t_coll:
  within 0.2 % of ε in both engines; the same with the continuous γ_n beside it (no tolerance
  against ε: that is what the calibration corrects).
- against the analytic values at the configured dt: restitution 0.5 %, contact time and
  maximum overlap 0.5 %, static overlaps 0.5 % (the discrete scheme differs from the
  continuous oscillator by O(dt^2); the convergence rows measure that order).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

import copy

from ..params import RunParams, derive, disk_mass
from ..springdashpot import PHASES
from . import scenes as S
from ..springdashpot import SpringDashpot

ENGINE_TOL = 1e-6
ANALYTIC_TOL = 5e-3
PILE_TOL_D = 1e-6
COMPARE_STEPS = 4000
HEAD_ON_SPEEDS = (0.1, 0.3, 1.0, 3.0, 10.0)       # in v0
OBLIQUE_ANGLES = (0, 10, 20, 30, 40, 50, 60, 70, 80, 85)  # degrees from the normal
WALL_SPEEDS = (0.1, 1.0, 10.0)
WALL_ANGLES = (15, 30, 45, 60, 75)
CONVERGENCE_DT = (0.04, 0.02, 0.01, 0.005, 0.0025)  # dt / t_coll
CALIBRATED_DT = (0.05, 0.1, 0.14)  # dt / t_coll of the calibrated-damping rows
CALIBRATED_TOL = 2e-3              # phase-averaged restitution against ε


def _rel(a, b):
    return abs(a - b) / abs(b) if b not in (0, 0.0) and np.isfinite(b) else abs(a - b)


def _row(scene, quantity, lig, ref, analytic=None, engine_tol=ENGINE_TOL, analytic_tol=ANALYTIC_TOL, **extra):
    r = {"scene": scene, "quantity": quantity, "liggghts": lig, "reference": ref, "analytic": analytic,
         "engines_rel_diff": _rel(ref, lig), "engines_tol": engine_tol,
         "liggghts_vs_analytic": _rel(lig, analytic) if analytic is not None else np.nan,
         "reference_vs_analytic": _rel(ref, analytic) if analytic is not None else np.nan,
         "analytic_tol": analytic_tol if analytic is not None else np.nan}
    r["holds"] = bool(r["engines_rel_diff"] <= engine_tol and (analytic is None or (
        r["liggghts_vs_analytic"] <= analytic_tol and r["reference_vs_analytic"] <= analytic_tol)))
    r.update(extra)
    return r


def collision_rows(p: RunParams, scene, speed, label, angle=0.0, with_analytic=True) -> list[dict]:
    lig = S.collision_observables(S.run_liggghts(scene, p), scene)
    ref = S.collision_observables(S.run_reference(scene, p), scene)
    an = S.collision_analytic(p, scene, speed) if with_analytic else {}
    kw = {"speed_v0": speed / p.v0, "angle": angle}
    rows = [
        _row(label, "restitution_n", lig["restitution_n"], ref["restitution_n"], an.get("restitution_n"), **kw),
        _row(label, "contact_time", lig["contact_time"], ref["contact_time"], an.get("contact_time"), **kw),
        _row(label, "max_overlap", lig["max_overlap"], ref["max_overlap"], an.get("max_overlap_head_on"), **kw),
    ]
    if not math.isnan(ref["restitution_t"]):
        rows.append(_row(label, "restitution_t", lig["restitution_t"], ref["restitution_t"], **kw))
        rows.append(_row(label, "omega_after", lig["omega_after"][0], ref["omega_after"][0], **kw))
    return rows


def crosscheck(p: RunParams, quick: bool = False) -> pd.DataFrame:
    rows = []
    speeds = HEAD_ON_SPEEDS[::2] if quick else HEAD_ON_SPEEDS
    for u in speeds:
        rows += collision_rows(p, S.disk_disk(p, u * p.v0), u * p.v0, f"1 head-on disk-disk v={u:g}v0")
    for a in (OBLIQUE_ANGLES[::3] if quick else OBLIQUE_ANGLES):
        rows += collision_rows(p, S.disk_disk(p, p.v0, a), p.v0, f"2 oblique disk-disk v=v0 angle={a}", a, with_analytic=a == 0)
    for u in (WALL_SPEEDS[::2] if quick else WALL_SPEEDS):
        rows += collision_rows(p, S.disk_wall(p, u * p.v0), u * p.v0, f"3 disk-wall v={u:g}v0")
    for a in (WALL_ANGLES[::2] if quick else WALL_ANGLES):
        rows += collision_rows(p, S.disk_wall(p, p.v0, a), p.v0, f"3 oblique disk-wall v=v0 angle={a}", a, with_analytic=False)
    for k in (1, 5):
        sc = S.column(p, k)
        lig, ref = S.static_overlaps(S.run_liggghts(sc, p), sc), S.static_overlaps(S.run_reference(sc, p), sc)
        w = float(sc.state.mass[0]) * p.gravity / p.kn
        for level in range(k):
            rows.append(_row(f"4 column k={k}", f"overlap {level} (m g/κ units)", lig[level] / w, ref[level] / w,
                             float(k - level)))
    sc = S.rolling(p, p.v0)
    rows.append(_row("4 rolling disk", "I/(m r^2)", S.inertia_factor(S.run_liggghts(sc, p), sc),
                     S.inertia_factor(S.run_reference(sc, p), sc), 0.5, analytic_tol=2e-3))
    sc = S.pile(p)
    lig, ref = S.run_liggghts(sc, p), S.run_reference(sc, p)
    window = lig.steps <= COMPARE_STEPS
    dev = float(np.abs(lig.x[window] - ref.x[window]).max() / p.d_ave)
    r = _row(f"5 pile n={sc.state.n}", f"max abs(Δx)/d_ave, steps <= {COMPARE_STEPS}", dev, 0.0)
    r["engines_rel_diff"], r["engines_tol"], r["holds"] = dev, PILE_TOL_D, dev <= PILE_TOL_D
    r["pile_deviation"] = np.abs(lig.x - ref.x).max(axis=(1, 2)).tolist()
    r["pile_steps"] = lig.steps.tolist()
    rows.append(r)
    return pd.DataFrame(rows)


def phase_mean_restitution(p: RunParams, wall: bool, engine) -> float:
    """Head-on restitution at v0 averaged over contact starts at (k + 1/2)/PHASES of a step."""
    values = []
    for k in range(PHASES):
        sc = (S.disk_wall if wall else S.disk_disk)(p, p.v0, phase=(k + 0.5) / PHASES)
        values.append(S.collision_observables(engine(sc, p), sc)["restitution_n"])
    return float(np.mean(values))


def calibration_rows(cfg: dict, R: float, fractions=CALIBRATED_DT, uncalibrated=CALIBRATED_DT) -> list[dict]:
    """Scene 6: the phase-averaged restitution with calibrated damping, and with the continuous
    oscillator's damping for comparison, in both engines."""
    rows = []
    for calibrate, fracs in ((True, fractions), (False, uncalibrated)):
        for frac in fracs:
            c = copy.deepcopy(cfg)
            c["time"].update(dt_over_tcoll=frac, calibrate_damping=calibrate)
            q = derive(c, R, 1)
            for wall in (False, True):
                lig = phase_mean_restitution(q, wall, S.run_liggghts)
                ref = phase_mean_restitution(q, wall, S.run_reference)
                label = (f"6 {'calibrated' if calibrate else 'continuous'} γ_n, {'disk-wall' if wall else 'disk-disk'} "
                         f"dt={frac:g}t_coll")
                kw = {"dt_over_tcoll": frac, "calibrated": calibrate, "vs_epsilon": lig / q.restitution - 1}
                rows.append(_row(label, f"restitution_n mean of {PHASES} phases", lig, ref,
                                 q.restitution if calibrate else None, analytic_tol=CALIBRATED_TOL, **kw))
    return rows


def convergence(p: RunParams, fractions=CONVERGENCE_DT) -> pd.DataFrame:
    """Error of the head-on restitution and contact time against the closed forms, per dt."""
    rows = []
    for frac in fractions:
        dt = frac * p.t_coll
        sc = S.disk_disk(p, p.v0, dt=dt)
        an = S.collision_analytic(p, sc, p.v0)
        for engine, traj in (("liggghts", S.run_liggghts(sc, p)), ("reference", S.run_reference(sc, p))):
            ob = S.collision_observables(traj, sc)
            rows.append({"dt_over_tcoll": frac, "engine": engine,
                         "restitution_error": abs(ob["restitution_n"] - an["restitution_n"]) / an["restitution_n"],
                         "contact_time_error": abs(ob["contact_time"] - an["contact_time"]) / an["contact_time"]})
    return pd.DataFrame(rows)


def convergence_order(conv: pd.DataFrame, column: str = "restitution_error", engine: str = "liggghts") -> float:
    sub = conv[conv.engine == engine]
    slope, _ = np.polyfit(np.log(sub.dt_over_tcoll), np.log(sub[column]), 1)
    return float(slope)


def analytic_summary(p: RunParams) -> dict:
    d, t = S.centre_class(p)
    m = float(disk_mass(d, p.density))
    out = {}
    for name, meff, wall in (("disk-disk", m / 2, False), ("disk-wall", m, True)):
        sd = SpringDashpot(p.kn, meff, S.gamman_of(p, wall))
        out[name] = {"restitution": sd.restitution, "contact_time": sd.contact_time, "zeta": sd.zeta}
    return out
