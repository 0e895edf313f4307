"""The answer in one look: the paper's numbers beside the stated physics and the reproducing one.

`rows` computes, for each of the paper's published numbers, its value, our two values with their errors,
and each one's deviation from the paper in σ (the paper's error and ours combined; none for a χ²/dof).
`block` renders the README's results: one table of at most four columns, one figure, and three short
sentences.  Every number comes from the points of postproc.stats.search (the ledger at the paper's R).
"""

from __future__ import annotations

import math

from postproc.base import paper
from postproc.base.formatting import and_list, sigma
from postproc.stats import search as S
from postproc.stats.nulls import null_cell

TOO_FAR = S.MET_SIGMAS  # a deviation beyond this many σ is named as not reproduced


def wls_fit(p: dict, model: str) -> dict | None:
    f = p.get("fits", {}).get("models", {}).get(model, {}).get("wls", {})
    return f if "params" in f else None


def _row(label: str, short: str, theirs: str, ours: list[tuple[float, float, int, float | None] | None]) -> dict:
    return {"label": label, "short": short, "paper": theirs, "ours": ours}


def rows(stated: dict, best: dict) -> list[dict]:
    """The table's rows: label, the paper's cell, and per point (stated, best) (value, error, decimals,
    σ from the paper or None), or None where the point does not measure it."""
    pp, pe = paper.POWER_LAW, paper.EXPONENTIAL
    r0 = paper.r0_target()
    points = (stated, best)
    targets = [S.targets_of(p) for p in points]

    def power(p, key, target, err, d):
        f = wls_fit(p, "power_law")
        if f is None:
            return None
        if f.get("at_bound"):  # a fit at its R_c or γ bound has no error to give
            return ("at a bound", None, 0, None)
        return (f["params"][key], f["errors"][key], d, S.z(f["params"][key], f["errors"][key], target, err))

    def chi2(p, model):
        f = wls_fit(p, model)
        return None if f is None else (f["chi2_dof"], None, 2, None)

    def target(t, key, d):
        return None if key not in t else (t[key]["value"], t[key]["err"], d, t[key]["z"])

    def null(t, R):
        c = t.get(f"null_{R:g}")
        if c is None:
            return None
        return (null_cell(c["nulls"]), None, 3, c["z"])

    a, b = paper.GROWTH_R
    g = paper.growth_target()
    out = [_row("R_c, free power law", "R_c", f"{pp['R_c']:.1f} ± {pp['R_c_err']:.1f}",
                [power(p, "R_c", pp["R_c"], pp["R_c_err"], 2) for p in points]),
           _row("γ, free power law", "γ", f"{pp['gamma']:.2f} ± {pp['gamma_err']:.2f}",
                [power(p, "gamma", pp["gamma"], pp["gamma_err"], 2) for p in points]),
           _row("χ²/dof, power law", "", f"{pp['chi2_dof']:.2f}", [chi2(p, "power_law") for p in points]),
           _row("R_0 (base 10), exponential", "R_0", f"{r0['value']:.3f} ± {r0['err']:.3f}", [target(t, "R_0_10", 3) for t in targets]),
           _row("χ²/dof, exponential", "", f"{pe['chi2_dof']:.2f}", [chi2(p, "exponential") for p in points])]
    for R in (r for r, _ in paper.NULL_PROB):
        t = paper.null_target(R)
        out.append(_row(f"null probability at R = {R:g}", f"the nulls at {R:g}", f"{t['value']:.3f} ± {t['err']:.3f}",
                        [null(t, R) for t in targets]))
    out.append(_row(f"growth ⟨s⟩({b:g}) / ⟨s⟩({a:g})", "the growth", f"{g['value']:.1f} ± {g['value'] * g['err_ln']:.1f}",
                    [target(t, "growth", 1) for t in targets]))
    return out


def cell(v) -> str:
    """One value with its error, and its σ from the paper on a second line."""
    if v is None:
        return "not measured"
    value, err, d, sig = v
    if isinstance(value, str):
        text = value
    else:
        text = f"{value:.{d}f}" if err is None else f"{value:.{d}f} ± {err:.{d}f}"
    return text if sig is None or not math.isfinite(sig) else f"{text}<br>({sigmas(sig)})"


def sigmas(z: float) -> str:
    """A deviation in σ, to two decimals where one would hide which side of TOO_FAR it lies."""
    d = 2 if abs(abs(z) - TOO_FAR) < 0.05 else 1
    return sigma(z, d)


def misses(table_rows: list[dict], which: int) -> list[str]:
    """The labels of the rows where point `which` (0 stated, 1 best) lies beyond TOO_FAR σ."""
    return [f"{r['short']} ({sigmas(r['ours'][which][3])})" for r in table_rows
            if r["ours"][which] is not None and r["ours"][which][3] is not None and abs(r["ours"][which][3]) > TOO_FAR]


def sentences(table_rows: list[dict], stated: dict, best: dict, stated_name: str, best_name: str,
              kn_paper: float) -> list[str]:
    """Three sentences: what is reproduced and at which stiffness, what the stated physics gives, what
    the reproducing physics misses."""
    rc, gm = table_rows[0], table_rows[1]
    out = []
    if all(r["ours"][1] and not isinstance(r["ours"][1][0], str) for r in (rc, gm)):
        out.append(f"At {best['kn'] / kn_paper:.3g} of the paper's stiffness ratio κ d_ave/(m g) (`{best_name}`), "
                   f"the free power law gives R_c = {rc['ours'][1][0]:.2f} ± {rc['ours'][1][1]:.2f} and "
                   f"γ = {gm['ours'][1][0]:.2f} ± {gm['ours'][1][1]:.2f}; the paper has "
                   f"{table_rows[0]['paper']} and {table_rows[1]['paper']}.")
    far = misses(table_rows, 0)
    out.append(f"Beyond {TOO_FAR:g}σ, the stated physics (`{stated_name}`) misses {and_list(far)}." if far else
               f"The stated physics (`{stated_name}`) lies within {TOO_FAR:g}σ of every number in the table.")
    far = misses(table_rows, 1)
    out.append(f"Beyond {TOO_FAR:g}σ, `{best_name}` misses {and_list(far)}." if far else
               f"`{best_name}` lies within {TOO_FAR:g}σ of every number in the table.")
    return out


def paper_range_count(p: dict) -> tuple[int, int]:
    """A point's avalanches and runs at the paper's R, where its table row counts them."""
    table, records = p["table"], p["records"]
    inside = paper.in_range(table["R"])
    runs = {(round(float(r["R"]), 2), r["seed"]) for r in records if paper.in_range(r["R"])}
    return int(inside.sum()), len(runs)


def block(stated: dict, best: dict, stated_name: str, best_name: str, kn_paper: float, figure: str,
          detail: str, targets: str) -> list[str]:
    """The README's results (markdown lines): the table, the sentences with a link to the detail, the figure.
    `targets` links to where the targets' errors and the deviations are explained."""
    tr = rows(stated, best)
    n = [paper_range_count(p) for p in (stated, best)]
    factor = best["kn"] / kn_paper
    out = [f"Under each of our values is its distance from the paper's in σ, from both errors ([how]({targets})). "
           "The paper gives no errors for R_0, the nulls or the growth. Those shown are what its \"at least 1000\" "
           "avalanches per R imply, a lower bound for its clustered nulls.", "",
           f"| the paper's number | the paper | stated physics, `{stated_name}` | κ ×{factor:.3g}, `{best_name}` |",
           "|---|---|---|---|"]
    out += [f"| {r['label']} | {r['paper']} | {cell(r['ours'][0])} | {cell(r['ours'][1])} |" for r in tr]
    lo, hi = float(paper.R_RANGE.min()), float(paper.R_RANGE.max())
    out += [f"| avalanches, R = {lo:g}–{hi:g} | ≥ {paper.MIN_AVALANCHES * len(paper.R_RANGE)} | {n[0][0]} | {n[1][0]} |",
            f"| runs, R = {lo:g}–{hi:g} | not given | {n[0][1]} | {n[1][1]} |", ""]
    out += [" ".join([*sentences(tr, stated, best, stated_name, best_name, kn_paper),
                      f"The detail is in [{detail.rsplit('/', 1)[-1]}]({detail})."]), "",
            f"![Fig. 4: ⟨s⟩ against R for both physics, with the paper's power law]({figure})"]
    return out
