"""A short Markdown report of a sweep or of a committed ledger: per-R statistics, fits beside the paper, figures.

    python -m postproc.pages.report --fits fits.json --preset NAME --figures DIR --out report.md
    python -m postproc.pages.report --fits fits.json --dataset data/NAME [--config config.yaml] --figures DIR --out report.md

A ledger's report is headed by what its dataset.json records: the preset its runs were made under and
their physics, which is not what that preset renders now if the preset has moved on.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from decks.params import wall_friction
from runfiles.atomic import write_text_atomic
from settings.config import ConfigError, read_raw

from postproc.base.formatting import fmt
from postproc.pages.figures import FIGURES
from postproc.stats import fittable
from postproc.stats.models import RANK_METHOD
from postproc.stats.search import dataset_config
from postproc.storage.ledger import LedgerError, dataset_record


def _f(v, digits=4):
    return fmt(v, digits)


def ledger_about(ledger: Path, raw: dict) -> tuple[str, list[str]]:
    """(the title of a ledger's report, the lines that say what its runs are): the preset dataset.json records,
    the physics hash, κ [dyn/cm], the disk-wall μ and the time step, and whether that preset now renders
    other physics (postproc.stats.search.dataset_config)."""
    ds = dataset_record(ledger)
    cfg, moved_on = dataset_config(raw, ledger)
    ct = cfg["contact"]
    line = (f"Runs of preset `{ds['preset']}`, physics {ds['physics_hash'][:12]} ({ds['liggghts_version']}): "
            f"κ = {ct['kn']:g} dyn/cm, μ = {ct['friction']:g}, disk-wall μ = {wall_friction(ct):g}, "
            f"ε = {ct['restitution']:g}, dt = {cfg['time']['dt_over_tcoll']:g} t_coll.")
    if ds["preset"] not in (raw.get("presets") or {}):
        line += (f" Preset `{ds['preset']}` is no longer in the config: these are the runs' physics, as their "
                 f"dataset.json records it.")
    elif moved_on:
        line += (f" Preset `{ds['preset']}` now renders other physics: these are the runs' physics, as their "
                 f"dataset.json records it.")
    return f"ledger `{Path(ledger).name}`", [line]


def render(result: dict, preset: str, figures_rel: str, summary: str | None = None,
           figures: list[str] | None = None, title: str | None = None, about: list[str] | None = None) -> str:
    """The report; its title names `title` (a ledger), else the preset `preset`, and `about` follows it."""
    out = [f"# silo-jamming report ({title or f'preset `{preset}`'})", "", *(about and [*about, ""] or []),
           "Avalanche statistics per hole size R = d_h/d_ave; ⟨s⟩ over non-null avalanches, "
           "standard error std/√n.", "",
           "| R | avalanches | runs | null prob. | ⟨s⟩ | s.e. |", "|---|---|---|---|---|---|"]
    for r in result["per_R"]:
        out.append(f"| {r['R']:.2f} | {r['n']} | {r['n_runs']} | {_f(r['null_prob'], 3)} | {_f(r['mean'])} | {_f(r['sem'], 3)} |")
    if summary:
        out += ["", "## Runs and cost (core-seconds of LIGGGHTS, from the ledger's records)", "", summary.strip()]
    out += ["", "## Fits of ⟨s⟩(R)", "", "| quantity | this sweep | paper |", "|---|---|---|"]
    models = result["models"]
    out += fittable.markdown(fittable.rows(models, result["paper"]))
    ps = result.get("paper_shape", {})
    if ps.get("dof"):
        out.append(f"| the paper's power law, only s0 fitted: χ²/dof ({ps['dof']} dof), p | "
                   f"{_f(ps['chi2_dof'], 3)}, p = {ps['p_value']:.3g} | |")
    if result.get("ranking"):
        out += ["", "## Models of ⟨s⟩(R) ranked by AIC", "",
                "Maximum likelihood of the avalanches (non-null sizes geometric with mean μ(R)); the weighted fit "
                "of the means beside it. The paper could not decide between its power law and exponential.", "",
                "| model | ΔAIC | parameters (maximum likelihood) | χ²/dof of the means (weighted fit) |",
                "|---|---|---|---|"]
        for r in result["ranking"]:
            m = models[r["model"]]
            ranked = m[RANK_METHOD]
            par = ", ".join(f"{k} = {_f(v)} ± {_f(ranked['errors'].get(k), 2)}" for k, v in ranked["params"].items()
                            if k not in ("ln_s0", "s0"))
            out.append(f"| {r['model']} | {r['delta_aic']:.2f} | {par} | {_f(m['wls'].get('chi2_dof'), 3)} |")
        pw = result.get("p_wrong")
        if pw:
            out += ["", f"Probability that preferring `{pw['best']}` is wrong (parametric bootstrap of the likelihood "
                        "ratio: data made by the rival favour it as much as ours): " +
                    ", ".join(f"{m} {_f(v['p_wrong'], 3)} ({v['simulations']} simulations)" for m, v in pw["against"].items())]
        iv = {m: e["bootstrap_intervals"] for m, e in models.items() if "bootstrap_intervals" in e}
        if iv:
            out += ["", "95 % block-bootstrap intervals (runs, or blocks of 25 consecutive avalanches where an R has "
                        "fewer than 10 runs):", ""]
            for m, b in iv.items():
                out.append(f"- {m} ({b['replicates']} replicates): " + ", ".join(
                    f"{k} [{_f(lo)}, {_f(hi)}]" for k, (lo, hi) in b["interval"].items() if k not in ("ln_s0", "s0")))
        out += ["", "⟨s⟩ with the null avalanches counted as 0 (the paper does not say which it used):", "",
                "| R | ⟨s⟩ non-null | ⟨s⟩ all |", "|---|---|---|"]
        for r in result["per_R"]:
            out.append(f"| {r['R']:.2f} | {_f(r['mean'])} ± {_f(r['sem'], 2)} | {_f(r['mean_all'])} ± {_f(r['sem_all'], 2)} |")
    out += distribution_section(result)
    out += ["", "## Figures", ""]
    for name in (FIGURES if figures is None else figures):
        out.append(f"![{name}]({figures_rel}/{name})")
        out.append("")
    return "\n".join(out)


def distribution_section(result: dict) -> list[str]:
    """n(s) against the exponential (geometric) law per R: the χ² test, and the smallest avalanches,
    where the paper's Fig. 1 shows a weak dip (its Figs. 1-3 are histogram.png, cumulative.png and
    collapse.png)."""
    gof, small = result.get("geometric_gof"), result.get("small_s")
    if not gof or not small:
        return []
    out = ["", "## n(s) against the exponential law (the paper's Figs. 1–3)", "",
           "Non-null sizes at each R against a geometric law of the same mean (the paper: \"basically an "
           "exponential form, except for a spike at s = 0 and a weak dip for small s\"). χ² over bins of ≥ 5 "
           f"expected; the small avalanches are those with s ≤ max(1, ⌊{small['fraction']:g}·⟨s⟩⌋), their "
           "count against the law's, with its binomial error under the law. Avalanches are taken as independent.", "",
           "| R | non-null | χ²/dof | p | small s: cut | observed | expected | observed/expected | σ |",
           "|---|---|---|---|---|---|---|---|---|"]
    for R, g in gof.items():
        k = small["per_R"].get(R)
        if k is None:
            continue
        out.append(f"| {R} | {g['n']} | {_f(g['chi2'], 3)}/{g['dof']} | {_f(g['p_value'], 2)} | {k['cut']} | "
                   f"{k['observed']} | {_f(k['expected'], 3)} | {_f(k['ratio'], 2)} ± {_f(k['ratio_err'], 2)} | "
                   f"{_f(k['sigmas'], 2)} |")
    a = small["all"]
    out.append(f"| all | {a['n']} | | | | {a['observed']} | {_f(a['expected'], 4)} | "
               f"{_f(a['ratio'], 3)} ± {_f(a['ratio_err'], 2)} | {_f(a['sigmas'], 2)} |")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--fits", required=True)
    who = ap.add_mutually_exclusive_group(required=True)
    who.add_argument("--preset", help="the sweep's preset")
    who.add_argument("--dataset", help="a committed ledger folder data/NAME")
    ap.add_argument("--config", default="config.yaml", help="with --dataset: the config its recorded preset is read in")
    ap.add_argument("--figures", required=True, help="folder with the PNGs")
    ap.add_argument("--summary", default=None, help="Markdown table of runs and cost (postproc.stats.summary --out)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    with open(args.fits, encoding="utf-8") as fh:
        result = json.load(fh)
    out = Path(args.out)
    rel = os.path.relpath(args.figures, out.parent)
    summary = Path(args.summary).read_text(encoding="utf-8") if args.summary else None
    present = [f for f in FIGURES if (Path(args.figures) / f).exists()]
    try:
        title, about = ledger_about(Path(args.dataset), read_raw(args.config)) if args.dataset else (None, None)
    except (LedgerError, ConfigError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    write_text_atomic(out, render(result, args.preset, rel, summary, present, title, about) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
