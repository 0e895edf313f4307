"""What each modelling choice does to the avalanches: every variant data set against its base, at one R.

    python -m postproc.stats.variants --base data/fast --R 3.6 data/fast_N1000 data/fast_N3000 ... \
        [--json] [--figure docs/variants.png]

For each variant ledger folder (issue 11: one knob changed from the base preset), with the counts:
- ⟨s⟩ (non-null) ± s.e., and its ratio to the base's with the larger of the independent and the
  block-bootstrap errors (postproc.stats.compare), in σ from 1;
- the null-avalanche probability with the larger of its binomial and block-bootstrap errors, its
  difference from the base's in σ, and Fisher's exact test (avalanches taken as independent);
- the size distributions against the base's: Anderson–Darling k-sample p (ties handled);
- the rate with tap and quiet time (beverloo.rate_with_tap_and_quiet): non-null disks per second of
  avalanche, from the tap to the jam, so it includes the tap and the jam test's fixed quiet time
  c t_0, the same for every variant; its error from a bootstrap over runs (none with one run);
- the packing fraction near the opening in the jammed configurations (postproc.frames.packing: a half disk
  of radius d_h on the opening), from the runs' records (n/a for records older than it);
- the cost: core-seconds per avalanche in the ledger's provenance.
A variant without runs at R is listed as missing.  `beyond_2sigma` flags |ratio − 1| > 2 σ.
The figure shows the ratios with their error bars and a line at 1.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from runfiles.figure import save_figure

from postproc.base.formatting import emit, refuses
from postproc.stats.beverloo import rate_with_tap_and_quiet
from postproc.stats.compare import compare
from postproc.stats.nulls import null_probability_at
from postproc.stats.statistics import per_R
from postproc.storage.ledger import LedgerError, has_runs, load


def _at(table, records, R: float):
    sub = table[np.isclose(table["R"], R)]
    recs = [r for r in records if math.isclose(r["R"], R)]
    return sub, recs


def packing(recs) -> tuple[float, float]:
    """φ near the opening over the runs whose records hold it (postproc.frames.packing): the jam-weighted
    mean and its standard error; NaN when none does (records written before it was measured)."""
    have = [r["orifice_packing"] for r in recs if r.get("orifice_packing", {}).get("jams", 0) > 1]
    if not have:
        return float("nan"), float("nan")
    n = np.array([h["jams"] for h in have], dtype=float)
    m, se = np.array([h["mean"] for h in have]), np.array([h["sem"] for h in have])
    return float(np.sum(n * m) / n.sum()), float(math.sqrt(np.sum((n * se) ** 2)) / n.sum())


def describe(name: str, table, records, R: float) -> dict | None:
    """What one data set alone gives at R (None without avalanches there)."""
    sub, recs = _at(table, records, R)
    if sub.empty:
        return None
    stats = per_R(sub).iloc[0]
    n = int(stats["n"])
    rate, rate_err = rate_with_tap_and_quiet(sub)
    phi, phi_err = packing(recs)
    null = null_probability_at(sub)
    return {"variant": name, "R": R, "missing": False, "avalanches": n, "runs": int(stats["n_runs"]),
            "mean": float(stats["mean"]), "sem": float(stats["sem"]),
            "nulls": null["nulls"], "null": null["p"], "null_err": null["err"],
            "rate_with_tap_and_quiet": rate, "rate_with_tap_and_quiet_err": rate_err, "orifice_packing": phi, "orifice_packing_err": phi_err,
            "core_s_per_avalanche": sum(r["core_seconds"] for r in recs) / sum(r["avalanches"] for r in recs)}


def row(name: str, table, records, base_table, R: float) -> dict:
    """A variant against its base (postproc.stats.compare)."""
    out = describe(name, table, records, R)
    if out is None:
        return {"variant": name, "R": R, "missing": True}
    res = compare(table, base_table, R)
    out.update(null_err=res["null_a"]["err"], null_sigmas=res["null_diff_sigmas"],
               ratio=res["ratio"], ratio_err=res["ratio_err"], ratio_sigmas=res["ratio_sigmas"],
               beyond_2sigma=bool(abs(res["ratio_sigmas"]) > 2), null_fisher_p=res["null_fisher_p"],
               anderson_darling_p=res["anderson_darling_p"],
               detectable_ratio_change_80pct=res["detectable_ratio_change_80pct"])
    return out


def base_row(name: str, table, records, R: float) -> dict:
    out = describe(f"{name} (base)", table, records, R)
    if out is None:
        raise LedgerError(f"the base {name} has no avalanches at R = {R:.2f}")
    nan = float("nan")
    out.update(null_sigmas=0.0, ratio=1.0, ratio_err=0.0, ratio_sigmas=0.0, beyond_2sigma=False, null_fisher_p=nan,
               anderson_darling_p=nan, detectable_ratio_change_80pct=nan)
    return out


def markdown(rows: list[dict]) -> str:
    out = ["| data set | avalanches (runs) | ⟨s⟩ ± s.e. | ratio to base | σ | null prob. | σ | Fisher p | AD p | "
           "rate with tap and quiet time [disks/s] | φ near the opening | core-s per avalanche |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["missing"]:
            out.append(f"| {r['variant']} | none yet | | | | | | | | | | |")
            continue
        f = lambda v, d=3: "" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{d}f}"  # noqa: E731
        pv = lambda v: "" if math.isnan(v) else f"{v:.2g}"  # noqa: E731
        out.append(f"| {r['variant']} | {r['avalanches']} ({r['runs']}) | {r['mean']:.1f} ± {r['sem']:.1f} | "
                   f"{r['ratio']:.3f} ± {r['ratio_err']:.3f} | {r['ratio_sigmas']:+.1f}{' **' if r['beyond_2sigma'] else ''} | "
                   f"{r['null']:.3f} ± {r['null_err']:.3f} | {r['null_sigmas']:+.1f} | {pv(r['null_fisher_p'])} | {pv(r['anderson_darling_p'])} | "
                   f"{r['rate_with_tap_and_quiet']:.1f}{'' if math.isnan(r['rate_with_tap_and_quiet_err']) else ' ± ' + f(r['rate_with_tap_and_quiet_err'], 1)} | "
                   f"{f(r['orifice_packing'])}{' ± ' + f(r['orifice_packing_err']) if not math.isnan(r['orifice_packing']) else 'n/a'} | "
                   f"{r['core_s_per_avalanche']:.1f} |")
    return "\n".join(out)


def figure(rows: list[dict], path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    have = [r for r in rows if not r["missing"] and not r["variant"].endswith("(base)")]
    fig, ax = plt.subplots(figsize=(7, 0.45 * max(len(have), 2) + 1.5))
    y = np.arange(len(have))[::-1]
    for beyond, colour, label in ((False, "C0", "within 2σ of 1"), (True, "C3", "beyond 2σ")):
        sel = [i for i, r in enumerate(have) if bool(r["beyond_2sigma"]) == beyond]
        if sel:
            ax.errorbar([have[i]["ratio"] for i in sel], y[sel], xerr=[have[i]["ratio_err"] for i in sel], fmt="o",
                        capsize=3, color=colour, label=label)
    ax.axvline(1.0, color="k", lw=1)
    ratios = [r["ratio"] for r in have]
    if ratios and max(ratios) / min(ratios) > 2.5:  # factors both ways read alike on a log axis
        from matplotlib.ticker import FormatStrFormatter, NullFormatter

        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xticks([t for t in (0.5, 0.7, 1, 1.5, 2, 3, 5, 7, 10) if min(ratios) / 1.3 <= t <= max(ratios) * 1.3])
    if have:
        ax.legend(fontsize=8, loc="best")
    ax.set_yticks(y, [f"{r['variant']} ({r['avalanches']})" for r in have])
    ax.set_xlabel(f"⟨s⟩ / ⟨s⟩ of the base at R = {have[0]['R']:.2f} (±1 s.e.)" if have else "⟨s⟩ ratio")
    ax.set_title("What sets ⟨s⟩: one modelling choice at a time")
    save_figure(fig, path)


def against_base_command(doc: str, variants_help: str, figure: str) -> argparse.ArgumentParser:
    """The parser of a command setting variant data sets against a base at one R (variants, scan)."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("variants", nargs="+", help=variants_help)
    ap.add_argument("--base", required=True, help="the base ledger folder (e.g. data/fast)")
    ap.add_argument("--R", type=float, required=True)
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    ap.add_argument("--figure", default=None, help=f"write {figure} here")
    return ap


@refuses(LedgerError)
def main(argv=None) -> int:
    args = against_base_command(__doc__, "variant ledger folders (data/<preset>)", "the ratio figure").parse_args(argv)
    bt, brec = load([args.base])
    rows = [base_row(Path(args.base).name, bt, brec, args.R)]
    for folder in args.variants:
        name = Path(folder).name
        if not has_runs(folder):
            rows.append({"variant": name, "R": args.R, "missing": True})
            continue
        t, rec = load([folder])
        rows.append(row(name, t, rec, bt, args.R))
    return emit(rows, args.json, markdown, figure, args.figure)


if __name__ == "__main__":
    sys.exit(main())
