"""Command line of the reference DEM.

    python -m decks.refdem collide --vn 10 --angle 30 [--wall] [--engine reference|liggghts] --json
        one collision at speed vn·v0 and `angle` degrees from the normal, as JSON
    python -m decks.refdem wallcheck --out results/wallcheck
        the walls (floor, side wall, the opening's edge) in LIGGGHTS, LAMMPS and the reference: table.md, table.csv
    python -m decks.refdem crosscheck --out results/crosscheck [--quick]
        every cross-check scene in both engines: table.md, table.csv, convergence.csv, crosscheck.png
        (with a preset of contact.normal_model = hysteresis, e.g. --preset fast_hyst: that law's scenes,
        decks/refdem/hysteresis_check.py)

Parameters come from config.yaml (--config, --preset; default preset `paper`), through the
same derived-parameter code as the decks.
"""

from __future__ import annotations

import argparse
import json
import sys

import pandas as pd

from settings.config import REPO, ConfigError, load_config
from ..params import derive
from . import scenes as S


def _config(args):
    cfg = load_config(args.config, args.preset)
    if args.dt_over_tcoll is not None:
        cfg["time"]["dt_over_tcoll"] = args.dt_over_tcoll
    if args.calibrate_damping:
        cfg["time"]["calibrate_damping"] = True
    return cfg


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m decks.refdem", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default=str(REPO / "config.yaml"))
    ap.add_argument("--preset", default="paper")
    ap.add_argument("--dt-over-tcoll", type=float, default=None, help="override time.dt_over_tcoll")
    ap.add_argument("--calibrate-damping", action="store_true",
                    help="set time.calibrate_damping: γ_n calibrated to the discrete collision at this dt")
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("collide", help="one binary collision")
    c.add_argument("--vn", type=float, required=True, help="impact speed in units of v0 = g sqrt(d_ave/g)")
    c.add_argument("--angle", type=float, default=0.0, help="impact angle from the normal [degrees]")
    c.add_argument("--wall", action="store_true", help="against the flat wall instead of a disk at rest")
    c.add_argument("--engine", choices=("reference", "liggghts"), default="reference")
    c.add_argument("--phase", type=float, default=None,
                   help="where in a step the contact starts, in (0, 1) (default: just after a step)")
    c.add_argument("--json", action="store_true")
    x = sub.add_parser("crosscheck", help="all scenes in both engines")
    x.add_argument("--out", default="results/crosscheck")
    x.add_argument("--quick", action="store_true",
                   help="a subset of the speeds and angles, and of the time steps (calibration: the largest only)")
    w = sub.add_parser("wallcheck", help="the wall contacts in LIGGGHTS, LAMMPS and the reference")
    w.add_argument("--out", default="results/wallcheck")
    args = ap.parse_args(argv)
    try:
        cfg = _config(args)
        p = derive(cfg, cfg["sweep"]["R"][0], 1)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.cmd == "collide":
        if not 0 <= args.angle < 90:
            print("error: --angle must be in [0, 90) degrees", file=sys.stderr)
            return 2
        speed = args.vn * p.v0
        scene = (S.disk_wall if args.wall else S.disk_disk)(p, speed, args.angle, phase=args.phase)
        traj = S.run_reference(scene, p) if args.engine == "reference" else S.run_liggghts(scene, p)
        out = S.collision_observables(traj, scene)
        out.update({"engine": args.engine, "impact_speed": speed, "angle": args.angle, "wall": args.wall,
                    "analytic": S.collision_analytic(p, scene, speed), "dt": scene.dt,
                    "damping_calibrated": p.damping_calibrated, "restitution_discrete": p.restitution_discrete})
        if args.json:
            print(json.dumps(out, indent=2))
        else:
            for k, v in out.items():
                print(f"{k:14s} {v}")
        return 0
    if args.cmd == "wallcheck":
        from pathlib import Path

        from .wallcheck import markdown, wallcheck

        table = wallcheck(p)
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        table.to_csv(out / "table.csv", index=False)
        (out / "table.md").write_text(f"Wall contacts at preset {args.preset} (dt = {p.dt:.6g} s, κ = {p.kn:g} dyn/cm):\n\n"
                                      + markdown(table) + "\n", encoding="utf-8")
        return _verdict(table, args.out)
    from .crosscheck import CALIBRATED_DT, CONVERGENCE_DT, analytic_summary, calibration_rows, convergence, crosscheck
    from .report import write_hysteresis_outputs, write_outputs

    if p.normal_model == "hysteresis":
        from .hysteresis_check import hysteresis_crosscheck, restitution_curve

        table = pd.DataFrame(hysteresis_crosscheck(p, quick=args.quick))
        d, _ = S.centre_class(p)
        meta = {"preset": args.preset, "normal_model": p.normal_model, "kn": p.kn, "restitution": p.restitution,
                "friction": p.friction, "dt": p.dt, "dt_over_tcoll": p.dt / p.t_coll, "d": d,
                "hysteresis": p.hysteresis, "all_hold": bool(table.holds.all())}
        write_hysteresis_outputs(table, meta, restitution_curve(p), args.out)
        return _verdict(table, args.out)
    table = crosscheck(p, quick=args.quick)
    fracs = CALIBRATED_DT[-1:] if args.quick else CALIBRATED_DT
    cal = calibration_rows(cfg, p.R, fracs, fracs)
    table = pd.concat([table, pd.DataFrame(cal)], ignore_index=True)
    conv = convergence(p, CONVERGENCE_DT[::2] if args.quick else CONVERGENCE_DT)
    d, _ = S.centre_class(p)
    meta = {"preset": args.preset, "kn": p.kn, "restitution": p.restitution, "friction": p.friction,
            "dt": p.dt, "dt_over_tcoll": p.dt / p.t_coll, "d": d, "analytic": analytic_summary(p),
            "all_hold": bool(table.holds.all())}
    write_outputs(table, conv, meta, args.out)
    return _verdict(table, args.out)


def _verdict(table, out) -> int:
    failed = table[~table.holds]
    print(f"{len(table)} checks, {len(failed)} outside tolerance; written to {out}")
    for _, r in failed.iterrows():
        print(f"  outside tolerance: {r.scene}: {r.quantity}")
    return 0 if failed.empty else 1


if __name__ == "__main__":
    sys.exit(main())
