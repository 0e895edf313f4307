"""The held jam: a dumped jam of a run held in LIGGGHTS without a tap, at a chosen time step (its
command line is postproc.frames.held, which judges it).

A jam that the step cannot hold does not blow up: the Coulomb cap turns an unstable contact mode into
jitter, and jitter breaks arches, the very thing the silo measures.  This holds one jammed frame for
`seconds` of simulated time with the hole open and no tap (templates/heldjam.in.j2), with the physics
of the preset at the frame's R and seed and the step set to each --dt-over-tcoll (the damping
recalibrated for that step where the preset calibrates it).  Per check of the silo deck's length it
records the largest disk speed [cm/s], the disks below the re-injection plane and the disks in the
box, and it dumps the disks at the start and the end.  postproc.frames.held judges the result.

The frame gives positions, velocities and spins, not the contacts' tangential springs: they start
at zero, so that the packing first reloads its friction.  That is harder on the jam than a restart.
"""

from __future__ import annotations

import copy
import resource
import subprocess
from pathlib import Path

import numpy as np

from runfiles.parsers import ParseError, iter_dump_frames

from . import geometry
from .params import RunParams, derive
from .proc import liggghts_exe
from .render import contact_tables, environment, render_data

HOLD_SECONDS = 30.0  # [s] simulated: the hold of issue 35, many times a jam's usual life of a tap period


class HeldJamError(RuntimeError):
    pass


def frame_of(dump, index: int):
    """Frame `index` (from 0) of a custom dump with id type radius x y vx vy omegaz."""
    for k, frame in enumerate(iter_dump_frames(dump)):
        if k == index:
            missing = [c for c in ("id", "type", "radius", "x", "y", "vx", "vy", "omegaz") if c not in frame.columns]
            if missing:
                raise ParseError(Path(dump), None, f"frame {index} lacks column(s) {', '.join(missing)}")
            return frame
    raise ParseError(Path(dump), None, f"has no frame {index}")


def held_params(cfg: dict, R: float, seed: int, dt_over_tcoll: float) -> RunParams:
    """The run's physics (config `cfg` at R and seed) with the step set to dt_over_tcoll t_coll, which may
    pass the config's guard on the step (decks.params.STABLE_FRACTION): what such a step does to a jam
    is what the hold measures."""
    cfg = copy.deepcopy(cfg)
    cfg["time"]["dt_over_tcoll"] = float(dt_over_tcoll)
    return derive(cfg, R, seed, step_guard=False)


def held_files(p: RunParams, frame, seconds: float) -> dict[str, str]:
    """File name -> text of the held-jam deck: the deck, the jam as a data file, the silo's mesh."""
    if p.engine != "liggghts":
        raise HeldJamError(f"the held jam is a LIGGGHTS deck; engine = {p.engine}")
    env = environment()
    atoms = [{"id": int(i), "type": int(t), "diameter": 2.0 * float(r), "x": float(x), "y": float(y),
              "vx": float(vx), "vy": float(vy), "omegaz": float(w)}
             for i, t, r, x, y, vx, vy, w in zip(frame["id"], frame["type"], frame["radius"], frame["x"], frame["y"],
                                                 frame["vx"], frame["vy"], frame["omegaz"])]
    checks = int(np.ceil(seconds / (p.check_steps * p.dt)))
    mesh = env.get_template("mesh.stl.j2")
    return {
        "in.held": env.get_template("heldjam.in.j2").render(p=p, ct=contact_tables(p), seconds=seconds, checks=checks),
        "data.held": render_data(env, f"held jam, R = {p.R:g}", p.n_types, p.box, p.density, atoms),
        "silo.stl": mesh.render(name="silo", triangles=geometry.segments_to_triangles(geometry.silo_segments(p), p.d_ave)),
    }


def read_trace(path: Path) -> dict[str, list]:
    """held.txt as columns: time [s], vmax [cm/s], below, natoms."""
    cols = {"time": [], "vmax": [], "below": [], "natoms": []}
    for no, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if line.startswith("#") or not line.strip():
            continue
        parts = line.split()
        if len(parts) != 4:
            raise ParseError(path, no, f"expected 4 fields, found {len(parts)}")
        try:
            cols["time"].append(float(parts[0]))
            cols["vmax"].append(float(parts[1]))
            cols["below"].append(int(float(parts[2])))
            cols["natoms"].append(int(float(parts[3])))
        except ValueError:
            raise ParseError(path, no, f"not numbers: {line!r}") from None
    return cols


def hold(p: RunParams, frame, seconds: float, work: Path) -> dict:
    """Run the held jam in `work`; its trace, the deck's thresholds and the dumps' paths (plain data)."""
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    for name, text in held_files(p, frame, seconds).items():
        (work / name).write_text(text, encoding="utf-8")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run([liggghts_exe(), "-in", "in.held", "-log", "none", "-echo", "none"], cwd=work,
                         capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    core_s = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    (work / "screen.txt").write_text(out.stdout + out.stderr, encoding="utf-8")
    if out.returncode != 0 or "ERROR" in out.stdout or not (work / "end.dump").is_file():
        tail = "\n".join((out.stdout + out.stderr).strip().splitlines()[-8:])
        raise HeldJamError(f"LIGGGHTS stopped on the held jam in {work} (exit {out.returncode}):\n{tail}")
    return {"R": p.R, "seed": p.seed, "preset": p.preset, "n": p.n, "dt": p.dt, "dt_over_tcoll": p.dt / p.t_coll,
            "seconds": seconds, "v_jam": p.v_jam, "core_s": core_s, "trace": read_trace(work / "held.txt"),
            "start": str(work / "start.dump"), "end": str(work / "end.dump")}
