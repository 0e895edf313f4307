"""The paper's four figures and a picture of a jammed configuration (PNG).

Each `plot_*` function draws given data on a given matplotlib Axes; the
numbers come from `postproc.stats.statistics` and the fits.json of `postproc.stats.fit`, and every fitted
curve from `postproc.stats.models.curve`.

    python -m postproc.pages.figures --tables A.csv... --fits fits.json --bin 4 --figure-R 3.6 --outdir results/figures
    python -m postproc.pages.figures --jam-run RUN_DIR --out-jammed results/figures/jammed.png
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

from postproc.base.avalanche_csv import read_tables  # noqa: E402
from postproc.frames.arches import Silo, find_arch, frame_arrays  # noqa: E402
from postproc.stats import statistics as st  # noqa: E402
from postproc.stats.models import MODELS, RANK_METHOD, curve, geometric_below, log_mu, theta_of  # noqa: E402
from runfiles.atomic import replace_with  # noqa: E402
from runfiles.parsers import iter_dump_frames, read_params  # noqa: E402

FIGURES = ("histogram.png", "cumulative.png", "collapse.png", "mean_vs_R.png", "models.png", "jammed.png")
MODEL_STYLE = {"power_law": ("tab:red", "-"), "exponential": ("tab:blue", ":"), "exp_R2": ("tab:green", "--"),
               "essential": ("tab:purple", "-.")}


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
        ax.semilogy(grid, 1 - geometric_below(grid, mean), "k--", lw=1, label=f"exponential, <s> = {mean:.1f}")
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


def fit_quality(fit: dict) -> str:
    """A fit's χ²/dof for a legend, or that it has no dof (as many parameters as points)."""
    if fit.get("dof", 0) > 0:
        return f"χ²/dof = {fit['chi2_dof']:.2f}"
    return f"no dof ({fit['n']} points)" if "n" in fit else "no dof"


def plot_paper_shape(ax, grid, ps: dict | None):
    """The paper's power law with its s0 fitted to our means (the paper gives none), dashed grey."""
    if not ps or "s0" not in ps:
        return
    grid = grid[grid < ps["R_c"]]
    ax.semilogy(grid, curve("power_law", ps, grid), "--", color="0.5",
                label=f"paper's power law (R_c = {ps['R_c']:g}, γ = {ps['gamma']:g}), s0 fitted: {fit_quality(ps)}")


def plot_mean_vs_R(ax, stats, result: dict):
    """Fig. 4: ⟨s⟩(R) with the paper's two fits done our way (the models' weighted fits, result
    being fits.json) and the paper's power law with s0 fitted."""
    ax.errorbar(stats["R"], stats["mean"], yerr=stats["sem"], fmt="o", color="k", capsize=3, label="<s> (non-null)")
    R = np.asarray(stats["R"], dtype=float)
    grid = np.linspace(R.min() - 0.05, R.max() + 0.05, 200)
    models = result.get("models", {})
    pl, ex = models.get("power_law", {}).get("wls", {}), models.get("exponential", {}).get("wls", {})
    if "params" in pl:
        p = pl["params"]
        grid_pl = grid[grid < p["R_c"]]
        ax.semilogy(grid_pl, curve("power_law", pl, grid_pl), "-", color="tab:red",
                    label=f"power law: R_c = {p['R_c']:.2f}, γ = {p['gamma']:.2f}, {fit_quality(pl)}")
    if "params" in ex:
        ax.semilogy(grid, curve("exponential", ex, grid), ":", color="tab:blue",
                    label=f"exponential: ⟨s⟩ ∝ 10^(R/{ex['params']['R_0_10']:.3f}), {fit_quality(ex)}")
    _mean_axes(ax, grid, result, "Mean avalanche size against the hole size", 8)


def _mean_axes(ax, grid, result: dict, title: str, legend_size: int):
    """The paper's law with only s0 fitted, then the axes of ⟨s⟩ against R: log ⟨s⟩, labels, title, legend."""
    plot_paper_shape(ax, grid, result.get("paper_shape"))
    ax.set_yscale("log")
    ax.set_xlabel("R = d_h / d_ave")
    ax.set_ylabel("⟨s⟩")
    ax.set_title(title)
    ax.legend(fontsize=legend_size)


def plot_reproduction(ax, series, paper_fit: dict | None):
    """Fig. 4 for several physics: each series (label, colour, per-R stats with R, mean, sem, and its
    free power law's weighted fit, a ModelFit dict or None) as points and line, and the paper's power law
    with its s0 fitted to the last series (paper_fit: models.paper_shape), dashed grey."""
    lo, hi = np.inf, -np.inf
    for label, colour, stats, fit in series:
        R = np.asarray(stats["R"], dtype=float)
        lo, hi = min(lo, R.min()), max(hi, R.max())
        text = label if fit is None else (f"{label}: R_c = {fit['params']['R_c']:.2f} ± {fit['errors']['R_c']:.2f}, "
                                          f"γ = {fit['params']['gamma']:.2f} ± {fit['errors']['gamma']:.2f}")
        ax.errorbar(R, stats["mean"], yerr=stats["sem"], fmt="o", color=colour, capsize=3, label=text)
        if fit is not None:
            grid = np.linspace(R.min() - 0.05, R.max() + 0.05, 200)
            grid = grid[grid < fit["params"]["R_c"]]
            ax.plot(grid, curve("power_law", fit, grid), "-", color=colour)
    plot_paper_shape(ax, np.linspace(lo - 0.05, hi + 0.05, 200), paper_fit)
    ax.set_yscale("log")
    ax.set_xlabel("R = d_h / d_ave")
    ax.set_ylabel("<s> (non-null avalanches)")
    ax.set_title("Fig. 4: the stated physics and the reproducing one")
    ax.legend(fontsize=8)


def reproduction_figure(series, paper_fit: dict | None, out) -> Path:
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    plot_reproduction(ax, series, paper_fit)
    _save(fig, Path(out))
    return Path(out)


MODEL_STYLE = {"power_law": ("tab:red", "-"), "essential": ("tab:purple", "--"), "exp_R2": ("tab:green", "-."),
               "exponential": ("tab:blue", ":")}


def plot_beyond(ax, stats, pred: dict, fitted: dict):
    """⟨s⟩ against R over every measured R, the frozen predictions of each model (its fit over the paper's
    range, drawn on past it) with their 68 % (thick) and 95 % (thin) bands at the predicted R, and the
    fits over every R (faint)."""
    R = np.asarray(stats["R"], dtype=float)
    at = np.array([float(r) for r in pred["R"]])
    grid = np.linspace(min(R.min(), 3.4) - 0.05, max(R.max(), at.max()) + 0.05, 300)
    for j, (model, (colour, style)) in enumerate(MODEL_STYLE.items()):
        p = pred["models"][model]
        th = theta_of(model, p["params"])
        g = grid[grid < th[1]] if model == "power_law" else grid[grid < th[2]] if model == "essential" else grid
        ax.plot(g, np.exp(log_mu(model, g, th)), style, color=colour, label=f"{model}, frozen")
        x = at + (j - 1.5) * 0.015
        for level, width in (("95", 0.8), ("68", 2.5)):
            lo = np.array([p["at"][r]["bands"][level][0] for r in pred["R"]])
            hi = np.array([p["at"][r]["bands"][level][1] for r in pred["R"]])
            ax.vlines(x, lo, hi, color=colour, lw=width)
        if model in fitted and "params" in fitted[model]:
            ax.plot(g, curve(model, fitted[model], g), style, color=colour, alpha=0.3, lw=0.8)
    ax.errorbar(R, stats["mean"], yerr=stats["sem"], fmt="o", color="k", ms=4, capsize=2, label="<s> measured")
    ax.axvline(pred["fit_range"][1] + 0.02, color="0.7", lw=0.8)
    ax.set_yscale("log")
    ax.set_xlabel("R = d_h / d_ave")
    ax.set_ylabel("<s> (non-null avalanches)")
    ax.set_title("Past the paper's range: the frozen predictions and the data")
    ax.legend(fontsize=8)


def beyond_figure(stats, pred: dict, fitted: dict, out) -> Path:
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    plot_beyond(ax, stats, pred, fitted)
    _save(fig, Path(out))
    return Path(out)


def _ranked_fits(result: dict):
    """(model, its RANK_METHOD fit, bootstrap θ draws) of every model with such a fit."""
    for m in MODELS:
        entry = result.get("models", {}).get(m, {})
        if "extra" in entry.get(RANK_METHOD, {}):
            yield m, entry[RANK_METHOD], entry.get("bootstrap_intervals", {}).get("theta_draws", [])


def model_band(model, draws, grid, level=0.95):
    """The pointwise `level` band of μ(R) over bootstrap θ draws (None with fewer than 10)."""
    if len(draws) < 10:
        return None
    curves = np.array([curve(model, th, grid) for th in draws])
    q = 50 * (1 - level)
    return np.percentile(curves, q, axis=0), np.percentile(curves, 100 - q, axis=0)


def plot_models(axes, stats, result: dict):
    """(a) ⟨s⟩(R) with the four MLE curves and their bootstrap bands; (b) the residuals of each
    model per R, in standard errors; (c) ln⟨s⟩ against R², straight for exp_R2."""
    ax, res, sq = axes
    R = np.asarray(stats["R"], dtype=float)
    mean, sem = np.asarray(stats["mean"], dtype=float), np.asarray(stats["sem"], dtype=float)
    grid = np.linspace(R.min() - 0.05, R.max() + 0.05, 200)
    rank = {r["model"]: r["delta_aic"] for r in result.get("ranking", [])}
    ax.errorbar(R, mean, yerr=sem, fmt="o", color="k", capsize=3, label="⟨s⟩ (non-null)", zorder=5)
    sq.errorbar(R**2, np.log(mean), yerr=sem / mean, fmt="o", color="k", capsize=3, zorder=5)
    fitted = list(_ranked_fits(result))
    width = 0.6 / max(1, len(fitted))
    for k, (m, fit, draws) in enumerate(fitted):
        color, ls = MODEL_STYLE[m]
        label = f"{m} (ΔAIC {rank[m]:.1f})" if m in rank else m
        ax.semilogy(grid, curve(m, fit, grid), ls, color=color, label=label)
        band = model_band(m, draws, grid)
        if band is not None:
            ax.fill_between(grid, *band, color=color, alpha=0.15, lw=0)
        res.plot(R + (k - (len(fitted) - 1) / 2) * width * 0.1, (mean - curve(m, fit, R)) / sem, "o",
                 color=color, label=m)
        sq.plot(grid**2, log_mu(m, grid, theta_of(m, fit)), ls, color=color)
    _mean_axes(ax, grid, result, "(a) the four models (MLE), 95 % bootstrap bands", 7)
    res.axhline(0, color="0.5", lw=1)
    for y in (-2, 2):
        res.axhline(y, color="0.8", lw=1, ls="--")
    res.set_xlabel("R")
    res.set_ylabel("(⟨s⟩ − model) / s.e.")
    res.set_title("(b) residuals")
    res.legend(fontsize=7)
    sq.set_xlabel("R²")
    sq.set_ylabel("ln ⟨s⟩")
    sq.set_title("(c) ln⟨s⟩ against R² (exp_R2 is straight)")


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
    arch = draw_arch(ax, frame, params)
    what = (f"arch of {arch.n_disks} disks, largest angle {arch.max_angle:.0f}°" if arch.max_angle is not None else
            f"arch of {arch.n_disks} disks" if arch.ids else f"no blocking arch ({arch.reason})")
    ax.set_title(f"Jammed configuration, R = {params['R']:.2f}: {what}\n"
                 f"max speed {speed.max():.2g} cm/s (threshold v0/c = {params['v_jam']:.2g})", fontsize=9)
    return coll


def draw_arch(ax, frame, params: dict):
    """The blocking arch that postproc.frames.arches finds in a jammed frame: its disks outlined in red, the chain
    of their centres, and its largest angle marked at its disk.  Returns the Arch."""
    xy, radius, _, ids = frame_arrays(frame, "jammed frame", 0)
    arch = find_arch(xy, radius, ids, Silo.from_params(params))
    if not arch.ids:
        return arch
    where = {int(i): k for k, i in enumerate(np.asarray(ids))}
    chain = [where[i] for i in arch.ids]
    for k in chain:
        ax.add_patch(Circle(tuple(xy[k]), radius[k], fill=False, edgecolor="red", linewidth=1.6))
    ax.plot(xy[chain, 0], xy[chain, 1], "r-", lw=0.8)
    if arch.angles:
        k = chain[1 + int(np.argmax(arch.angles))]  # the angles are at the chain's inner disks
        ax.annotate(f"{arch.max_angle:.0f}°", xy=tuple(xy[k]), xytext=(0, 24), textcoords="offset points",
                    ha="center", color="red", fontsize=9, arrowprops={"arrowstyle": "-", "color": "red"},
                    bbox={"fc": "white", "ec": "red", "lw": 0.5, "alpha": 0.9})
    return arch


def _save(fig, path):
    replace_with(path, lambda tmp: fig.savefig(tmp, dpi=130, bbox_inches="tight"))
    plt.close(fig)


def make_all(tables, fits_json, bin_width, figure_R, outdir) -> list[Path]:
    """The paper's four figures and the models' figure of an avalanche table and its fits.json."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    table = read_tables(tables)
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
    plot_mean_vs_R(ax, stats, result)
    _save(fig, outdir / "mean_vs_R.png")

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    plot_models(axes, stats, result)
    _save(fig, outdir / "models.png")
    return [outdir / f for f in FIGURES if f != "jammed.png"]


def make_jammed(jam_run, out) -> Path:
    """The first jammed configuration of a run's segment folder, coloured by speed."""
    params = read_params(jam_run)
    frame = next(iter_dump_frames(Path(jam_run) / "jams.dump"))
    fig, ax = plt.subplots(figsize=(7, 6))
    coll = plot_jammed(ax, frame, params)
    fig.colorbar(coll, ax=ax, label="speed [cm/s]", shrink=0.7)
    _save(fig, Path(out))
    return Path(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tables", nargs="+", help="avalanche CSVs (with --fits, --bin, --figure-R, --outdir)")
    ap.add_argument("--fits", help="JSON of postproc.stats.fit --out-json")
    ap.add_argument("--bin", type=int, help="histogram bin width [disks]")
    ap.add_argument("--figure-R", type=float)
    ap.add_argument("--outdir", help="folder of the five figures")
    ap.add_argument("--jam-run", default=None, help="run folder whose first jammed configuration is drawn")
    ap.add_argument("--out-jammed", default=None, help="the picture of --jam-run's jam (e.g. figures/jammed.png)")
    args = ap.parse_args(argv)
    analysis = (args.tables, args.fits, args.bin, args.figure_R, args.outdir)
    if any(a is not None for a in analysis) and not all(a is not None for a in analysis):
        ap.error("--tables, --fits, --bin, --figure-R and --outdir go together")
    if (args.jam_run is None) != (args.out_jammed is None):
        ap.error("--jam-run and --out-jammed go together")
    if args.tables is None and args.jam_run is None:
        ap.error("nothing to draw: give --tables ... --outdir, or --jam-run with --out-jammed")
    try:
        if args.tables is not None:
            make_all(args.tables, args.fits, args.bin, args.figure_R, args.outdir)
        if args.jam_run is not None:
            make_jammed(args.jam_run, args.out_jammed)
    except (ValueError, OSError, StopIteration) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
