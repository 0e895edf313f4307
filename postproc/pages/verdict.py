"""Past the paper's range: the measured ⟨s⟩ against the frozen predictions, and the models refitted.

    python -m postproc.pages.verdict [--data data] [--predictions docs/predictions.json] [--out docs/beyond.md]
                               [--figure docs/fig4_beyond.png] [--summary docs/beyond.json]

The data are every data set of the predictions' physics (by physics hash), pooled.  The page gives:
- per predicted R, the measured ⟨s⟩ of the non-null avalanches (error: the larger of the i.i.d. and the
  block-bootstrap one) and its deviation from each model's frozen prediction (predictions.deviation);
- the four models fitted by maximum likelihood over every R, ranked by AIC, and the block-bootstrap
  probability that another model ranks first (`ranking_wrong`);
- the power law's one-sided 95 % lower bound on R_c from its profile likelihood (`rc_lower_bound`);
- Fig. 4 over every R, with the frozen 68 % and 95 % bands;
- what re-injection conserved through the avalanches at the predicted R (`conservation_table`);
- with --summary, the README's few numbers of it (`summary`), which `brief` words.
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

from postproc.base.formatting import and_list, md, pm, sigma
from postproc.pages import figures as F
from postproc.stats import models
from postproc.stats.compare import block_mean_error
from postproc.stats.predictions import deviation
from postproc.stats.statistics import per_R
from postproc.storage.ledger import LedgerError, datasets_of_physics, load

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


RULED_OUT = 10.0   # ΔAIC beyond which a model is ruled out against the first
NOT_APART = 2.0    # ΔAIC within which a model is not told apart from the first


def _rc_bound_text(bound: dict, top: float) -> str:
    return f"none above R = {top:g}" if bound["at_top"] else f"{bound['bound']:.2f}"


def bound_text(s: dict, how: str) -> str:
    """The power law's lower bound on R_c of the verdict's `summary`, in a sentence; `how` says how it
    was taken."""
    fit = f"If ⟨s⟩ diverges as a power law, its fit over R = {s['low']:.2f}–{s['top']:.2f}"
    if s["rc_at_top"]:
        return f"{fit} does not bound R_c above R = {s['top']:.2f} ({how})."
    return f"{fit} puts R_c ≥ {s['rc_bound']} ({how})."


def answer(s: dict) -> list[str]:
    """The page's answer in short sentences, from the verdict's `summary`: whether ⟨s⟩ diverges and the
    power law's lower bound on R_c first, then each measured R against the frozen predictions (nearest
    first), then the ranking of the models over the R fitted."""
    out = []
    if s["aic"]:
        out.append(divergence_text(s["aic"]))
    if s["rc_bound"] is not None:
        out.append(bound_text(s, "one-sided 95 %, profile likelihood"))
    for R, m in s["at"].items():
        runs = f"{m['runs']} run{'s' if m['runs'] != 1 else ''}"
        z = m["sigmas"]
        if z is None:
            out.append(f"At R = {R}, {m['n']} avalanches in {runs} are too few for a σ "
                       f"({MIN_NONNULL} non-null from {MIN_RUNS_SIGMA} runs are needed).")
            continue
        near = nearest_first(z)
        out.append(f"At R = {R}, {m['n']} avalanches in {runs} give ⟨s⟩ = {pm(m['mean'], m['sem'], None)}, "
                   f"{sigma(z[near[0]])} from `{near[0]}`'s frozen prediction; "
                   + and_list([f"`{k}`'s is {sigma(z[k])}" for k in near[1:]]) + ".")
    if not s["aic"]:
        return out
    aic = s["aic"]
    order = sorted(aic, key=aic.get)
    d = {k: aic[k] - aic[order[0]] for k in order}
    out.append(f"Over R = {s['low']:.2f}–{s['top']:.2f}, by maximum likelihood, `{order[0]}` ranks first by AIC, and "
               + and_list([f"`{k}` is {d[k]:+.1f}" for k in order[1:]]) + ".")
    out_of = [f"`{k}`" for k in order if d[k] > RULED_OUT]
    close = [f"`{k}`" for k in order[1:] if d[k] < NOT_APART]
    if out_of:
        out.append(f"A ΔAIC over {RULED_OUT:g} rules out {and_list(out_of)}.")
    if close:
        out.append(f"A ΔAIC under {NOT_APART:g} does not tell {and_list(close)} apart from `{order[0]}`.")
    return out


def nearest_first(z: dict) -> list[str]:
    """The models of a measured R's deviations, the nearest prediction first."""
    return sorted(z, key=lambda k: abs(z[k]))


def divergence_text(aic: dict) -> str:
    """Whether the data decide between the best model with a finite R_c (a parameter R_c in SHOWN) and the
    best without one, by the ΔAIC between them (aic: model -> its AIC)."""
    finite = min((k for k in aic if "R_c" in SHOWN[k]), key=aic.get)
    none = min((k for k in aic if "R_c" not in SHOWN[k]), key=aic.get)
    d = aic[finite] - aic[none]
    if abs(d) < NOT_APART:
        return (f"The data do not decide whether ⟨s⟩ diverges at a finite R_c: `{finite}` and `{none}` differ "
                f"by {abs(d):.1f} in AIC.")
    lead, other = (finite, none) if d < 0 else (none, finite)
    says = "a finite R_c" if d < 0 else "no finite R_c"
    return (f"The data favour {says}: `{lead}` leads `{other}` by {abs(d):.1f} in AIC"
            + ("." if abs(d) > RULED_OUT else f", short of the {RULED_OUT:g} that would decide it."))


def summary(pred: dict, meas: dict, fitted: dict, bound: dict | None, low: float, top: float,
            datasets: list[str]) -> dict:
    """What the README says of the verdict, as plain data (docs/beyond.json): per measured R its count,
    ⟨s⟩ and, where there are enough avalanches, its deviation in σ from each model's frozen prediction
    (fitted over the predictions' `fit_range`); each model's AIC over every R from `low` to `top`; the power
    law's lower bound on R_c (None without a fit); the data sets."""
    at = {}
    for R, m in meas.items():
        z = ({k: deviation(pred["models"][k]["at"][R], m["mean"], m["sem"]) for k in models.MODELS}
             if m["enough"] else None)
        at[R] = {"n": m["n"], "runs": m["runs"], "mean": m["mean"], "sem": m["sem"], "sigmas": z}
    return {"physics_hash": pred["physics_hash"], "datasets": datasets, "fit_range": list(pred["fit_range"]),
            "fit_avalanches": sum(pred["avalanches"].values()), "low": low, "top": top, "at": at,
            "aic": {k: f.aic for k, f in fitted.items()},
            "rc_bound": None if bound is None else _rc_bound_text(bound, top),
            "rc_at_top": bound is not None and bool(bound["at_top"])}


def brief(s: dict, link: str) -> list[str]:
    """The README's lines on the verdict from its `summary` (link: the verdict page, relative to the
    README): the models, whether ⟨s⟩ diverges and the bound on R_c, then a table with a column per
    measured R: ⟨s⟩, and each model's deviation from its frozen prediction."""
    lo, hi = s["fit_range"]
    names = and_list([f"`{d}`" for d in s["datasets"]])
    out = [f"**Past R = 4.5**, where the paper has no data, each model was fitted to the {s['fit_avalanches']} "
           f"avalanches of {names}'s physics at R = {lo:.2f}–{hi:.2f}, and its ⟨s⟩ frozen before the runs "
           f"([{link.rsplit('/', 1)[-1]}]({link})). Each σ below is ln(measured / predicted) over the relative "
           "errors of both in quadrature: ours, and the half of the 68 % band on our side. The models are "
           + and_list([f"`{k}` {models.FORMULAS[k]}" for k in models.MODELS]) + ".", ""]
    said = []
    if s["aic"]:
        said.append(divergence_text(s["aic"]))
    if s["rc_bound"] is not None:
        said.append(bound_text(s, "one-sided 95 %"))
    if not said and not s["at"]:
        return out[:1]
    if said:
        out.append(" ".join(said))
    at = s["at"]
    if not at:
        return out
    rows = [["measured ⟨s⟩ (avalanches)", *(f"{pm(m['mean'], m['sem'], None)} ({m['n']})" for m in at.values())]]
    rows += [[f"`{k}`", *(f"{sigma(m['sigmas'][k])}" if m["sigmas"] else "too few" for m in at.values())]
             for k in models.MODELS]
    return out + ([""] if said else []) + md(["", *(f"R = {R}" for R in at)], rows)


def predictions_table(pred: dict, meas: dict) -> list[str]:
    """The frozen predictions against the measurements (the verdict's `summary`'s `at`): a column per
    predicted R, a row per model."""
    Rs = list(pred["R"])
    rows = [["avalanches", *(str(meas[R]["n"]) if R in meas else "0" for R in Rs)],
            ["runs", *(str(meas[R]["runs"]) if R in meas else "0" for R in Rs)],
            ["measured ⟨s⟩", *(pm(meas[R]["mean"], meas[R]["sem"], None) if R in meas else "not measured" for R in Rs)]]
    for model in models.MODELS:
        cells = []
        for R in Rs:
            p, m = pred["models"][model]["at"][R], meas.get(R)
            lo, hi = p["bands"]["68"]
            dev = (f"<br>({sigma(m['sigmas'][model])})" if m and m["sigmas"] else
                   "<br>(too few for a σ)" if m else "")
            cells.append(f"{p['mean']:.0f} ({lo:.0f}–{hi:.0f}){dev}")
        rows.append([f"`{model}`", *cells])
    return md(["", *(f"R = {R}" for R in Rs)], rows)


def conservation_table(records: list[dict], Rs) -> list[str]:
    """What re-injection conserved at each predicted R, over the runs whose records measured it
    (postproc.storage.ledger.run_conservation): the disks of every jam, the largest avalanche, the change of
    its flow between its halves, the fill height's largest spread and the problems named.  A column per R."""
    cols = {}
    for R in Rs:
        at = [r for r in records if abs(float(r["R"]) - float(R)) < 1e-6]
        if not at:
            continue
        done = [r["conservation"] for r in at if "conservation" in r]
        flows = [c["longest_flow"] for c in done if c["longest_flow"]]
        big = max(flows, key=lambda f: f["exits"]) if flows else None
        disks = sorted({d for c in done for d in c["disks"]})
        cols[R] = [str(len(at)), str(len(done)), str(sum(c["jams"] for c in done)),
                   " or ".join(map(str, disks)) if disks else "not measured",
                   str(big["exits"]) if big else "not measured",
                   f"{sigma(big['sigmas'])}" if big else "not measured",
                   f"{max(c['fill_height_spread_d'] for c in done):.2f}" if done else "not measured",
                   str(sum(len(c["problems"]) for c in done))]
    if not cols:
        return []
    names = ["runs", "runs measured", "jams", "disks in each jam", "largest avalanche (exits)",
             "its flow, second half against first", "fill height's largest spread (d_ave)", "problems"]
    rows = [[name, *(cols[R][i] for R in cols)] for i, name in enumerate(names)]
    return ["## The silo through the largest avalanches", "",
            "Re-injection must keep every disk and the fill height through avalanches many times the silo's "
            "content, with a steady flow. `runs measured` counts the records that hold this measurement.", "",
            *md(["", *(f"R = {R}" for R in cols)], rows), ""]


def _param(fk, n: str) -> str:
    e = fk.errors.get(n)
    return f"{n} = {pm(fk.params[n], e, None)}" if e and math.isfinite(e) else f"{n} = {fk.params[n]:.3g}"


def build(data: Path, pred: dict) -> tuple[str, dict]:
    """(the page, the figure's inputs) from the ledger and the frozen predictions."""
    folders = datasets_of_physics(data, pred["physics_hash"])
    if not folders:
        raise VerdictError(f"no data set under {data} has the predictions' physics {pred['physics_hash'][:12]}")
    table, records = load(folders)
    names = ", ".join(f"`{p.name}`" for p in folders)
    st = per_R(table)
    meas = measured(table, st, pred["R"])
    fitted = fits(table) if meas else {}
    top = float(table["R"].max())
    bound = rc_lower_bound(table, fitted["power_law"]) if meas else None
    lines = ["# Past the paper's range: does ⟨s⟩ diverge at a finite R_c?", "",
             f"Generated by `snakemake --cores 2 docs` from {names} and the predictions frozen in "
             f"[predictions.json](predictions.json) (commit {pred['commit'][:12]}, data set digest "
             f"{pred['dataset_digest']}). Do not edit.", ""]
    s = summary(pred, meas, fitted, bound, float(table["R"].min()), top, [p.name for p in folders])
    if meas:
        lines += ["## The answer", "", " ".join(answer(s)), ""]
    else:
        lines += ["No avalanches at the predicted R yet. The frozen predictions:", ""]
    lines += ["## The measured ⟨s⟩ against the frozen predictions", "",
              "Each model's cell: its prediction with its 68 % band, and the measurement's deviation from it in σ. "
              "The σ combines the measurement's error with the band's half on the measurement's side.",
              f"A deviation needs {MIN_NONNULL} non-null avalanches from {MIN_RUNS_SIGMA} runs or more.", "",
              *predictions_table(pred, s["at"]), "", "The 95 % bands are in predictions.json.", ""]
    fig = {"stats": st, "pred": pred, "fitted": {}, "summary": s}
    if meas:
        rank = ranking_wrong(table, fitted)
        order = sorted(fitted, key=lambda k: fitted[k].aic)
        wrong = (f"a model other than `{order[0]}` ranks first in {rank['p_wrong']:.0%} of them" if rank["replicates"]
                 else "no replicate could refit all four models")
        rows = []
        for k in order:
            fk, shown = fitted[k], SHOWN[k]
            rows.append([f"`{k}`, {models.FORMULAS[k]}", f"{fk.aic - fitted[order[0]].aic:.1f}", str(rank["first"][k]),
                         *(_param(fk, n) for n in shown), *("–" for _ in range(2 - len(shown)))])
        boot = (f"{np.percentile(rank['rc_draws'], 5):.2f}" if len(rank["rc_draws"]) >= 20 else "not measured")
        lines += [f"## The four models over R = {table['R'].min():.2f}–{top:.2f}", "",
                  f"Maximum likelihood of {int((table['size'] > 0).sum())} non-null avalanches. "
                  f"In {rank['replicates']} block-bootstrap replicates, {wrong}.", "",
                  *md(["model", "ΔAIC", "first in replicates", "parameter", "parameter"], rows), "",
                  "| lower bound on the power law's R_c (one-sided 95 %) | value | what it assumes |",
                  "|---|---|---|",
                  f"| profile likelihood | {_rc_bound_text(bound, top)} | every avalanche independent of the others |",
                  f"| block bootstrap, 5th percentile of R_c | {boot} | blocks of {models.BLOCK} consecutive "
                  "avalanches (or whole runs) independent |", ""]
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
    lines += conservation_table(records, pred["R"])
    return "\n".join(lines).rstrip("\n") + "\n", fig


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default="data")
    ap.add_argument("--predictions", default="docs/predictions.json")
    ap.add_argument("--out", help="write the page here (docs/beyond.md); else print it")
    ap.add_argument("--figure", help="write Fig. 4 with the frozen bands here (docs/fig4_beyond.png)")
    ap.add_argument("--summary", help="write what the README says of the verdict here (docs/beyond.json)")
    args = ap.parse_args(argv)
    try:
        pred = json.loads(Path(args.predictions).read_text(encoding="utf-8"))
        page, fig = build(Path(args.data), pred)
        if args.figure:
            F.beyond_figure(fig["stats"], fig["pred"], fig["fitted"], args.figure)
        if args.summary:
            write_text_atomic(args.summary, json.dumps(fig["summary"], indent=1, ensure_ascii=False) + "\n")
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
