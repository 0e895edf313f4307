"""Past the paper's range: the measured ⟨s⟩ against the frozen predictions, and the models refitted.

    python -m postproc.verdict [--data data] [--predictions docs/predictions.json] [--out docs/beyond.md]
                               [--figure docs/fig4_beyond.png]

The data are every data set of the predictions' physics (by physics hash), pooled.  The page gives:
- per predicted R, the measured ⟨s⟩ of the non-null avalanches (error: the larger of the i.i.d. and the
  block-bootstrap one) and its deviation from each model's frozen prediction (predictions.deviation);
- the four models fitted by maximum likelihood over every R, ranked by AIC, and the block-bootstrap
  probability that another model ranks first (`ranking_wrong`);
- the power law's one-sided 95 % lower bound on R_c from its profile likelihood (`rc_lower_bound`);
- Fig. 4 over every R, with the frozen 68 % and 95 % bands.
The likelihood treats avalanches as independent geometric sizes; consecutive avalanches of a run are
correlated, so the profile bound is narrower than a bootstrap's (the page says so).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from runfiles.atomic import write_text_atomic

from . import models
from . import figures as F
from .compare import block_mean_error
from .ledger import LedgerError, datasets_of_physics, load
from .predictions import deviation
from .statistics import per_R

SHOWN = {"power_law": ("R_c", "gamma"), "essential": ("R_c", "b"), "exp_R2": ("a",), "exponential": ("R_0_10",)}
MIN_NONNULL = 25     # non-null avalanches at an R before its ⟨s⟩ is set against a prediction in σ
MIN_RUNS_SIGMA = 2   # ... and runs: the block bootstrap's error needs more than one run's blocks
N_BOOT = 200
SEED = 5
LITERATURE = (
    ("Janda et al., EPL 84, 44002 (2008)", "find no critical outlet size in a 2-D silo",
     ("exponential", "exp_R2")),
    ("Thomas and Durian, PRL 114, 178001 (2015)", "fit an exponential in the hole width to the power of the "
     "dimension, and find no sharp transition", ("exp_R2",)),
)


class VerdictError(ValueError):
    """The verdict cannot be drawn from these data."""


def measured(table, st, Rs) -> dict:
    """R text -> {n, runs, nulls, mean, sem, enough} of the non-null sizes at each R of Rs that the table
    holds (st: its statistics.per_R)."""
    out = {}
    for R in Rs:
        row = st[np.isclose(st["R"], float(R))]
        if not len(row) or not row.iloc[0]["n_nonnull"] > 1:
            continue
        row = row.iloc[0]
        sub = table[np.isclose(table["R"], float(R))]
        out[R] = {"n": int(row["n"]), "runs": int(row["n_runs"]), "nulls": int(row["n"] - row["n_nonnull"]),
                  "mean": float(row["mean"]), "sem": max(float(row["sem"]), block_mean_error(sub)),
                  "enough": int(row["n_nonnull"]) >= MIN_NONNULL and int(row["n_runs"]) >= MIN_RUNS_SIGMA}
    return out


def fits(table) -> dict:
    """model -> its maximum-likelihood ModelFit over every R of the table."""
    nz = table[table["size"] > 0]
    return {m: models.fit_mle(m, nz["R"], nz["size"]) for m in models.MODELS}


def ranking_wrong(table, fitted: dict, n_boot: int = N_BOOT, seed: int = SEED) -> dict:
    """Block-bootstrap replicates refitted from the full fits: how often each model ranks first by AIC,
    the share in which a model other than the AIC-best does (p_wrong: the ranking's instability, not a
    p-value), and the power law's R_c of each replicate (rc_draws)."""
    best = min(fitted, key=lambda m: fitted[m].aic)
    rng = np.random.default_rng(seed)
    first = {m: 0 for m in fitted}
    rc_draws = []
    done = 0
    for _ in range(n_boot):
        rep = models.block_resample(table, rng)
        nz = rep[rep["size"] > 0]
        aic = {}
        for m, f in fitted.items():
            try:
                fit = models.fit_mle(m, nz["R"], nz["size"], theta0=f.extra["theta"], polish=False)
            except models.FIT_ERRORS:
                continue
            aic[m] = fit.aic
            if m == "power_law":
                rc_draws.append(fit.params["R_c"])
        if len(aic) == len(fitted):
            first[min(aic, key=aic.get)] += 1
            done += 1
    return {"best": best, "replicates": done, "first": first, "rc_draws": rc_draws,
            "p_wrong": (done - first[best]) / done if done else float("nan")}


def rc_lower_bound(table, fit) -> dict:
    """The power law's one-sided 95 % lower bound on R_c from the non-null sizes of `table`, starting at
    its maximum-likelihood fit `fit` (models.rc_lower_bound): {bound, mle, at_top}."""
    nz = table[table["size"] > 0]
    Rs, n, S = models.sufficient(nz["R"], nz["size"])
    return models.rc_lower_bound(Rs, n, S, np.array(fit.extra["theta"], dtype=float))


def _pm(v: float, e: float) -> str:
    d = max(0, 1 - int(math.floor(math.log10(e)))) if e > 0 else 0
    return f"{v:.{d}f} ± {e:.{d}f}"


def build(data: Path, pred: dict) -> tuple[str, dict]:
    """(the page, the figure's inputs) from the ledger and the frozen predictions."""
    folders = datasets_of_physics(data, pred["physics_hash"])
    if not folders:
        raise VerdictError(f"no data set under {data} has the predictions' physics {pred['physics_hash'][:12]}")
    table, _ = load(folders)
    names = ", ".join(f"`{p.name}`" for p in folders)
    st = per_R(table)
    meas = measured(table, st, pred["R"])
    lines = ["# Past the paper's range: does ⟨s⟩ diverge at a finite R_c?", "",
             f"Generated by `snakemake --cores 2 docs` from {names} and the predictions frozen in "
             f"[predictions.json](predictions.json) (commit {pred['commit'][:12]}, data set digest "
             f"{pred['dataset_digest']}). Do not edit.", ""]
    if not meas:
        lines += ["No avalanches at the predicted R yet. The frozen predictions:", ""]
    lines += ["## The measured ⟨s⟩ against the frozen predictions", "",
              "Each cell: the model's prediction with its 68 % band, and the measurement's deviation from it in σ. "
              "The σ combines the measurement's error with the band's half on the measurement's side.",
              f"A deviation needs {MIN_NONNULL} non-null avalanches from {MIN_RUNS_SIGMA} runs or more.", "",
              "| R | avalanches (runs) | measured ⟨s⟩ | " + " | ".join(f"`{m}`" for m in models.MODELS) + " |",
              "|---|---|---|" + "---|" * len(models.MODELS)]
    for R in pred["R"]:
        m = meas.get(R)
        cells = []
        for model in models.MODELS:
            p = pred["models"][model]["at"][R]
            lo, hi = p["bands"]["68"]
            dev = (f"<br>({deviation(p, m['mean'], m['sem']):+.1f}σ)" if m and m["enough"] else
                   "<br>(too few for a σ)" if m else "")
            cells.append(f"{p['mean']:.0f} ({lo:.0f}–{hi:.0f}){dev}")
        got = (f"{m['n']} ({m['runs']})", _pm(m["mean"], m["sem"])) if m else ("0", "not measured")
        lines.append(f"| {R} | {got[0]} | {got[1]} | " + " | ".join(cells) + " |")
    lines += ["", "The 95 % bands are in the file.", ""]
    fig = {"stats": st, "pred": pred, "fitted": {}}
    if meas:
        fitted = fits(table)
        rank = ranking_wrong(table, fitted)
        order = sorted(fitted, key=lambda k: fitted[k].aic)
        bound = rc_lower_bound(table, fitted["power_law"])
        top = float(table["R"].max())
        wrong = (f"another model ranks first in {rank['p_wrong']:.0%} of them" if rank["replicates"]
                 else "no replicate could refit all four models")
        lines += [f"## The four models over R = {table['R'].min():.2f}–{top:.2f}", "",
                  f"Maximum likelihood of {int((table['size'] > 0).sum())} non-null avalanches. "
                  f"In {rank['replicates']} block-bootstrap replicates, {wrong}.", "",
                  "| model | ΔAIC | parameters | first in replicates |", "|---|---|---|---|"]
        for k in order:
            fk = fitted[k]
            par = ", ".join(f"{n} = {_pm(fk.params[n], fk.errors[n])}" if fk.errors.get(n) and math.isfinite(fk.errors[n])
                            else f"{n} = {fk.params[n]:.3g}" for n in SHOWN[k])
            lines.append(f"| `{k}` | {fk.aic - fitted[order[0]].aic:.1f} | {par} | {rank['first'][k]} |")
        boot = (f"{np.percentile(rank['rc_draws'], 5):.2f}" if len(rank["rc_draws"]) >= 20 else "not measured")
        lines += ["", "| lower bound on the power law's R_c (one-sided 95 %) | value | what it assumes |",
                  "|---|---|---|",
                  f"| profile likelihood | {'none above R = ' + format(top, 'g') if bound['at_top'] else format(bound['bound'], '.2f')} "
                  "| every avalanche independent of the others |",
                  f"| block bootstrap, 5th percentile of R_c | {boot} | blocks of {models.BLOCK} consecutive "
                  "avalanches (or whole runs) independent |", "",
                  f"The maximum-likelihood R_c is {bound['mle']:.2f}.", ""]
        lines += ["## What the literature claims", "",
                  "| work | claims | its laws here | replicates that rank one of them first |", "|---|---|---|---|"]
        for work, claim, supports in LITERATURE:
            share = (f"{sum(rank['first'][s] for s in supports) / rank['replicates']:.0%}" if rank["replicates"]
                     else "not measured")
            lines.append(f"| {work} | {claim} | {', '.join(f'`{s}`' for s in supports)} | {share} |")
        lines += ["", "For Thomas and Durian, `exp_R2` is the 2-D form of their law, which is our reading "
                      "([literature.md](literature.md))."]
        lines += ["", "![Fig. 4 over every R, with the frozen bands](fig4_beyond.png)", ""]
        fig["fitted"] = {k: v.to_dict() for k, v in fitted.items()}
    return "\n".join(lines).rstrip("\n") + "\n", fig


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default="data")
    ap.add_argument("--predictions", default="docs/predictions.json")
    ap.add_argument("--out", help="write the page here (docs/beyond.md); else print it")
    ap.add_argument("--figure", help="write Fig. 4 with the frozen bands here (docs/fig4_beyond.png)")
    args = ap.parse_args(argv)
    try:
        pred = json.loads(Path(args.predictions).read_text(encoding="utf-8"))
        page, fig = build(Path(args.data), pred)
        if args.figure:
            F.beyond_figure(fig["stats"], fig["pred"], fig["fitted"], args.figure)
        if args.out:
            write_text_atomic(args.out, page)
        else:
            print(page, end="")
    except (VerdictError, LedgerError, OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
