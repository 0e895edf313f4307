"""The paper's four figures and a picture of a jammed configuration (PNG).

Each `plot_*` function draws given data on a given matplotlib Axes; the
numbers come from `postproc.statistics` and `postproc.fit`.

    python -m postproc.figures --tables A.csv... --fits fits.json --jam-run RUN_DIR \
        --bin 4 --figure-R 3.6 --outdir results/figures
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from . import statistics as st  # noqa: E402
from .atomic import replace_with  # noqa: E402
from .fit import FitResult, exponential_curve, power_law_curve  # noqa: E402
from .parsers import iter_dump_frames, read_params  # noqa: E402

FIGURES = ("histogram.png", "cumulative.png", "collapse.png", "mean_vs_R.png", "jammed.png")


def plot_histogram(ax, edges, counts, bin_width, R):
    ax.bar(edges, counts, width=bin_width, align="edge", color="tab:blue", edgecolor="k", linewidth=0.4)
    ax.set_xlabel("avalanche size s")
    ax.set_ylabel(f"n(s)  (bin {bin_width})")
    ax.set_title(f"Histogram of avalanches, R = {R:.2f} (null avalanches excluded)")


def plot_cumulative(ax, s, w, R, mean=None):
    """w(s) with, for reference, the geometric (discrete exponential) law of the same mean:
    P(s) = (1 - p) p^(s-1), w(s) = p^(s-1), p = 1 - 1/<s>."""
    ax.semilogy(s, w, "o", ms=3, label="simulation")
    if mean and mean > 1 and len(s):
        grid = np.linspace(1, s.max(), 200)
        ax.semilogy(grid, (1 - 1 / mean) ** (grid - 1), "k--", lw=1, label=f"exponential, <s> = {mean:.1f}")
    ax.set_xlabel("s")
    ax.set_ylabel("w(s)")
    ax.set_title(f"Cumulative distribution w(s), R = {R:.2f} (nulls excluded)")
    ax.legend()


def plot_collapse(ax, curves: dict):
    for R, (x, w) in sorted(curves.items()):
        ax.semilogy(x, w, ".", ms=3, label=f"R = {R:.2f}")
    grid = np.linspace(0, max((x.max() for x, _ in curves.values()), default=1), 200)
    ax.semilogy(grid, np.exp(-grid), "k--", lw=1, label="exp(-s/<s>)")
    ax.set_xlabel("s / <s>")
    ax.set_ylabel("w(s)")
    ax.set_title("Collapse of the cumulatives")
    ax.legend(fontsize=7, ncol=2)


def plot_mean_vs_R(ax, stats, fits: dict):
    ax.errorbar(stats["R"], stats["mean"], yerr=stats["sem"], fmt="o", color="k", capsize=3, label="<s> (non-null)")
    R = np.asarray(stats["R"], dtype=float)
    grid = np.linspace(R.min() - 0.05, R.max() + 0.05, 200)
    pl, ex = fits.get("power_law", {}), fits.get("exponential", {})
    if "params" in pl:
        f = FitResult(**pl)
        grid_pl = grid[grid < f.params["R_c"]]
        ax.semilogy(grid_pl, power_law_curve(f, grid_pl), "-", color="tab:red",
                    label=f"power law: R_c = {f.params['R_c']:.2f}, γ = {f.params['gamma']:.2f}, χ²/dof = {f.chi2_dof:.2f}")
    if "params" in ex:
        f = FitResult(**ex)
        ax.semilogy(grid, exponential_curve(f, grid), ":", color="tab:blue",
                    label=f"exponential: ⟨s⟩ ∝ 10^(R/{f.params['R_0_10']:.3f}), χ²/dof = {f.chi2_dof:.2f}")
    ax.set_yscale("log")
    ax.set_xlabel("R = d_h / d_ave")
    ax.set_ylabel("<s>")
    ax.set_title("Mean avalanche size against the hole size")
    ax.legend(fontsize=8)


def plot_jammed(ax, frame, params: dict, height_d: float = 12.0):
    """Disks to scale near the opening, coloured by speed, with the silo walls."""
    x, y, r = frame["x"], frame["y"], frame["radius"]
    speed = np.hypot(frame["vx"], frame["vy"])
    top = height_d * params["d_ave"]
    keep = y < top + r
    patches = [Circle((xi, yi), ri) for xi, yi, ri in zip(x[keep], y[keep], r[keep])]
    coll = PatchCollection(patches, cmap="viridis", edgecolor="k", linewidth=0.3)
    coll.set_array(speed[keep])
    ax.add_collection(coll)
    half, h = 0.5 * params["width"], 0.5 * params["hole"]
    ax.plot([-half, -h], [0, 0], "k-", lw=2)
    ax.plot([h, half], [0, 0], "k-", lw=2)
    ax.plot([-half, -half], [0, top], "k-", lw=2)
    ax.plot([half, half], [0, top], "k-", lw=2)
    ax.set_xlim(-half - 0.3, half + 0.3)
    ax.set_ylim(-2 * params["d_ave"], top)
    ax.set_aspect("equal")
    ax.set_xlabel("x [cm]")
    ax.set_ylabel("y [cm]")
    ax.set_title(f"Jammed configuration, R = {params['R']:.2f}, max speed {speed.max():.2g} cm/s "
                 f"(threshold v0/c = {params['v_jam']:.2g})")
    return coll


def _save(fig, path):
    replace_with(path, lambda tmp: fig.savefig(tmp, dpi=130, bbox_inches="tight"))
    plt.close(fig)


def make_all(tables, fits_json, jam_run, bin_width, figure_R, outdir) -> list[Path]:
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    table = st.read_tables(tables)
    with open(fits_json, encoding="utf-8") as fh:
        result = json.load(fh)
    R = st.nearest_R(table, figure_R)
    sizes = table.loc[table.R == R, "size"].to_numpy()

    fig, ax = plt.subplots(figsize=(7, 4.5))
    plot_histogram(ax, *st.histogram(sizes, bin_width), bin_width, R)
    _save(fig, outdir / "histogram.png")

    fig, ax = plt.subplots(figsize=(7, 4.5))
    nz = sizes[sizes > 0]
    plot_cumulative(ax, *st.cumulative(sizes), R, mean=nz.mean() if len(nz) else None)
    _save(fig, outdir / "cumulative.png")

    fig, ax = plt.subplots(figsize=(7, 4.5))
    plot_collapse(ax, st.collapse(table))
    _save(fig, outdir / "collapse.png")

    fig, ax = plt.subplots(figsize=(7, 4.5))
    stats = st.per_R(table)
    plot_mean_vs_R(ax, stats, result["fits"])
    _save(fig, outdir / "mean_vs_R.png")

    if jam_run is None:  # e.g. figures of a ledger, which keeps avalanches, not configurations
        return [outdir / f for f in FIGURES if f != "jammed.png"]
    params = read_params(jam_run)
    frame = next(iter_dump_frames(Path(jam_run) / "jams.dump"))
    fig, ax = plt.subplots(figsize=(7, 6))
    coll = plot_jammed(ax, frame, params)
    fig.colorbar(coll, ax=ax, label="speed [cm/s]", shrink=0.7)
    _save(fig, outdir / "jammed.png")
    return [outdir / f for f in FIGURES]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tables", nargs="+", required=True)
    ap.add_argument("--fits", required=True, help="JSON of postproc.fit --out-json")
    ap.add_argument("--jam-run", default=None, help="run folder whose first jammed configuration is drawn (jammed.png)")
    ap.add_argument("--bin", type=int, required=True, help="histogram bin width [disks]")
    ap.add_argument("--figure-R", type=float, required=True)
    ap.add_argument("--outdir", required=True)
    args = ap.parse_args(argv)
    try:
        make_all(args.tables, args.fits, args.jam_run, args.bin, args.figure_R, args.outdir)
    except (ValueError, OSError, StopIteration) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
