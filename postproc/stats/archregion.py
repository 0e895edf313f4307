"""Does the block of `protocol.unjam: local` hold the blocking arch?  The fraction of jams whose every
arch disk has its centre inside the block over the opening, per R.

    python -m postproc.stats.archregion RUN_OR_DUMP ... [--margin M] [--height H] [--json]

Each argument is a jams.dump or a folder searched for jams.dump files, each with its run's
params.json beside it (postproc.frames.arches finds the arches and checks the frames).  The block is the
deck's (decks/params.py: _unjam): |x| <= d_h/2 + M d_ave and -d_ave/2 <= y <= H d_ave, the bottom at
y = 0.  Each run is measured against its own block, the `local_region` of its params.json; a run
whose params predate it takes the config's protocol.local_margin and local_height.  --margin and
--height set M or H for every run instead (to size a block on the jams of tap runs).  A jam without
an arch across the opening is not counted.  Each fraction comes with its binomial error (or, at 0 or
all, its 68 % bound) and count.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from postproc.base.binomial import binomial, cell
from postproc.frames.arches import Silo, check_frame, find_arch, frame_arrays, load_params
from runfiles.parsers import ParseError, iter_dump_frames
from settings.config import ConfigError, load_config


def arch_extents(dump, params: dict) -> list[tuple[float, float, float]]:
    """Per frame with an arch: how far [d_ave] the arch's centres reach beyond an edge of the opening
    (|x| - d_h/2, largest), above the bottom (largest y) and below it (smallest y)."""
    silo = Silo.from_params(params, Path(dump).parent)
    out = []
    for k, f in enumerate(iter_dump_frames(dump)):
        xy, r, v, ids = frame_arrays(f, dump, k)
        check_frame(xy, r, v, ids, silo, dump, k, f.timestep)
        arch = find_arch(xy, r, ids, silo)
        if not arch.n_disks:
            continue
        c = np.asarray(xy)[np.isin(np.asarray(ids), arch.ids)]
        d = silo.d_ave
        out.append((float((np.abs(c[:, 0]).max() - 0.5 * silo.hole) / d), float(c[:, 1].max() / d),
                    float(c[:, 1].min() / d)))
    return out


def held(extents, margin: float, height: float) -> tuple[int, int]:
    """(jams whose arch lies inside the block, jams with an arch)."""
    k = sum(1 for beyond, top, low in extents if beyond <= margin and top <= height and low >= -0.5)
    return k, len(extents)


def run_block(params: dict, default: tuple[float, float] | None, where: Path = Path("params.json")) -> tuple[float, float] | None:
    """(M, H) [d_ave] of a run's block, from its params' local_region, or `default` when they lack it."""
    if "local_region" not in params:
        return default
    xlo, xhi, ylo, yhi = params["local_region"]
    d = params["d_ave"]
    if abs(xlo + xhi) > 1e-9 * d or abs(ylo + 0.5 * d) > 1e-9 * d:
        raise ParseError(Path(where), None,
                         f"local_region {params['local_region']} is not the deck's block (symmetric about the "
                         f"opening, from d_ave/2 below the bottom)")
    return (xhi - 0.5 * params["hole"]) / d, yhi / d


def dumps_of(paths) -> list[Path]:
    out = []
    for p in map(Path, paths):
        if p.is_dir():
            out += sorted(p.rglob("jams.dump"))
        elif p.is_file():
            out.append(p)
        else:
            raise ParseError(p, None, "no such file or folder")
    if not out:
        raise ParseError(Path(paths[0]) if paths else Path("."), None, "no jams.dump found")
    return out


def coverage(paths, margin: float | None = None, height: float | None = None,
             default: tuple[float, float] | None = None) -> list[dict]:
    """One row per R: the block's hold on the arches of every dump under `paths`.  Each run's own block
    (run_block, `default` for params without one) unless `margin` and `height` are given."""
    by_R: dict[float, list] = {}
    blocks: dict[float, set] = {}
    for dump in dumps_of(paths):
        params = load_params(dump.parent)
        if margin is not None and height is not None:
            block = (margin, height)
        else:
            block = run_block(params, default, dump.parent / "params.json")
            if block is None:
                raise ParseError(dump.parent / "params.json", None, "no local_region, and no default block given")
            block = (block[0] if margin is None else margin, block[1] if height is None else height)
        R = float(params["R"])
        by_R.setdefault(R, []).append((arch_extents(dump, params), block))
        blocks.setdefault(R, set()).add(tuple(round(v, 9) for v in block))
    rows = []
    for R in sorted(by_R):
        counts = [held(ext, *block) for ext, block in by_R[R]]
        k, n = sum(c[0] for c in counts), sum(c[1] for c in counts)
        ext = [e for run, _ in by_R[R] for e in run]
        b = binomial(k, n)
        a = np.array(ext) if ext else np.zeros((0, 3))
        rows.append({"R": R, "held": k, "arches": n, "fraction": b["p"], "fraction_text": cell(b) if n else "–",
                     "blocks": sorted(blocks[R]),
                     "beyond_edge_max": float(a[:, 0].max()) if n else float("nan"),
                     "top_max": float(a[:, 1].max()) if n else float("nan")})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m postproc.stats.archregion", description=__doc__.split("\n\n")[0])
    ap.add_argument("paths", nargs="+", help="jams.dump files, or folders searched for them")
    ap.add_argument("--margin", type=float, help="block half-width beyond each edge [d_ave], for every run "
                    "(default: each run's own, or the config's for params without one)")
    ap.add_argument("--height", type=float, help="block height above the bottom [d_ave], for every run (default: as --margin)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    try:
        proto = load_config()["protocol"]
    except ConfigError as exc:
        print(f"archregion: config.yaml: {exc}", file=sys.stderr)
        return 2
    try:
        rows = coverage(args.paths, args.margin, args.height, (proto["local_margin"], proto["local_height"]))
    except ParseError as exc:
        print(f"archregion: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps({"margin": args.margin, "height": args.height, "rows": rows}, indent=1))
        return 0
    given = [f"{k} for every run" for k, v in (("M", args.margin), ("H", args.height)) if v is not None]
    print("block: |x| <= d_h/2 + M d_ave, -0.5 <= y/d_ave <= H" + (f" ({', '.join(given)})" if given else ""))
    print("R      held / arches   fraction          reach beyond edge, top [d_ave]   blocks (M, H)")
    for r in rows:
        blocks = " ".join(f"({m:g}, {h:g})" for m, h in r["blocks"])
        print(f"{r['R']:<6.2f} {r['held']:>5d} / {r['arches']:<6d}  {r['fraction_text']:<15s}  "
              f"{r['beyond_edge_max']:.2f}, {r['top_max']:.2f}                       {blocks}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
