"""A LIGGGHTS probe of the tap's closure: where is the silo after many taps?

    python -m decks.tapprobe --config tests/data/tiny_config.yaml --taps 1000

One disk of the smallest class, never integrated, touches the silo's bottom panel from below with
a small overlap δ_0.  Its wall force is κ δ (no velocity once the tap has ended), so the force
after the taps against the force before gives the mesh's net vertical displacement,
Δy = (F_after − F_before)/κ, to round-off of the force (15 digits).  The deck uses the silo deck's
mesh, contact law, time step and tap macro (templates/tap.j2, templates/tapprobe.in.j2).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from . import geometry
from settings.config import load_config
from .params import RunParams, derive
from .proc import liggghts_exe
from .render import contact_tables, environment, render_data

PROBE_OVERLAP = 0.01  # δ_0 in units of the probe's radius


def probe_files(p: RunParams, taps: int) -> dict[str, str]:
    env = environment()
    r = 0.5 * p.d_min
    x = -0.5 * p.width + 0.5 * (0.5 * p.width - 0.5 * p.hole)  # middle of the left bottom panel
    atom = {"id": 1, "type": 1, "diameter": p.d_min, "x": x, "y": -r + PROBE_OVERLAP * r,
            "vx": 0.0, "vy": 0.0, "omegaz": 0.0}
    mesh = env.get_template("mesh.stl.j2")
    return {
        "in.probe": env.get_template("tapprobe.in.j2").render(p=p, ct=contact_tables(p), taps=taps),
        "data.probe": render_data(env, "tap probe", p.n_types, p.box, p.density, [atom]),
        "silo.stl": mesh.render(name="silo", triangles=geometry.segments_to_triangles(geometry.silo_segments(p), p.d_ave)),
    }


def drift(p: RunParams, taps: int) -> float:
    """Net vertical displacement [cm] of the silo mesh after `taps` taps, measured by LIGGGHTS."""
    if p.engine != "liggghts":
        raise ValueError(f"the tap probe is a LIGGGHTS deck (its mesh silo); engine = {p.engine}: LAMMPS' moving "
                         "regions return to y = A sin(π) exactly, with nothing to integrate")
    if p.unjam != "tap" or p.tap_moves != "silo":
        raise ValueError(f"the tap probe measures the drift of the silo mesh, which only protocol.unjam = tap with "
                         f"tap_moves = silo moves (this config: unjam = {p.unjam}, tap_moves = {p.tap_moves})")
    with tempfile.TemporaryDirectory(prefix="tapprobe-") as work:
        for name, text in probe_files(p, taps).items():
            (Path(work) / name).write_text(text, encoding="utf-8")
        out = subprocess.run(["stdbuf", "-oL", liggghts_exe(), "-in", "in.probe", "-log", "none", "-echo", "none"], cwd=work,
                             capture_output=True, text=True)
    found = dict(re.findall(r"^probe (before|after) (\S+)$", out.stdout, flags=re.M))
    if out.returncode != 0 or "ERROR" in out.stdout or len(found) != 2:
        tail = "\n".join(out.stdout.splitlines()[-15:])
        raise RuntimeError(f"LIGGGHTS failed on the tap probe (status {out.returncode}):\n{tail}")
    before, after = float(found["before"]), float(found["after"])
    if before >= 0:
        raise RuntimeError(f"the tap probe does not touch the bottom (wall force {before} dyn)")
    # the force pushes the probe down (negative); a wall moved up by Δy has δ smaller by Δy
    return (after - before) / p.kn


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="config.yaml")
    ap.add_argument("--preset", default=None)
    ap.add_argument("--R", type=float, default=3.0)
    ap.add_argument("--taps", type=int, default=1000)
    ap.add_argument("--period", type=float, default=None, help="override the tap period [s] (to see a tap that does not close)")
    args = ap.parse_args(argv)
    p = derive(load_config(args.config, args.preset), args.R, 1)
    if args.period:
        p = dataclasses.replace(p, tap_period=args.period)
    try:
        d = drift(p, args.taps)
    except ValueError as exc:
        print(f"tapprobe: {exc}", file=sys.stderr)
        return 2
    print(json.dumps({"taps": args.taps, "tap_steps": p.tap_steps, "tap_period": p.tap_period, "drift_cm": d}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
