"""Writes the cross-check table (CSV, Markdown) and figure from crosscheck's DataFrames."""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .crosscheck import convergence_order  # noqa: E402


def _g(v, digits=6):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    return f"{v:.{digits}g}"


def table_lines(table, meta: dict) -> list[str]:
    """The heading and the table of rows, one line each."""
    out = [f"# Cross-check: LIGGGHTS 3.8 against the reference DEM ({meta['preset']} parameters)", "",
           f"κ = {meta['kn']:g} dyn/cm, ε = {meta['restitution']}, μ = {meta['friction']}, "
           f"dt = {meta['dt_over_tcoll']:.4g} t_coll = {meta['dt']:.4g} s, disks of d = {meta['d']:.5g} cm. "
           "Relative differences; tolerances in the columns beside them.", "",
           "| scene | quantity | LIGGGHTS | reference | analytic | engines Δ | tol | LIGGGHTS vs analytic | tol | holds |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for _, r in table.iterrows():
        out.append(f"| {r.scene} | {r.quantity} | {_g(r.liggghts, 10)} | {_g(r.reference, 10)} | {_g(r.analytic, 6)} | "
                   f"{_g(r.engines_rel_diff, 2)} | {_g(r.engines_tol, 1)} | {_g(r.liggghts_vs_analytic, 2)} | "
                   f"{_g(r.analytic_tol, 1)} | {'yes' if r.holds else '**no**'} |")
    return out


def markdown(table, conv, meta: dict) -> str:
    out = table_lines(table, meta)
    out += ["", "## Convergence with the time step (head-on, v = v0)", "",
            "| dt/t_coll | engine | restitution error | contact-time error |", "|---|---|---|---|"]
    for _, r in conv.iterrows():
        out.append(f"| {r.dt_over_tcoll} | {r.engine} | {r.restitution_error:.3e} | {r.contact_time_error:.3e} |")
    out += ["", f"Measured order: restitution error ∝ dt^{convergence_order(conv):.2f} (LIGGGHTS), "
            f"dt^{convergence_order(conv, engine='reference'):.2f} (reference); contact time ∝ "
            f"dt^{convergence_order(conv, 'contact_time_error'):.2f}.", ""]
    return "\n".join(out)


def figure(table, conv, path):
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    ax = axes[0, 0]
    head = table[(table.scene.str.startswith("1 ")) & (table.quantity == "restitution_n")]
    v = head.speed_v0
    ax.semilogx(v, head.liggghts, "o", label="LIGGGHTS")
    ax.semilogx(v, head.reference, "x", ms=9, label="reference DEM")
    ax.axhline(head.analytic.iloc[0], color="k", ls="--", lw=1, label="analytic ε")
    ax.set_xlabel("impact speed / v0")
    ax.set_ylabel("normal restitution")
    ax.set_title("Head-on disk-disk collisions")
    ax.legend()
    ax = axes[0, 1]
    for prefix, label in (("2 ", "disk-disk"), ("3 oblique", "disk-wall")):
        sub = table[table.scene.str.startswith(prefix) & (table.quantity == "restitution_t")]
        ang = sub.angle
        ax.plot(ang, sub.liggghts, "o", label=f"{label}, LIGGGHTS")
        ax.plot(ang, sub.reference, "x", ms=9, label=f"{label}, reference")
    ax.set_xlabel("impact angle from the normal [deg]")
    ax.set_ylabel("tangential restitution β")
    ax.set_title("Oblique collisions: sticking (β > 0) to sliding")
    ax.legend(fontsize=8)
    ax = axes[1, 0]
    for engine, mk in (("liggghts", "o-"), ("reference", "x--")):
        sub = conv[conv.engine == engine]
        ax.loglog(sub.dt_over_tcoll, sub.restitution_error, mk, label=f"restitution, {engine}")
        ax.loglog(sub.dt_over_tcoll, sub.contact_time_error, mk, alpha=0.5, label=f"contact time, {engine}")
    ax.set_xlabel("dt / t_coll")
    ax.set_ylabel("relative error against the closed form")
    ax.set_title(f"Convergence: restitution error ∝ dt^{convergence_order(conv):.2f}")
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    pile = table[table.scene.str.startswith("5 ")].iloc[0]
    dev = np.maximum(np.asarray(pile.pile_deviation), 1e-18)
    ax.semilogy(pile.pile_steps, dev, "-")
    ax.axvline(int(pile.quantity.split("<= ")[1]), color="k", ls=":", lw=1)
    ax.set_xlabel("step")
    ax.set_ylabel("max |x_LIGGGHTS - x_reference| [cm]")
    ax.set_title(f"{pile.scene[2:]}: trajectories (compared window dotted)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_outputs(table, conv, meta: dict, outdir) -> list[Path]:
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    flat = table.drop(columns=[c for c in ("pile_deviation", "pile_steps") if c in table.columns])
    paths = [outdir / "table.csv", outdir / "convergence.csv", outdir / "table.md", outdir / "crosscheck.png",
             outdir / "meta.json"]
    flat.to_csv(paths[0], index=False)
    conv.to_csv(paths[1], index=False)
    paths[2].write_text(markdown(table, conv, meta) + "\n", encoding="utf-8")
    figure(table, conv, paths[3])
    paths[4].write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
    return paths


def hysteresis_figure(table, curve, path):
    """Restitution against impact speed (scenes 7) over the continuous law's curve."""
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for wall, mk, label in ((False, "o", "disk-disk"), (True, "s", "disk-wall")):
        sub = table[table.scene.str.startswith("7 ") & (table.quantity == "restitution_n") & (table.wall == wall)]
        ax.semilogx(sub.speed_v0, sub.liggghts, mk, mfc="none", ms=9, label=f"{label}, LIGGGHTS")
        ax.semilogx(sub.speed_v0, sub.reference, "x", ms=6, label=f"{label}, reference DEM")
    ax.semilogx(curve["speed_v0"], curve["restitution"], "k-", lw=1, label="closed form (decks/hysteresis.py)")
    ax.axhline(curve["epsilon"], color="0.5", ls="--", lw=1, label="ε (the dashpot's, at every speed)")
    ax.set_xlabel("impact speed / v0")
    ax.set_ylabel("normal restitution (mean over contact phases)")
    ax.set_title("hooke/hysteresis without a dashpot: ε at v0 only")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_hysteresis_outputs(table, meta: dict, curve: dict, outdir) -> list[Path]:
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    paths = [outdir / "table.csv", outdir / "table.md", outdir / "crosscheck.png", outdir / "meta.json"]
    table.to_csv(paths[0], index=False)
    paths[1].write_text("\n".join(table_lines(table, meta)) + "\n", encoding="utf-8")
    hysteresis_figure(table, curve, paths[2])
    paths[3].write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
    return paths
