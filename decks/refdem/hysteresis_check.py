"""The hooke/hysteresis law (contact.normal_model = hysteresis) in both engines, beside its closed forms
(decks/hysteresis.py).  One row per (scene, quantity), as decks.refdem.crosscheck:

- 7 restitution against impact speed, 0.1-10 v_0, disk-disk and disk-wall: the mean over PHASES contact
  starts within a step of the restitution, contact time and largest overlap, at the configured dt.
  Engines within 1e-6 of each other; against the continuous law within 0.5 % (the contact time with
  velocity Verlet's own frequency, 0.53 % faster at 0.08 t_coll);
- 8 the load-unload-reload cycle: a disk pressed onto the floor to 0.75 δ_lim, released at half its
  static overlap, swings elastically on its unloading line for ever: the largest and smallest overlaps,
  the swing's centre and period, against `pressed_cycle` within 0.5 % (plain Hooke would swing from 0.5
  to 1.5 static overlaps about 1, at the loading stiffness's period);
- 9 a column of five disks under gravity, released at 0.9 of its static overlaps: the time-averaged
  overlaps against j m g/k_n within 0.5 % (its contacts stay far below δ_lim, where the unloading line is
  within 0.3 % of k_n).  Nothing damps the column's swing, so the average over a window of it is off by a
  fraction of its amplitude: released at 0.5 (as the dashpot's column) up to 0.39 %, at 0.9 up to 0.08 %.
"""

from __future__ import annotations

import numpy as np

from .. import hysteresis as H
from ..params import RunParams
from ..springdashpot import PHASES
from . import scenes as S
from .crosscheck import ANALYTIC_TOL, _row

SPEEDS = (0.1, 0.3, 1.0, 3.0, 10.0)   # head-on impact speeds, in v_0
WALL_SPEEDS = (0.1, 1.0, 10.0)
COLUMN = 5
COLUMN_START = 0.9  # of the static overlaps: a small swing, whose window average is near equilibrium



def _phase_means(p: RunParams, speed: float, wall: bool, engine) -> dict:
    obs = []
    for k in range(PHASES):
        sc = (S.disk_wall if wall else S.disk_disk)(p, speed, phase=(k + 0.5) / PHASES)
        obs.append(S.collision_observables(engine(sc, p), sc))
    return {q: float(np.mean([o[q] for o in obs])) for q in ("restitution_n", "contact_time", "max_overlap")}


def speed_rows(p: RunParams, speeds=SPEEDS, wall_speeds=WALL_SPEEDS) -> list[dict]:
    rows = []
    K = p.hysteresis["kmax"]
    for wall, us in ((False, speeds), (True, wall_speeds)):
        c = S.hysteresis_pair(p, wall)
        for u in us:
            v = u * p.v0
            lig, ref = _phase_means(p, v, wall, S.run_liggghts), _phase_means(p, v, wall, S.run_reference)
            dmax = H.max_overlap(v, c["kn"], c["meff"], K, c["dlim"])
            an = {"restitution_n": H.restitution(v, c["kn"], c["meff"], K, c["dlim"]), "max_overlap": dmax,
                  "contact_time": H.contact_time(v, c["kn"], c["meff"], K, c["dlim"], p.dt) if dmax < c["dlim"] else None}
            label = f"7 hysteresis {'disk-wall' if wall else 'disk-disk'} v={u:g}v0, mean of {PHASES} phases"
            for q in ("restitution_n", "contact_time", "max_overlap"):
                rows.append(_row(label, q, lig[q], ref[q], an[q], speed_v0=u, wall=wall))
    return rows


def cycle_rows(p: RunParams) -> list[dict]:
    sc = S.pressed(p)
    c = S.hysteresis_pair(p, wall=True)
    an = H.pressed_cycle(c["kn"], p.hysteresis["kmax"], c["dlim"], c["m"], c["m"] * sc.gravity, 0.5)
    lig, ref = S.swing(S.run_liggghts(sc, p), sc), S.swing(S.run_reference(sc, p), sc)
    rows = [_row(f"8 {sc.name}", q, lig[q] / an["static_hooke"], ref[q] / an["static_hooke"],
                 an[q] / an["static_hooke"], analytic_tol=ANALYTIC_TOL)
            for q in ("max_overlap", "min_overlap", "mean_overlap")]
    rows.append(_row(f"8 {sc.name}", "period", lig["period"], ref["period"], an["period"]))
    rows.append(_row(f"8 {sc.name}", "late_max / max (no decay)", lig["late_max"] / lig["max_overlap"],
                     ref["late_max"] / ref["max_overlap"], 1.0, analytic_tol=1e-4))
    return rows


def column_rows(p: RunParams, k: int = COLUMN) -> list[dict]:
    sc = S.column(p, k, start=COLUMN_START)
    floor, pair = S.hysteresis_pair(p, wall=True), S.hysteresis_pair(p, wall=False)
    lig, ref = S.static_overlaps(S.run_liggghts(sc, p), sc), S.static_overlaps(S.run_reference(sc, p), sc)
    w = floor["m"] * p.gravity
    rows = []
    for level in range(k):
        kn = floor["kn"] if level == 0 else pair["kn"]
        unit = w / kn
        rows.append(_row(f"9 hysteresis column k={k}", f"overlap {level} (m g/k_n units)", lig[level] / unit,
                         ref[level] / unit, float(k - level)))
    return rows


def hysteresis_crosscheck(p: RunParams, quick: bool = False) -> list[dict]:
    if p.normal_model != "hysteresis":
        raise ValueError(f"preset {p.preset!r} has contact.normal_model = {p.normal_model}, not hysteresis")
    speeds = SPEEDS[::2] if quick else SPEEDS
    return speed_rows(p, speeds, WALL_SPEEDS[::2] if quick else WALL_SPEEDS) + cycle_rows(p) + column_rows(p)


def restitution_curve(p: RunParams, n: int = 81) -> dict:
    """The continuous law's head-on restitution of two centre-class disks from 0.1 to 10 v_0."""
    c = S.hysteresis_pair(p, wall=False)
    u = np.logspace(-1, 1, n)
    return {"speed_v0": u.tolist(), "epsilon": p.restitution,
            "restitution": [H.restitution(x * p.v0, c["kn"], c["meff"], p.hysteresis["kmax"], c["dlim"]) for x in u]}
