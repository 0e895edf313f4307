"""Fits of the mean avalanche size ⟨s⟩(R), weighted by its standard errors.

    power law     ⟨s⟩ = s0 / (R_c - R)^γ
    exponential   ⟨s⟩ = s0 exp(R / R_0) = s0 10^(R / R_0_10),  R_0_10 = R_0 ln 10

The paper's exponential R_0 = 0.768 is in base 10 (its own power law grows ⟨s⟩ about 27x from
R = 3.4 to 4.5, and only 10^(1.1/0.768) = 27 agrees; e^(1.1/0.768) = 4.2 does not), so R_0_10 is
the number to set beside it.

Both are least-squares fits of ⟨s⟩ itself with σ = standard error of the mean: postproc.models'
`wls` fits (`scipy.optimize.curve_fit`, absolute_sigma=True), reported here in the paper's terms;
parameter errors are the square roots of the covariance diagonal; χ²/dof = Σ((⟨s⟩ − model)/σ)² / (n − p).

    python -m postproc.fit AVALANCHES.csv... [--json] [--out-json F] [--out-csv F]

prints the per-R statistics and both fits beside the paper's values, and the four models of
postproc.models (power law, exponential, exp_R2, essential) fitted both ways (weighted means, and
maximum likelihood of the avalanches) ranked by AIC; --json gains `models` and `ranking`.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy import stats as scipy_stats

from . import paper
from runfiles.atomic import write_text_atomic
from .formatting import fmt
from .models import N_PARAMS, fit_wls, names
from .models import compare as compare_models
from .statistics import TableError, per_R, read_tables, write_csv

PAPER = {
    "power_law": paper.POWER_LAW,
    "exponential": paper.EXPONENTIAL,
    "null_prob": {f"R={r:g}": p for r, p in paper.NULL_PROB},
}


class FitError(ValueError):
    pass


@dataclass
class FitResult:
    model: str
    params: dict
    errors: dict
    covariance: list
    n: int
    dof: int
    chi2: float
    chi2_dof: float
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)


def _clean(R, s, sigma):
    R, s, sigma = (np.asarray(a, dtype=float) for a in (R, s, sigma))
    ok = np.isfinite(R) & np.isfinite(s) & np.isfinite(sigma) & (sigma > 0) & (s > 0)
    return R[ok], s[ok], sigma[ok]


def _wls(model: str, R, s, sigma) -> FitResult:
    """postproc.models' weighted least squares of one model, as the paper's two fits report it."""
    R, s, sigma = _clean(R, s, sigma)
    k = N_PARAMS[model]
    if len(R) < k:
        raise FitError(f"the {model.replace('_', ' ')} has {k} parameters; {len(R)} usable values of R")
    try:
        f = fit_wls(model, R, s, sigma)
    except (RuntimeError, ValueError) as exc:
        raise FitError(f"the {model.replace('_', ' ')} does not fit: {exc}") from None
    dof = len(R) - k
    chi2 = f.extra["chi2"]
    keep = ("s0", "R_c", "gamma", "ln_s0") if model == "power_law" else ("s0", "R_0", "R_0_10")
    return FitResult(model=model, params={n: f.params[n] for n in keep}, errors={n: f.errors[n] for n in keep},
                     covariance=f.extra["covariance"], n=len(R), dof=dof, chi2=chi2,
                     chi2_dof=chi2 / dof if dof > 0 else float("nan"),
                     extra={"parametrisation": ", ".join(names(model)), "at_bound": f.at_bound})


def fit_power_law(R, s, sigma) -> FitResult:
    return _wls("power_law", R, s, sigma)


def fit_exponential(R, s, sigma) -> FitResult:
    return _wls("exponential", R, s, sigma)


def power_law_curve(fit: FitResult, R):
    p = fit.params
    return p["s0"] / (p["R_c"] - np.asarray(R)) ** p["gamma"]


def exponential_curve(fit: FitResult, R):
    p = fit.params
    return p["s0"] * np.exp(np.asarray(R) / p["R_0"])


def paper_shape(R, mean, sem) -> dict:
    """The paper's power law with its R_c and γ held and only s0 fitted to our means (weighted least
    squares, which is linear in s0): s0 ± error, χ² and χ²/dof (n − 1 degrees of freedom), and the
    p-value of that χ².  It asks whether our ⟨s⟩(R) has the paper's shape, whatever its scale."""
    R, mean, sem = (np.asarray(v, dtype=float) for v in (R, mean, sem))
    ok = np.isfinite(mean) & np.isfinite(sem) & (sem > 0)
    R, mean, sem = R[ok], mean[ok], sem[ok]
    if len(R) == 0:
        return {"error": "no R with a mean and a standard error"}
    pp = PAPER["power_law"]
    g = paper.power_law_shape(R)
    w = 1.0 / sem**2
    s0 = float(np.sum(w * mean * g) / np.sum(w * g * g))
    chi2 = float(np.sum(w * (mean - s0 * g) ** 2))
    dof = len(R) - 1
    return {"R_c": pp["R_c"], "gamma": pp["gamma"], "s0": s0, "s0_err": float(1.0 / np.sqrt(np.sum(w * g * g))),
            "chi2": chi2, "dof": dof, "chi2_dof": chi2 / dof if dof else float("nan"),
            "p_value": float(scipy_stats.chi2.sf(chi2, dof)) if dof else float("nan")}


def analyse(table, n_boot: int = 0, n_lr: int = 0) -> dict:
    """Per-R statistics and both fits as plain data (what --json prints); with n_boot and n_lr the
    block-bootstrap intervals and the probability that the preferred model is wrong (postproc.models)."""
    stats = per_R(table)
    out = {"per_R": json.loads(stats.to_json(orient="records")), "fits": {}, "paper": PAPER}
    for name, fn in (("power_law", fit_power_law), ("exponential", fit_exponential)):
        try:
            out["fits"][name] = fn(stats["R"], stats["mean"], stats["sem"]).to_dict()
        except (FitError, RuntimeError, ValueError, OverflowError) as exc:
            out["fits"][name] = {"model": name, "error": str(exc)}
    out["paper_shape"] = paper_shape(stats["R"], stats["mean"], stats["sem"])
    with np.errstate(all="ignore"):
        out.update(compare_models(table, stats, n_boot, n_lr))  # models, ranking, geometric_gof, small_s, p_wrong
    return out


def _fmt(v, e=None):
    return fmt(v, 4, e)


def text_summary(result: dict) -> str:
    lines = ["R      n    null   <s> ± sem"]
    for r in result["per_R"]:
        lines.append(f"{r['R']:<5.2f} {r['n']:>4d}  {r['null_prob']:.3f}  {_fmt(r['mean'], r['sem'])}")
    pl, ex = result["fits"]["power_law"], result["fits"]["exponential"]
    lines.append("")
    lines.append("fit            this run                               paper")
    if "error" in pl:
        lines.append(f"power law      {pl['error']}")
    else:
        pp = PAPER["power_law"]
        lines.append(f"power law R_c  {_fmt(pl['params']['R_c'], pl['errors']['R_c']):<38} {pp['R_c']} ± {pp['R_c_err']}")
        lines.append(f"          γ    {_fmt(pl['params']['gamma'], pl['errors']['gamma']):<38} {pp['gamma']} ± {pp['gamma_err']}")
        lines.append(f"      χ²/dof   {_fmt(pl['chi2_dof']):<38} {pp['chi2_dof']}")
        if pl["extra"].get("at_bound"):
            lines.append("               (at the bound of the search: the data do not constrain a divergence)")
    if "error" in ex:
        lines.append(f"exponential    {ex['error']}")
    else:
        pe = PAPER["exponential"]
        lines.append(f"exp. R0 base10 {_fmt(ex['params']['R_0_10'], ex['errors']['R_0_10']):<38} {pe['R_0_10']}")
        lines.append(f"   R0 natural  {_fmt(ex['params']['R_0'], ex['errors']['R_0']):<38} {pe['R_0']:.4g}")
        lines.append(f"      χ²/dof   {_fmt(ex['chi2_dof']):<38} {pe['chi2_dof']}")
    ps = result.get("paper_shape", {})
    if "s0" in ps and ps["dof"] > 0:
        lines.append(f"the paper's power law (R_c = {ps['R_c']:g}, γ = {ps['gamma']:g}) with s0 fitted: "
                     f"χ²/dof = {ps['chi2_dof']:.2f} ({ps['dof']} dof, p = {ps['p_value']:.3g})")
    if result.get("ranking"):
        lines += ["", "models by AIC (maximum likelihood of the avalanches, geometric sizes):"]
        for r in result["ranking"]:
            m = result["models"][r["model"]]
            par = ", ".join(f"{k} = {_fmt(v, m['errors'].get(k))}" for k, v in m["params"].items() if k not in ("ln_s0", "s0"))
            lines.append(f"  {r['model']:<12} ΔAIC {r['delta_aic']:7.2f}   {par}")
        pw = result.get("p_wrong")
        if pw:
            lines.append(f"  P(preferring {pw['best']} is wrong): " + ", ".join(
                f"vs {m} {v['p_wrong']:.3f}" for m, v in pw["against"].items()))
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("tables", nargs="+", help="avalanche CSVs (postproc.avalanches --out)")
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
