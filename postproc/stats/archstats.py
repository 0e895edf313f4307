"""What ends an avalanche and what restarts it, from the ledger's arch columns (postproc.frames.arches):

    python -m postproc.stats.archstats data/<dataset> [--json]

Per R, over the runs harvested with their arches: the number of disks in the blocking arch (its
distribution and mean ± s.e.), the largest angle, the fraction not convex, the span (cm), the aspect
ratio (the highest centre above the bottom over half the span; Garcimartín et al., PRE 82, 031306
(2010), find it close to 1 in their experiments, and the end disks' centres sitting d/2 above the
bottom raise ours by about d over the span), and the probability that the tap (or, for the local
protocol, the kick) after the jam fails, the next avalanche being null: on an arch that a flow has
just built (its own avalanche not null), its first tap, and on an arch that survived the tap before
(its avalanche null: the same arch, its angles nearly unchanged).  Then the first tap's failure
against the arch's largest angle and against its size, pooled over R, with binomial errors: the
null avalanches' mechanism (Lozano et al., PRL 109, 068001 (2012): the larger the largest angle,
the weaker the arch against vibration).  Each arch enters these once, by its first tap, so that an
arch that survives nine taps is not nine trials.  Older runs, without the columns, are counted and
left out.

Beside the experiments: their statements as quoted in EXPERIMENTS (only what a search of stored
public pages could read: qualitative statements from the abstracts; no experimental arch size,
span or angle distribution could be read, so none is printed), each set against our measure, the
trends over first taps as a Cochran-Armitage test (the largest angle's within each R, so that R's
own effect does not pass for the angle's).
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pandas as pd

from postproc.base.binomial import binomial, cell
from postproc.base.formatting import emit, ledgers_command, refuses
from postproc.storage.ledger import LedgerError, load_arches

ANGLE_BINS = (0.0, 180.0, 200.0, 220.0, 360.0)   # [deg]: convex, then defects of growing size
SIZE_BINS = (0, 5, 7, 9, 1000)                     # disks in the arch


def usable(table: pd.DataFrame) -> pd.DataFrame:
    """Avalanches whose ending arch was measured (arch_n not empty) and whose next tap is known."""
    t = table[table["arch_n"].notna() & table["tap_broke"].notna()].copy()
    t["arch_n"] = t["arch_n"].astype(int)
    t["tap_failed"] = ~t["tap_broke"].astype(bool)
    t["first_tap"] = t["size"] > 0  # the arch a flow built; after a null, the arch that survived the tap
    return t


def aspect(a: pd.DataFrame) -> dict:
    """The mean aspect ratio, arch_height / (arch_span / 2), of the arches that have both (tables harvested
    before arch_height have none), with its standard error and count."""
    h, sp = a["arch_height"].astype(float).to_numpy(), a["arch_span"].astype(float).to_numpy()
    keep = np.isfinite(h) & (sp > 0)
    x = h[keep] / (0.5 * sp[keep])
    return {"aspect": float(x.mean()) if len(x) else float("nan"),
            "aspect_err": float(x.std(ddof=1) / math.sqrt(len(x))) if len(x) > 1 else float("nan"),
            "aspect_n": int(len(x))}


def per_R(t: pd.DataFrame) -> list[dict]:
    rows = []
    for R, g in t.groupby("R", sort=True):
        a = g[g["arch_n"] > 0]
        n = a["arch_n"].to_numpy()
        ang = a["arch_max_angle"].dropna().astype(float).to_numpy()
        rows.append({"R": float(R), "avalanches": len(g), "without_arch": int((g["arch_n"] == 0).sum()),
                     "mean_n": float(n.mean()) if len(n) else float("nan"),
                     "mean_n_err": float(n.std(ddof=1) / math.sqrt(len(n))) if len(n) > 1 else float("nan"),
                     "n_counts": {int(k): int(v) for k, v in zip(*np.unique(n, return_counts=True))},
                     "mean_max_angle": float(ang.mean()) if len(ang) else float("nan"),
                     "not_convex": binomial(int((~a["arch_convex"].astype(bool)).sum()), len(a)),
                     "mean_span": float(a["arch_span"].astype(float).mean()) if len(a) else float("nan"),
                     **aspect(a),
                     "tap_failed": binomial(int(g["tap_failed"].sum()), len(g)),
                     "first_failed": binomial(int(g["tap_failed"][g["first_tap"]].sum()), int(g["first_tap"].sum())),
                     "repeat_failed": binomial(int(g["tap_failed"][~g["first_tap"]].sum()), int((~g["first_tap"]).sum()))})
    return rows


def against(t: pd.DataFrame, column: str, bins) -> list[dict]:
    """P(the first tap fails) in bins of one arch measure (pooled over R), over arches of 3 disks or more."""
    a = t[(t["arch_n"] >= 3) & t["first_tap"]]
    x = a[column].astype(float)
    out = []
    for lo, hi in zip(bins[:-1], bins[1:]):
        g = a[(x > lo) & (x <= hi)]
        out.append({"low": lo, "high": hi, **binomial(int(g["tap_failed"].sum()), len(g))})
    return out


def trend(y, x, strata=None) -> dict:
    """The Cochran-Armitage trend of a 0/1 outcome y in a score x, summed over strata: the slope of the
    linear probability, b = Σ T / Σ Sxx [per unit of x], with T = Σ (x - x̄) y and Sxx = Σ (x - x̄)² within
    each stratum; its error and z from the permutation variance p̄ (1 - p̄) Sxx n / (n - 1) per stratum
    (the score test of a logistic slope: z ~ N(0, 1) when y does not depend on x)."""
    y, x = np.asarray(y, float), np.asarray(x, float)
    strata = np.zeros(len(y)) if strata is None else np.asarray(strata)
    T = S = V = 0.0
    for s in np.unique(strata):
        k = strata == s
        n = int(k.sum())
        if n < 2:
            continue
        dx = x[k] - x[k].mean()
        pbar = y[k].mean()
        T += float(dx @ y[k])
        S += float(dx @ dx)
        V += pbar * (1.0 - pbar) * float(dx @ dx) * n / (n - 1)
    if S == 0 or V == 0:
        return {"slope": float("nan"), "err": float("nan"), "z": float("nan"), "n": len(y)}
    return {"slope": T / S, "err": math.sqrt(V) / S, "z": T / math.sqrt(V), "n": len(y)}


def analyse(table: pd.DataFrame, older_runs: int) -> dict:
    t = usable(table)
    first = t[t["first_tap"]]
    a = first[first["arch_n"] >= 3]
    return {"avalanches": len(t), "older_runs_left_out": older_runs, "per_R": per_R(t),
            "tap_failed_vs_max_angle": against(t, "arch_max_angle", ANGLE_BINS),
            "tap_failed_vs_size": against(t, "arch_n", SIZE_BINS),
            "trend_max_angle": trend(a["tap_failed"], a["arch_max_angle"].astype(float), a["R"]),
            "trend_R": trend(first["tap_failed"], first["R"].astype(float)) if first["R"].nunique() > 1 else None,
            "aspect_all": aspect(t[t["arch_n"] > 0])}


# The experiments' statements beside which ours are printed: only text a search of stored public pages
# could read (the abstracts), quoted.
EXPERIMENTS = {
    "aspect": ("Garcimartín, Zuriguel, Pugnaloni & Janda, PRE 82, 031306 (2010)",
               "arches tend to adopt an aspect ratio (the quotient between height and half the span) close to 1"),
    "max_angle": ("Lozano, Zuriguel & Garcimartín, PRE 91, 062203 (2015), after Lozano et al., PRL 109, 068001 (2012)",
                  "the larger the maximum angle is, the weaker the bridge"),
    "outlet": ("Garcimartín, Lozano, Lumay & Zuriguel, AIP Conf. Proc. 1542, 686 (2013)",
               "the larger the outlet size, the weaker the arches that clog it"),
}


def _trend_cell(tr: dict | None, per: float, unit: str) -> str:
    if tr is None:
        return "not measured: one R"
    if not math.isfinite(tr["slope"]):
        return "not measured: every first tap failed, none did, or the measure does not vary"
    return (f"P(the first tap fails) changes by {tr['slope'] * per:+.3f} ± {tr['err'] * per:.3f} per {per:g}{unit} "
            f"(z = {tr['z']:+.1f}, {tr['n']} arches)")


def experiments(res: dict) -> list[str]:
    """The experiments' statements and ours, as table rows."""
    asp = res["aspect_all"]
    ours_aspect = (f"{asp['aspect']:.2f} ± {asp['aspect_err']:.2f} ({asp['aspect_n']} arches; our end disks' centres "
                   f"sit d/2 above the bottom, which adds about d over the span)" if asp["aspect_n"] > 1 else "not measured")
    rows = [("aspect ratio", "aspect", ours_aspect),
            ("the largest angle", "max_angle", _trend_cell(res["trend_max_angle"], 10.0, "°") + ", within each R"),
            ("the outlet: the first tap against R", "outlet", _trend_cell(res["trend_R"], 1.0, " in R"))]
    out = ["| measure | the experiments (quoted) | ours |", "|---|---|---|"]
    for label, key, ours in rows:
        src, quote = EXPERIMENTS[key]
        out.append(f"| {label} | \"{quote}\" ({src}) | {ours} |")
    return out


def size_distribution(rows: list[dict]) -> list[str]:
    """The fraction of arches with each number of disks, one column per R (arches of one disk or more)."""
    sizes = sorted({k for r in rows for k in r["n_counts"]})
    out = ["| disks in the arch | " + " | ".join(f"R = {r['R']:.2f}" for r in rows) + " |",
           "|---|" + "---|" * len(rows)]
    totals = [sum(r["n_counts"].values()) for r in rows]
    for k in sizes:
        out.append(f"| {k} | " + " | ".join(f"{r['n_counts'].get(k, 0) / t:.3f}" if t else "–"
                                           for r, t in zip(rows, totals)) + " |")
    out.append("| arches | " + " | ".join(str(t) for t in totals) + " |")
    return out


EXPERIMENTS_INTRO = ("Beside the experiments: what their abstracts state (the only text of them a search of stored public "
                     "pages could read; their arch sizes, spans and angle distributions could not be read, so none is "
                     "set beside ours). A weaker arch is one a tap breaks more often, a negative change of P(the first "
                     "tap fails); errors binomial, each arch counted once, by its first tap.")


def markdown(res: dict, intro: bool = True) -> str:
    """The tables of one data set's arches; with `intro`, EXPERIMENTS_INTRO above the experiments' rows."""
    out = [f"{res['avalanches']} avalanches with their arch ({res['older_runs_left_out']} older runs without it left out). "
           "A tap (or a kick, for the local protocol) fails when the next avalanche is null: the first on an arch a flow "
           "built, or a repeat on an arch that survived the one before.",
           "", "| R | avalanches | no arch | disks in the arch | largest angle [°] | not convex | span [cm] | "
           "aspect (arches) | first tap fails | repeat tap fails |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["per_R"]:
        nc = r["not_convex"]
        asp = f"{r['aspect']:.2f} ± {r['aspect_err']:.2f} ({r['aspect_n']})" if r["aspect_n"] > 1 else "–"
        taps = " | ".join(f"{cell(b)} ({b['k']} of {b['n']})" if b["n"] else "–"
                          for b in (r["first_failed"], r["repeat_failed"]))
        out.append(f"| {r['R']:.2f} | {r['avalanches']} | {r['without_arch']} | {r['mean_n']:.2f} ± {r['mean_n_err']:.2f} | "
                   f"{r['mean_max_angle']:.1f} | {cell(nc)} | {r['mean_span']:.2f} | {asp} | {taps} |")
    out += ["", *size_distribution(res["per_R"])]
    for key, label in (("tap_failed_vs_max_angle", "largest angle [°]"), ("tap_failed_vs_size", "disks in the arch")):
        out += ["", f"| {label} | arches | P(first tap fails) |", "|---|---|---|"]
        for b in res[key]:
            text = "" if not b["n"] else f"{cell(b)} ({b['k']})"
            out.append(f"| ({b['low']:g}, {b['high']:g}] | {b['n']} | {text} |")
    out += ["", *([EXPERIMENTS_INTRO, ""] if intro else []), *experiments(res)]
    return "\n".join(out)


@refuses(LedgerError)
def main(argv=None) -> int:
    args = ledgers_command(__doc__).parse_args(argv)
    table, older = load_arches(args.ledgers)
    if table.empty:
        raise LedgerError(f"no run of {', '.join(args.ledgers)} was harvested with its arches ({older} older runs)")
    return emit(analyse(table, older), args.json, markdown)


if __name__ == "__main__":
    sys.exit(main())
