"""The wall contacts in three engines: LIGGGHTS (mesh walls), LAMMPS (block-region walls, the silo deck's
templates/lammps.j2) and the reference DEM, on the scenes the silo's walls make.

`wallcheck(p)` returns one row per (scene, quantity) with the three values, LAMMPS' and LIGGGHTS'
relative differences from the reference, the tolerance and whether it holds.  Scenes:

- a disk on the flat floor and on a side wall (x = const), and two disks (the pair law), head-on and
  oblique (15-80° from the normal, sticking and sliding impacts), at v_0;
- a disk released on the opening's edge (the corner scene: the panel's end point), one falling at v_0
  past the edge inside the opening (edge pass), and one at rest below the bottom's level inside the
  opening, out of the edge point's reach (below the edge: no wall may touch it), their trajectories.

Tolerances.  LIGGGHTS against the reference: 1e-6, as decks/refdem/crosscheck.py (the same law).
LAMMPS: its normal law is LIGGGHTS' (pair granular hooke with mass_velocity damping), so 1e-6 holds for
the normal restitution, contact time and largest overlap on the walls and in a head-on pair impact;
in an oblique pair impact the contact normal turns with the disks, the tangential law reaches the
normal quantities, and they get LAMMPS_COUPLED_TOL.  Its tangential law is not the same in two
places (LAMMPS 29 Sep 2021, src/GRANULAR/fix_wall_gran.cpp and pair_granular.cpp): the lever arm of the
contact is the radius r, where LIGGGHTS takes r − δ/2, and the Coulomb cap bounds the spring and the
damping together, where LIGGGHTS bounds the spring only.  The tangential restitution and the corner's
trajectory therefore get LAMMPS_TANGENTIAL_TOL and LAMMPS_CORNER_TOL_D, the size of those differences
(a few δ/r), and the rows say so.  Whether they change the avalanches is the data set fast14_lammps'
question, not this table's.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..params import RunParams
from . import scenes as S

NORMAL_TOL = 1e-6
LAMMPS_TANGENTIAL_TOL = 1e-2   # relative, on the tangential restitution β (measured: up to 7.6e-3 at fast14)
LAMMPS_COUPLED_TOL = 1e-4     # relative, on an oblique disk-disk impact's normal quantities (measured: up to 1e-5)
LAMMPS_CORNER_TOL_D = 2e-2     # on a disk's position at the edge over the run, in d_ave (measured: up to 9.5e-3)
ANGLES = (0.0, 15.0, 30.0, 45.0, 60.0, 80.0)
ENGINES = (("liggghts", S.run_liggghts), ("lammps", S.run_lammps), ("reference", S.run_reference))
LAMMPS_LAW = "LAMMPS' tangential law: lever arm r, and the cap on spring + damping"


def _rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b) if b != 0 else abs(a - b)


def _row(scene: str, quantity: str, values: dict, tol_lig: float, tol_lmp: float, note: str = "") -> dict:
    ref = values["reference"]
    dl, dm = _rel(values["liggghts"], ref), _rel(values["lammps"], ref)
    return {"scene": scene, "quantity": quantity, **values, "liggghts_rel_diff": dl, "lammps_rel_diff": dm,
            "liggghts_tol": tol_lig, "lammps_tol": tol_lmp, "holds": bool(dl <= tol_lig and dm <= tol_lmp), "note": note}


def collision_rows(p: RunParams, scene: S.Scene, normal_tol: float = NORMAL_TOL) -> list[dict]:
    obs = {name: S.collision_observables(run(scene, p), scene) for name, run in ENGINES}
    note = LAMMPS_LAW if normal_tol != NORMAL_TOL else ""
    rows = [_row(scene.name, q, {k: o[q] for k, o in obs.items()}, NORMAL_TOL, normal_tol, note)
            for q in ("restitution_n", "contact_time", "max_overlap")]
    if not np.isnan(obs["reference"]["restitution_t"]):
        rows.append(_row(scene.name, "restitution_t", {k: o["restitution_t"] for k, o in obs.items()},
                         NORMAL_TOL, LAMMPS_TANGENTIAL_TOL, LAMMPS_LAW))
    return rows


def corner_rows(p: RunParams) -> list[dict]:
    return trajectory_row(p, S.corner(p)) + trajectory_row(p, S.edge_pass(p)) + trajectory_row(p, S.below_edge(p), 0.0)


def trajectory_row(p: RunParams, sc: S.Scene, lammps_tol: float | None = None) -> list[dict]:
    """The largest distance of each engine's disk from the reference's over the run (LAMMPS' tolerance
    LAMMPS_CORNER_TOL_D, or `lammps_tol` where the law's difference cannot act: no contact at all)."""
    traj = {name: run(sc, p) for name, run in ENGINES}
    ref = traj["reference"]

    def deviation(t) -> float:  # over the steps both dumped (an engine skips the last when `every` does not divide it)
        steps, a, b = np.intersect1d(t.steps, ref.steps, return_indices=True)
        return float(np.abs(t.x[a] - ref.x[b]).max() / p.d_ave)

    dev = {k: deviation(t) for k, t in traj.items()}
    row = {"scene": sc.name, "quantity": "max abs(Δx)/d_ave over the run", "liggghts": dev["liggghts"],
           "lammps": dev["lammps"], "reference": 0.0, "liggghts_rel_diff": dev["liggghts"], "lammps_rel_diff": dev["lammps"],
           "liggghts_tol": NORMAL_TOL, "lammps_tol": LAMMPS_CORNER_TOL_D if lammps_tol is None else lammps_tol,
           "note": LAMMPS_LAW}
    row["holds"] = bool(dev["liggghts"] <= NORMAL_TOL and dev["lammps"] <= row["lammps_tol"])
    return [row]


def wallcheck(p: RunParams, angles=ANGLES) -> pd.DataFrame:
    rows = []
    for a in angles:
        rows += collision_rows(p, S.disk_wall(p, p.v0, a))
        rows += collision_rows(p, S.disk_side_wall(p, p.v0, a))
        # two disks: the contact normal turns during an oblique impact, so the tangential law reaches the normal one
        rows += collision_rows(p, S.disk_disk(p, p.v0, a), NORMAL_TOL if a == 0 else LAMMPS_COUPLED_TOL)
    rows += corner_rows(p)
    return pd.DataFrame(rows)


def markdown(df: pd.DataFrame) -> str:
    out = ["| scene | quantity | LIGGGHTS | LAMMPS | reference | LIGGGHTS − ref (rel.) | LAMMPS − ref (rel.) | LAMMPS tolerance | holds |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in df.itertuples():
        out.append(f"| {r.scene} | {r.quantity} | {r.liggghts:.9g} | {r.lammps:.9g} | {r.reference:.9g} | "
                   f"{r.liggghts_rel_diff:.1e} | {r.lammps_rel_diff:.1e} | {r.lammps_tol:.0e} | {'yes' if r.holds else 'NO'} |")
    return "\n".join(out)
