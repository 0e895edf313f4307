"""Render one self-contained LIGGGHTS deck folder from the templates.

    python -m decks.render --config config.yaml [--preset NAME] --R 3.6 --seed 1 --out DIR

writes DIR/in.silo, DIR/inject.in, DIR/data.silo, DIR/{silo,lid,count}.stl and
DIR/params.json.  `liggghts -in in.silo` inside DIR reproduces the run.
The folder is written next to DIR and renamed into place, so a half-rendered
deck is never taken as finished.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import sys
import tempfile
from pathlib import Path

from jinja2 import Environment, FileSystemLoader, StrictUndefined

from . import geometry
from settings.config import REPO, ConfigError, load_config
from .overhead import CUTS, check_cuts
from .params import DECK_DIGITS, RunParams, derive

TEMPLATES = REPO / "templates"


def fmt_number(value) -> str:
    """Numbers in decks: DECK_DIGITS (12) significant digits, no locale, integers stay integers."""
    if isinstance(value, bool):
        raise TypeError("booleans are not numbers in a deck")
    if isinstance(value, int):
        return str(value)
    return f"{float(value):.{DECK_DIGITS}g}"


def fmt_exact(value) -> str:
    """A float in full precision (17 significant digits: it reads back as the same double)."""
    return f"{float(value):.17g}"


def environment(cuts=frozenset()) -> Environment:
    """The templates' environment; `cuts` (a set of decks.overhead.CUTS, checked by check_cuts) is a global
    every template and macro sees."""
    env = Environment(
        loader=FileSystemLoader(str(TEMPLATES)),
        undefined=StrictUndefined,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters["g"] = fmt_number
    env.filters["exact"] = fmt_exact
    env.globals["cuts"] = frozenset(cuts)
    return env


def contact_tables(p: RunParams, keep=None) -> dict:
    """Per-type-pair coefficient matrices for templates/contact.j2.

    `keep` lists the (1-based) types a deck uses, in the order they get the deck's types
    1, 2, ...: LIGGGHTS insists that the types in use start at 1, so a scene with one disk
    class and a wall renumbers them; the coefficients are those of `p`, selected, never recomputed."""
    keep = list(range(1, p.n_types + 1)) if keep is None else list(keep)
    idx = [k - 1 for k in keep]

    def sub(matrix):
        return [[matrix[a][b] for b in idx] for a in idx]

    full = [[0.0] * p.n_types for _ in range(p.n_types)]
    const = lambda v: [[v for _ in row] for row in full]  # noqa: E731
    if keep == list(range(1, p.n_types + 1)):
        note = f"types 1..{p.n_classes} are diameter classes, type {p.wall_type} is the wall"
    else:
        note = "deck type k is config type " + ", ".join(f"{i + 1}->{t}" for i, t in enumerate(keep))
    wall = p.wall_type - 1
    friction = [[p.wall_friction if wall in (a, b) else p.friction for b in range(p.n_types)] for a in range(p.n_types)]
    # LAMMPS' linear_history damps the tangential motion with a multiple of the normal damping
    xgammat = [[gt / gn if gn else 0.0 for gn, gt in zip(rn, rt)] for rn, rt in zip(p.gamman, p.gammat)]
    out = {"n": len(keep), "law": p.normal_model, "pair": p.lammps_pair, "kn": sub(const(p.kn)), "kt": sub(const(p.kt)),
           "gamman": sub(p.gamman), "gammat": sub(p.gammat), "xgammat": sub(xgammat), "friction": sub(friction),
           "note": note}
    if p.normal_model == "hysteresis":
        hy = p.hysteresis
        out.update(youngs=[hy["youngs_wall"] if k == p.wall_type else hy["youngs_disk"] for k in keep],
                   poisson=hy["poisson"], vchar=hy["vchar"], restitution=sub(const(1.0)), kmax=sub(const(hy["kmax"])),
                   kc=sub(const(0.0)), phiF=sub(hy["phiF"]))
    return out


def packing_atoms(packing) -> list[dict]:
    """Rows of the data file's Atoms and Velocities sections (the disks start without spin)."""
    return [
        {"id": int(i), "type": int(t), "diameter": float(d), "x": float(x), "y": float(y),
         "vx": float(vx), "vy": float(vy), "omegaz": 0.0}
        for i, t, d, x, y, vx, vy in zip(packing.ids, packing.types, packing.diameters, packing.x, packing.y,
                                         packing.vx, packing.vy)
    ]


def render_data(env, title, n_types, box, density, atoms) -> str:
    return env.get_template("data.j2").render(title=title, n_types=n_types, box=box, density=density, atoms=atoms)


def render_files(p: RunParams, profile: bool = False, cuts=None) -> dict[str, str]:
    """File name -> text of every file of the deck folder.  `profile` makes the engine write its log
    (engine.log) with the timing breakdown of every run (decks/profile.py); it is in no run's deck.
    `cuts` (decks.overhead.CUTS) are the deck edits rendered: by default the run's own (p.cuts, from
    config.yaml's overhead.cuts), which the physics hash renders without (decks.provenance)."""
    chosen = check_cuts(p.cuts if cuts is None else cuts, p.engine)
    p = dataclasses.replace(p, cuts=tuple(c for c in CUTS if c in chosen))  # params.json records them, in CUTS' order
    env = environment(chosen)
    packing = geometry.initial_packing(p)
    mesh = env.get_template("mesh.stl.j2")
    return {
        "in.silo": env.get_template("in.silo.j2").render(p=p, ct=contact_tables(p), blocks=geometry.wall_blocks(p),
                                                             profile=profile),
        "inject.in": env.get_template("inject.in.j2").render(p=p),
        "data.silo": render_data(env, f"R = {fmt_number(p.R)}, seed = {p.seed}, {p.n} disks on a grid", p.n_types,
                                 p.box, p.density, packing_atoms(packing)),
        "silo.stl": mesh.render(name="silo", triangles=geometry.segments_to_triangles(geometry.silo_segments(p), p.d_ave)),
        "lid.stl": mesh.render(name="lid", triangles=geometry.segments_to_triangles(geometry.lid_segments(p), p.d_ave)),
        "count.stl": mesh.render(name="count", triangles=geometry.segments_to_triangles(geometry.count_plane_segments(p), p.d_ave)),
        "params.json": p.to_json() + "\n",
    }


def write_deck(p: RunParams, out: Path, profile: bool = False, cuts=None) -> Path:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        for name, text in render_files(p, profile, cuts).items():
            (tmp / name).write_text(text, encoding="utf-8")
        if out.exists():
            shutil.rmtree(out)
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default=str(REPO / "config.yaml"))
    ap.add_argument("--config-json", default=None,
                    help="already resolved parameters as JSON (what the Snakefile passes) instead of --config")
    ap.add_argument("--preset", default=None, help="override the config's `preset`")
    ap.add_argument("--R", type=float, required=True, help="hole size d_h/d_ave")
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--out", required=True, help="deck folder to write")
    args = ap.parse_args(argv)
    try:
        cfg = json.loads(args.config_json) if args.config_json else load_config(args.config, args.preset)
        p = derive(cfg, args.R, args.seed)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    write_deck(p, Path(args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
