"""The command line of the fits of the mean avalanche size ⟨s⟩(R): postproc.stats.models' results, printed
beside the paper's.

    power law     ⟨s⟩ = s0 / (R_c - R)^γ
    exponential   ⟨s⟩ = s0 exp(R / R_0) = s0 10^(R / R_0_10),  R_0_10 = R_0 ln 10

The paper's exponential R_0 = 0.768 is in base 10 (its own power law grows ⟨s⟩ about 27x from
R = 3.4 to 4.5, and only 10^(1.1/0.768) = 27 agrees; e^(1.1/0.768) = 4.2 does not), so R_0_10 is
the number to set beside it.

The paper's two fits are the models' `wls` fits: least squares of ⟨s⟩ itself with σ = standard
error of the mean; parameter errors are the square roots of the covariance diagonal;
χ²/dof = Σ((⟨s⟩ − model)/σ)² / (n − p).

    python -m postproc.stats.fit AVALANCHES.csv... [--json] [--out-json F] [--out-csv F]
                           [--bootstrap N] [--lr-sims N]

prints the per-R statistics, the paper's two fits beside its values, its power law with only s0
fitted, and the four models of postproc.stats.models (power law, exponential, exp_R2, essential)
fitted both ways (weighted means, and maximum likelihood of the avalanches) ranked by AIC.
The JSON (--json, --out-json) has `per_R`, `paper`, `paper_shape`, `models` (per model its
`wls` and `mle` fits, and `bootstrap_intervals` with --bootstrap), `ranking`, `geometric_gof`,
`small_s`, and `p_wrong` with --lr-sims.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from postproc.base import paper
from postproc.base.avalanche_csv import TableError, read_tables, write_csv
from postproc.base.formatting import fmt
from postproc.stats import fittable
from postproc.stats.models import RANK_METHOD, compare, paper_shape
from postproc.stats.statistics import per_R
from runfiles.atomic import write_text_atomic

PAPER = {
    "power_law": paper.POWER_LAW,
    "exponential": paper.EXPONENTIAL,
    "null_prob": {f"R={r:g}": p for r, p in paper.NULL_PROB},
}


def analyse(table, n_boot: int = 0, n_lr: int = 0) -> dict:
    """Per-R statistics, the paper's values, its power law with s0 fitted, and every model fitted
    both ways (postproc.stats.models.compare) as plain data (what --json prints); with n_boot and n_lr the
    block-bootstrap intervals and the probability that the preferred model is wrong."""
    stats = per_R(table)
    out = {"per_R": json.loads(stats.to_json(orient="records")), "paper": PAPER,
           "paper_shape": paper_shape(stats["R"], stats["mean"], stats["sem"])}
    with np.errstate(all="ignore"):
        out.update(compare(table, stats, n_boot, n_lr))  # models, ranking, geometric_gof, small_s, p_wrong
    return out


def _fmt(v, e=None):
    return fmt(v, 4, e)


def per_R_lines(result: dict) -> list[str]:
    lines = ["R      n    null   <s> ± sem"]
    for r in result["per_R"]:
        lines.append(f"{r['R']:<5.2f} {r['n']:>4d}  {r['null_prob']:.3f}  {_fmt(r['mean'], r['sem'])}")
    return lines


def paper_shape_lines(ps: dict) -> list[str]:
    if "s0" not in ps or ps["dof"] <= 0:
        return []
    return [f"the paper's power law (R_c = {ps['R_c']:g}, γ = {ps['gamma']:g}) with s0 fitted: "
            f"χ²/dof = {ps['chi2_dof']:.2f} ({ps['dof']} dof, p = {ps['p_value']:.3g})"]


def ranking_lines(result: dict) -> list[str]:
    """The models by AIC with their RANK_METHOD parameters, and P(the preferred one is wrong)."""
    if not result.get("ranking"):
        return []
    lines = ["", "models by AIC (maximum likelihood of the avalanches, geometric sizes):"]
    for r in result["ranking"]:
        f = result["models"][r["model"]][RANK_METHOD]
        par = ", ".join(f"{k} = {_fmt(v, f['errors'].get(k))}" for k, v in f["params"].items() if k not in ("ln_s0", "s0"))
        lines.append(f"  {r['model']:<12} ΔAIC {r['delta_aic']:7.2f}   {par}")
    pw = result.get("p_wrong")
    if pw:
        lines.append(f"  P(preferring {pw['best']} is wrong): " + ", ".join(
            f"vs {m} {v['p_wrong']:.3f}" for m, v in pw["against"].items()))
    return lines


def text_summary(result: dict) -> str:
    models = result["models"]
    lines = per_R_lines(result)
    lines += ["", *fittable.text(fittable.rows(models, PAPER))]
    lines += paper_shape_lines(result.get("paper_shape", {}))
    lines += ranking_lines(result)
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("tables", nargs="+", help="avalanche CSVs (runfiles.avalanches --out)")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a text table")
    ap.add_argument("--out-json", help="also write the JSON here")
    ap.add_argument("--out-csv", help="also write the per-R statistics here")
    ap.add_argument("--bootstrap", type=int, default=0, metavar="N",
                    help="block-bootstrap replicates for the models' parameter intervals (0: none)")
    ap.add_argument("--lr-sims", type=int, default=0, metavar="N",
                    help="parametric-bootstrap simulations of the likelihood ratio per rival model (0: none)")
    args = ap.parse_args(argv)
    try:
        table = read_tables(args.tables)
    except TableError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    result = analyse(table, args.bootstrap, args.lr_sims)
    text = json.dumps(result, indent=2, allow_nan=True)
    if args.out_json:
        write_text_atomic(args.out_json, text + "\n")
    if args.out_csv:
        write_csv(per_R(table), args.out_csv)
    print(text if args.json else text_summary(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
