"""Predictions of ⟨s⟩ past the paper's range, frozen before the data that test them.

Each of the four models of `models` is fitted by maximum likelihood to the non-null avalanches of one
data set over the paper's range (R ≤ R_FIT_MAX), and its mean avalanche size ⟨s⟩ [disks] is
extrapolated to the hole sizes R_AT [d_ave].  The bands are percentiles of the extrapolation over a
block bootstrap of those avalanches (`models.block_resample`: whole runs, or blocks of consecutive
avalanches of one run), each replicate refitted from the full fit's θ.  They are the models' own
uncertainty: a measured mean is compared with them through its own error added in quadrature in ln ⟨s⟩
(`deviation`).

`python -m postproc.stats.predictions data/<dataset> --out docs/predictions.json` writes the file once; it
refuses to overwrite a file that exists (tests/test_predictions.py refuses a change to the committed
one once data at R_AT exist).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from postproc.base import paper
from postproc.stats import models
from postproc.storage import ledger

R_FIT_MAX = paper.R_MAX         # the paper's largest hole [d_ave]: the fits use R ≤ this
R_AT = (4.75, 5.0, 5.25)        # the predicted hole sizes [d_ave]
LEVELS = (0.68, 0.95)           # the bands' coverage
N_BOOT = 1000                   # bootstrap replicates
SEED = 20261223                 # the bootstrap's random stream


class PredictionError(ValueError):
    """Predictions that cannot be made, or a frozen file that must not be written."""


def predict(table, R_at=R_AT, n_boot: int = N_BOOT, seed: int = SEED, levels=LEVELS) -> dict:
    """model -> {fit: its MLE parameters, R text -> {mean, ln_sd, bands}} from an avalanche table
    (columns R, seed, index, size; nulls have size 0) of the fitted range alone."""
    nz = table[table["size"] > 0]
    fits = {m: models.fit_mle(m, nz["R"], nz["size"]) for m in models.MODELS}
    rng = np.random.default_rng(seed)
    draws = {m: [] for m in models.MODELS}
    failed = {m: 0 for m in models.MODELS}
    for _ in range(n_boot):
        rep = models.block_resample(table, rng)
        rnz = rep[rep["size"] > 0]
        for m, f in fits.items():
            try:
                th = models.fit_mle(m, rnz["R"], rnz["size"], theta0=f.extra["theta"], polish=False).extra["theta"]
            except models.FIT_ERRORS:
                failed[m] += 1
                continue
            draws[m].append(models.log_mu(m, np.asarray(R_at, dtype=float), th))
    out = {}
    for m, f in fits.items():
        ln = np.array(draws[m])
        if len(ln) < 2:
            raise PredictionError(f"{m}: {len(ln)} of {n_boot} bootstrap replicates could be refitted")
        central = models.log_mu(m, np.asarray(R_at, dtype=float), f.extra["theta"])
        at = {}
        for j, R in enumerate(R_at):
            col = ln[:, j]
            bands = {}
            for lev in levels:
                lo, hi = np.percentile(col, [50 * (1 - lev), 50 * (1 + lev)])
                bands[f"{round(100 * lev)}"] = [float(math.exp(lo)), float(math.exp(hi))]
            at[f"{R:.2f}"] = {"mean": float(math.exp(central[j])), "ln_sd": float(np.std(col, ddof=1)),
                              "bands": bands}
        out[m] = {"params": f.params, "errors": f.errors, "aic": f.aic, "n": f.n,
                  "replicates": int(len(ln)), "failed_replicates": failed[m], "at": at}
    return out


def deviation(pred: dict, mean: float, sem: float) -> float:
    """(ln measured − ln predicted) / σ of a measured ⟨s⟩ [disks] with its standard error against one
    model's prediction at one R: σ² = (sem/mean)² + the squared half-width, in ln ⟨s⟩, of the 68 % band
    on the measurement's side (the bands are skewed)."""
    if not (mean > 0 and sem >= 0):
        raise PredictionError(f"a measured mean {mean!r} ± {sem!r} cannot be set against a prediction")
    lo, hi = pred["bands"]["68"]
    half = math.log(hi / pred["mean"]) if mean > pred["mean"] else math.log(pred["mean"] / lo)
    sigma = math.hypot(max(half, 0.0), sem / mean)
    return (math.log(mean) - math.log(pred["mean"])) / sigma if sigma > 0 else math.copysign(math.inf, mean - pred["mean"])


def _git_head(cwd: Path) -> str:
    """The commit of the work tree, '-dirty' appended when its tracked files differ from it."""
    try:
        return subprocess.run(["git", "describe", "--always", "--abbrev=40", "--dirty"], cwd=cwd,
                              capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def fitted_range(table, where: str = "the table"):
    """The avalanches of R ≤ R_FIT_MAX; refused if any lie beyond it (their predictions would come late)."""
    inside = table[paper.in_range(table["R"])]
    beyond = sorted({float(r) for r in table["R"]} - {float(r) for r in inside["R"]})
    if beyond:
        raise PredictionError(f"{where} already holds avalanches at R = {', '.join(f'{r:.2f}' for r in beyond)}: "
                              "a prediction made now would not be made before its data")
    return inside


def build(folder: Path, n_boot: int = N_BOOT) -> dict:
    """The predictions record of one data set folder: its fits over R ≤ R_FIT_MAX and their provenance."""
    folder = Path(folder)
    table, records = ledger.load([folder])
    inside = fitted_range(table, where=str(folder))
    rec = ledger.dataset_record(folder)
    counts = inside.groupby("R").size()
    return {"dataset": rec["dataset"], "physics_hash": rec["physics_hash"],
            "dataset_digest": ledger.dataset_digest(folder), "commit": _git_head(folder),
            "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "fit_range": [float(inside["R"].min()), float(inside["R"].max())],
            "avalanches": {f"{r:.2f}": int(n) for r, n in counts.items()},
            "runs": len({(float(r["R"]), r["seed"]) for r in records}),
            "bootstrap": {"replicates": n_boot, "seed": SEED, "unit": "runs, or blocks of "
                          f"{models.BLOCK} consecutive avalanches of one run when an R has fewer than "
                          f"{models.MIN_RUNS} runs"},
            "R": [f"{R:.2f}" for R in R_AT], "models": predict(inside, n_boot=n_boot)}


def _git(root: Path, *args) -> subprocess.CompletedProcess:
    return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True)


def frozen_problems(root: Path, path: str = "docs/predictions.json", data: str = "data") -> list[str]:
    """Why the predictions file at `path` (relative to the git work tree `root`) is not frozen before its
    data: empty when no data set of its physics holds avalanches at its R, or when the file is byte for
    byte what it was in the commit before the first one that added such avalanches (HEAD, while they are
    uncommitted).  Only its physics' data sets (by physics_hash) count."""
    root = Path(root)
    try:
        text = (root / path).read_text()
        pred = json.loads(text)
    except (OSError, json.JSONDecodeError) as exc:
        return [f"{path}: cannot be read ({exc})"]
    try:
        folders = ledger.datasets_of_physics(root / data, pred["physics_hash"])
    except ledger.LedgerError as exc:
        return [str(exc)]
    beyond = [f / f"R{R}" for f in folders for R in pred["R"] if (f / f"R{R}").is_dir()]
    if not beyond:
        return []
    rel = [str(b.relative_to(root)) for b in beyond]
    log = _git(root, "log", "--format=%H", "--diff-filter=A", "--reverse", "--", *rel)
    if log.returncode:
        return [f"git log failed in {root}: {log.stderr.strip()}"]
    first = log.stdout.split()
    where, before = (f"{first[0][:12]}^", f"the commit before {first[0][:12]}, which first added {', '.join(rel)}") \
        if first else ("HEAD", "HEAD (the avalanches at its R are not committed yet)")
    old = _git(root, "show", f"{where}:{path}")
    if old.returncode:
        return [f"{path} did not exist in {before}: the predictions were not frozen before their data"]
    if old.stdout != text:
        return [f"{path} differs from {before}: frozen predictions are never changed once data at their R exist"]
    return []


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m postproc.stats.predictions", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dataset", help="the data set folder, e.g. data/published")
    ap.add_argument("--out", required=True, help="the file to write (refused if it exists)")
    ap.add_argument("--boot", type=int, default=N_BOOT, help=f"bootstrap replicates (default {N_BOOT})")
    args = ap.parse_args(argv)
    out = Path(args.out)
    try:
        if out.exists():
            raise PredictionError(f"{out} exists: frozen predictions are never overwritten")
        res = build(Path(args.dataset), n_boot=args.boot)
    except (PredictionError, ledger.LedgerError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out.write_text(json.dumps(res, indent=1, sort_keys=True) + "\n")
    for m, p in res["models"].items():
        print(m, {R: f"{v['mean']:.0f} [{v['bands']['68'][0]:.0f}, {v['bands']['68'][1]:.0f}]" for R, v in p["at"].items()})
    return 0


if __name__ == "__main__":
    sys.exit(main())
