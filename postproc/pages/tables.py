"""The pages' tables, each of at most seven columns with one value and its error per cell: data sets in
rows, and a table that would be wider split in two on its key columns."""

from __future__ import annotations

import math

from postproc.base import binomial, paper
from postproc.base.formatting import md, pm
from postproc.pages.answer import sigmas
from postproc.stats import archstats
from postproc.stats import beverloo as B
from postproc.stats import search as S
from postproc.stats.nulls import null_cell


def with_sigma(text: str, z: float | None) -> str:
    """A cell's value, and its deviation in σ on a second line."""
    return text if z is None or not math.isfinite(z) else f"{text}<br>({sigmas(z)})"


def num(v: float, d: int = 2) -> str:
    """A number, or '–' where it is not finite (a χ²/dof without degrees of freedom)."""
    return f"{v:.{d}f}" if v is not None and math.isfinite(v) else "–"


# ---------------------------------------------------------------- the search's targets

def _target_cell(key: str, t: dict) -> str:
    if key not in t:
        return "–"
    c = t[key]
    if key.startswith("null_"):
        return with_sigma(null_cell(c["nulls"]), c["z"])
    if key == "growth":
        return with_sigma(pm(c["value"], c["err"], 1), c["z"])
    if key == "R_0_10":
        return with_sigma(pm(c["value"], c["err"]), c["z"])
    return f"{c['value']:.2f}<br>(p = {c['p']:.2g})"


def paper_targets_row() -> list[str]:
    nulls = [paper.null_target(R) for R, _ in paper.NULL_PROB]
    g, r0 = paper.growth_target(), paper.r0_target()
    return ["the paper", *(pm(t["value"], t["err"]) for t in nulls), f"{g['value']:.1f} ± {g['value'] * g['err_ln']:.1f}",
            pm(r0["value"], r0["err"]), "≈ 1 (p > 0.05)"]


TARGET_KEYS = (*(f"null_{R:g}" for R, _ in paper.NULL_PROB), "growth", "R_0_10", "shape")


def targets_head() -> list[str]:
    a, b = paper.GROWTH_R
    return ["point", *(f"null probability, R = {R:g}" for R, _ in paper.NULL_PROB), f"⟨s⟩({b:g}) / ⟨s⟩({a:g})",
            "R_0 (base 10)", "the paper's R_c and γ, χ²/dof"]


def targets(points: list[dict], names) -> list[str]:
    """The targets, one row per point: its value ± error, and its σ from the paper below it."""
    rows = [paper_targets_row()]
    for p in points:
        t = S.targets_of(p)
        rows.append([names(p), *(_target_cell(k, t) for k in TARGET_KEYS)])
    return md(targets_head(), rows)


def settings(points: list[dict], names, kn_paper: float) -> list[str]:
    """What each point changes and what it cost."""
    rows = [["the paper", "1", "not given", "tap (silo)", f"≥ {paper.MIN_AVALANCHES} per R", "", ""]]
    for p in points:
        rows.append([names(p), f"{p['kn'] / kn_paper:.3g}", f"{p['wall_friction']:g}", p["unjamming"], str(p["n"]),
                     str(p["runs"]), f"{p['core_hours']:.2f}"])
    return md(["point", "κ, factor on the paper's", "disk-wall friction", "jams broken by", "avalanches", "runs",
               "core-hours"], rows)


def clustering(points: list[dict], names) -> list[str]:
    """P(null after a null) against P(null after a non-null) at paper.CLUSTERING_R, per point, with the
    longest run of nulls of any of its runs."""
    rows = []
    for p in points:
        c = S.targets_of(p).get("clustering")
        if c is None:
            continue
        longest, runs = str(max(c["longest"], default=0)), str(len(c["longest"]))
        if not c["firsts"] or not c["others"]:
            rows.append([names(p), "no pairs", "–", "–", "–", longest, runs])
            continue
        after = (binomial.cell(binomial.binomial(c["repeats"], c["firsts"])) if c["repeats"] in (0, c["firsts"])
                 else pm(c["p"], c["err"], 2))
        z = c["diff"] / c["diff_err"] if c["diff_err"] else None
        rows.append([names(p), after, f"{c['repeats']} of {c['firsts']}", pm(c["p_other"], c["err_other"]),
                     with_sigma(pm(c["diff"], c["diff_err"], 2), z), longest, runs])
    if not rows:
        return []
    return md(["point", "P(null after a null)", "nulls after a null", "P(null after a non-null)", "difference",
               "longest run of nulls", "runs"], rows)


# ---------------------------------------------------------------- the fits

def fits(points: list[dict], names) -> list[str]:
    """The power law's and the exponential's weighted fits of the per-R means, as two tables."""
    pp, pe = paper.POWER_LAW, paper.EXPONENTIAL
    power = [["the paper", f"3.4–{paper.R_MAX:g}", f"{pp['R_c']} ± {pp['R_c_err']}", f"{pp['gamma']} ± {pp['gamma_err']}",
              f"{pp['chi2_dof']}"]]
    r0 = paper.r0_target()  # the paper gives no error: the one its means imply (postproc.base.paper)
    expo = [["the paper", pm(r0["value"], r0["err"]), f"{pe['chi2_dof']}", "", ""]]
    for p in points:
        if "fits" not in p:
            continue
        m = p["fits"]["models"]
        pl, ex = m["power_law"]["wls"], m["exponential"]["wls"]
        fitted = [r for r in p["means"] if paper.in_range(r)]
        where = f"{min(fitted):.1f}–{max(fitted):.1f}"
        if "params" in pl:
            bound = "<br>(at a bound)" if pl.get("at_bound") else ""
            power.append([names(p), where, pm(pl["params"]["R_c"], pl["errors"]["R_c"], 2),
                          pm(pl["params"]["gamma"], pl["errors"]["gamma"], 2), num(pl["chi2_dof"]) + bound])
        else:
            power.append([names(p), where, "does not fit", "", ""])
        rk = p["fits"].get("ranking") or []
        expo.append([names(p), pm(ex["params"]["R_0_10"], ex["errors"]["R_0_10"]) if "params" in ex else "does not fit",
                     num(ex["chi2_dof"]) if "params" in ex else "", rk[0]["model"] if rk else "",
                     f"{rk[1]['delta_aic']:.1f}" if len(rk) > 1 else ""])
    return [*md(["data set", "R", "power law R_c", "γ", "χ²/dof"], power), "",
            *md(["data set", "exponential R_0 (base 10)", "χ²/dof", "best model by AIC", "ΔAIC to the next"], expo)]


def per_R_counts(p: dict) -> list[str]:
    """Per R: avalanches, runs, the null probability and ⟨s⟩."""
    rows = []
    for r in p["per_R"].itertuples():
        R = round(r.R, 2)
        mean, err = p["means"][R]
        rows.append([f"{r.R:.2f}", str(r.n), str(r.n_runs), null_cell(p["nulls"][R]), f"{mean:.1f} ± {err:.1f}"])
    return md(["R", "avalanches", "runs", "null probability", "⟨s⟩ ± s.e."], rows)


# ---------------------------------------------------------------- a data set against its base

def against(cells: list[dict]) -> list[str]:
    """Each comparison of postproc.pages.results.against_base_cells, as two tables: the sizes, then the nulls."""
    if not cells:
        return []
    sizes = [[c["R"], c["a"], c["b"], c["n_a"], c["n_b"], with_sigma(c["ratio"], c["ratio_z"]), c["power"]] for c in cells]
    nulls = [[c["R"], c["a"], c["null_a"], with_sigma(c["null_b"], c["null_z"]), c["ad_p"], c["dip_a"], c["dip_b"]]
             for c in cells]
    return [*md(["R", "A", "B", "avalanches, A", "avalanches, B", "⟨s⟩ ratio A/B", "80 % power"], sizes), "",
            *md(["R", "A", "null probability, A", "null probability, B", "Anderson–Darling p", "small-s, A",
                 "small-s, B"], nulls)]


# ---------------------------------------------------------------- the arches

def _trend(tr: dict | None, per: float) -> str:
    if tr is None or not math.isfinite(tr["slope"]):
        return "–"
    return f"{tr['slope'] * per:+.3f} ± {tr['err'] * per:.3f}<br>(z {tr['z']:+.1f})"


def arches_summary(arches: dict) -> list[str]:
    """One row per data set: its arches, their aspect ratio and convexity, how often the first tap fails,
    and that failure's trends in the largest angle and in R."""
    rows = []
    for n, res in arches.items():
        per = res["per_R"]
        k, m = sum(r["first_failed"]["k"] for r in per), sum(r["first_failed"]["n"] for r in per)
        nc = archstats.binomial(sum(r["not_convex"]["k"] for r in per), sum(r["not_convex"]["n"] for r in per))
        asp = res["aspect_all"]
        rows.append([f"`{n}`", str(res["avalanches"]),
                     pm(asp["aspect"], asp["aspect_err"], 2) if asp["aspect_n"] > 1 else "–", binomial.cell(nc),
                     f"{binomial.cell(binomial.binomial(k, m))}<br>({k} of {m})",
                     _trend(res["trend_max_angle"], 10.0), _trend(res["trend_R"], 1.0)])
    return md(["data set", "avalanches with an arch", "aspect ratio", "not convex", "the first tap fails", "per 10° of the largest angle",
               "per 1 in R"], rows)


def arches_per_R(arches: dict) -> list[str]:
    """One row per data set and R."""
    rows = []
    for n, res in arches.items():
        for r in res["per_R"]:
            b = r["first_failed"]
            rows.append([f"`{n}`", f"{r['R']:.2f}", str(r["avalanches"]), pm(r["mean_n"], r["mean_n_err"], 2),
                         f"{r['mean_max_angle']:.1f}", binomial.cell(r["not_convex"]),
                         binomial.cell(b) if b["n"] else "–"])
    return md(["data set", "R", "avalanches", "disks in the arch", "largest angle [°]", "not convex",
               "the first tap fails"], rows)


def arches_by_angle(arches: dict) -> list[str]:
    """P(the first tap fails) in bins of the arch's largest angle, one row per data set."""
    bins = next(iter(arches.values()))["tap_failed_vs_max_angle"]
    rows = [[f"`{n}`", *(binomial.cell(b) if b["n"] else "–" for b in res["tap_failed_vs_max_angle"])]
            for n, res in arches.items()]
    return md(["data set", *(f"({b['low']:g}°, {b['high']:g}°]" for b in bins)], rows)


def experiments() -> list[str]:
    """The experiments' statements, quoted."""
    labels = {"aspect": "aspect ratio", "max_angle": "the largest angle", "outlet": "the outlet size"}
    return md(["measure", "the experiments (quoted)", "source"],
              [[labels[k], f"\"{q}\"", src] for k, (src, q) in archstats.EXPERIMENTS.items()])


# ---------------------------------------------------------------- the flow rate

def flow_fits(flows: dict) -> list[str]:
    """Each data set's two estimates of W = C (R − k)^{3/2}: C and k, then the dimensionless constants."""
    first, second = [], []
    for n, res in flows.items():
        for name, key in B.ESTIMATES:
            f = res[key]
            scaled = "" if f["err_scale"] == 1.0 else f"<br>(errors × {f['err_scale']:.2f})"
            first.append([f"`{n}`", name, pm(f["C"], f["C_err"], 1), pm(f["k"], f["k_err"], 2), f"{f['corr_Ck']:+.3f}",
                          f"{f['chi2_dof']:.2f}{scaled}", f"{f['p_value']:.2g}"])
            second.append([f"`{n}`", name, pm(f["C_prime"], f["C_prime_err"]), pm(f["CB_phi"], f["CB_phi_err"]),
                           "n/a" if not math.isfinite(f["CB"]) else pm(f["CB"], f["CB_err"]),
                           "n/a" if not math.isfinite(f["CB"]) else f"{f['phi']:.3f}"])
    return [*md(["data set", "estimate", "C [disks/s]", "k [d_ave]", "corr(C, k)", "χ²/dof", "p"], first), "",
            *md(["data set", "estimate", "C' = C/sqrt(g/d)", "C_B φ = πC'/4", "C_B", "φ"], second)]


def flow_rates(res: dict) -> list[str]:
    """One data set's rates per R, as two tables."""
    first, second = [], []
    for r in res["per_R"]:
        runs = "–" if not math.isfinite(r["err_runs"]) else f"{r['err_runs']:.1f}"
        first.append([f"{r['R']:.2f}", str(r["avalanches"]), str(r["non_null"]), str(r["runs"]),
                      pm(r["W"], r["fit_err"], 1), runs, f"{r['err_blocks']:.1f}"])
        excess = "–" if not math.isfinite(r["null_excess_s"]) else f"{r['null_excess_s']:.3f}"
        second.append([f"{r['R']:.2f}", str(r["disks"]), f"{r['W_with_tap_and_quiet']:.1f}",
                       pm(r["W_slope"], r["W_slope_err"], 1), f"{r['overhead_intercept_s']:.3f}", str(r["nulls"]), excess])
    return [*md(["R", "avalanches", "non-null", "runs", "W [disks/s]", "error over runs", "error over blocks"], first), "",
            *md(["R", "disks", "W with tap and quiet time", "W_slope [disks/s]", "overhead intercept [s]", "nulls",
                 "a null's excess [s]"], second)]


def flow_protocol(res: dict) -> list[str]:
    """The times subtracted from each avalanche's duration."""
    p = res["protocol"]
    return md(["time", "value [s]"], [["t_tap, the tap", f"{p['tap_time']:.5f}"],
                                      [f"c t0, the jam test's quiet time (c = {p['jam_c']:g})", f"{p['quiet_time']:.5f}"],
                                      ["t0", f"{p['t0']:.5f}"], ["one check", f"{p['check_time']:.5f}"],
                                      ["the quiet window, in whole checks", f"{p['quiet_window']:.5f}"],
                                      ["subtracted per avalanche", f"{p['overhead_subtracted_s']:.4f}"]])


def published_flow() -> list[str]:
    rows = []
    for s in B.PUBLISHED:
        k = B.constant(s["k"]) if "k_max" not in s else f"k_max ∼ {s['k_max']:g}"
        rows.append([s["source"], s["dimension"], s["law"], B.constant(s["C"]), k, s["note"]])
    return md(["source", "dimension", "law", "C", "k", "note"], rows)


# ---------------------------------------------------------------- the variants

def variants(rows: list[dict]) -> list[str]:
    """Each variant against its base (postproc.stats.variants rows), as two tables: the sizes, then the rest."""
    def p(v):
        return "" if v is None or not math.isfinite(v) else f"{v:.2g}"

    sizes, rest = [], []
    for r in rows:
        if r["missing"]:
            sizes.append([r["variant"], "none yet", "", "", "", ""])
            continue
        flag = " **" if r["beyond_2sigma"] else ""
        base = r["variant"].endswith("(base)")
        null = null_cell({"nulls": r["nulls"], "n": r["avalanches"], "p": r["null"], "err": r["null_err"]})
        sizes.append([r["variant"], str(r["avalanches"]), str(r["runs"]), pm(r["mean"], r["sem"], 1),
                      "1 (the base)" if base else with_sigma(pm(r["ratio"], r["ratio_err"]), r["ratio_sigmas"]) + flag,
                      null if base else with_sigma(null, r["null_sigmas"])])
        phi = "n/a" if not math.isfinite(r["orifice_packing"]) else pm(r["orifice_packing"], r["orifice_packing_err"])
        rest.append([r["variant"], p(r["null_fisher_p"]), p(r["anderson_darling_p"]),
                     pm(r["rate_with_tap_and_quiet"], r["rate_with_tap_and_quiet_err"], 1), phi, f"{r['core_s_per_avalanche']:.1f}"])
    return [*md(["data set", "avalanches", "runs", "⟨s⟩ ± s.e.", "ratio to base", "null probability"], sizes), "",
            *md(["data set", "nulls: Fisher p", "Anderson–Darling p", "rate with tap and quiet time [disks/s]", "φ near the opening",
                 "core-s per avalanche"], rest)]
