"""The sections of the results pages, computed from the committed ledger data/ alone: each returns
markdown lines or text that postproc.pages assembles into docs/results.md and docs/results/*.md.

Every number is computed here from the ledger's tables (postproc.stats.statistics, postproc.stats.models,
postproc.stats.compare, postproc.stats.variants) and the paper's targets (postproc.base.paper), so that a number changes
only with the data.

Which data sets go where, from config.yaml's presets:
- the stated physics is `fast14`, the campaign's preset;
- the search for the paper's numbers is every data set whose preset is built on `fast14` (`fast14` in
  its chain of `base`s) that measures one of the targets, and `published`, the best point found;
- the unjamming protocols: each data set with `protocol.unjam: local` against its base at the R both
  hold; the arches: every data set whose runs were harvested with them (postproc.stats.archstats);
- the variants are the data sets whose preset is built on `fast`, set against it at analysis.variants_R.
"""

from __future__ import annotations

import math
import subprocess
from pathlib import Path

import numpy as np

from decks.benchmark import STRAIGHTFORWARD
from settings.config import BEST, VARIANTS_BASE, plan_dataset, resolve

from postproc.base import paper
from postproc.base.formatting import sigma
from postproc.pages import tables as T
from postproc.stats import archstats
from postproc.stats import beverloo as B
from postproc.stats import search as S
from postproc.stats import variants as V
from postproc.stats.compare import compare as compare_sets
from postproc.stats.models import small_s
from postproc.stats.search import MET_SIGMAS, STATED
from postproc.stats.summary import summary
from postproc.storage import ledger as L
from postproc.storage.ledger import load, load_arches



# ---------------------------------------------------------------- what the ledger holds

def datasets(data: Path) -> list[str]:
    return sorted(p.parent.name for p in Path(data).glob("*/dataset.json"))


def ledger_digest(data: Path, names) -> str:
    """The digest of the named data sets together, their files named relative to `data`."""
    return L.files_digest(data, [Path(data) / n for n in names])


def data_commit(data: Path) -> str:
    """The last commit that changed data/ ('+uncommitted' when data/ differs from it; 'unknown' outside git)."""
    try:
        commit = subprocess.run(["git", "log", "-1", "--format=%h", "--abbrev=12", "--", "."], cwd=data,
                                capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "."], cwd=data,
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return (commit or "unknown") + ("+uncommitted" if dirty else "")


def base_of(raw: dict, preset: str) -> str | None:
    return ((raw.get("presets") or {}).get(preset) or {}).get("base")


def base_dataset(points: dict, raw: dict, name: str) -> str | None:
    """The data set a data set is set against: the one its preset's base fills (its plan's `dataset`, else
    the base's name), if that is loaded and still its preset's physics."""
    base = base_of(raw, points[name].get("preset", name))
    ds = base and plan_dataset(raw, base)
    return ds if ds in points and not points[ds].get("moved_on") else None


def built_on(raw: dict, preset: str, base: str) -> bool:
    """Is `base` in the base chain of `preset` (its base, its base's base, ...)?"""
    seen, at = set(), base_of(raw, preset)
    while at is not None and at not in seen:
        if at == base:
            return True
        seen.add(at)
        at = base_of(raw, at)
    return False


# ---------------------------------------------------------------- formatting

SHORT = {"null_3.4": "the nulls at R = 3.4", "null_4.4": "the nulls at R = 4.4", "growth": "the growth",
         "R_0_10": "R_0", "shape": "the paper's shape", "clustering": "the clustering"}  # a target as a sentence names it


def names_md(name: str) -> str:
    """A point's name in markdown: each data set of a pooled point in its own code span."""
    return " + ".join(f"`{n}`" for n in name.split(" + "))


def column_head(p: dict) -> str:
    """A point's column head: its data set(s), and whether it is the best point's physics or a data set
    whose preset has moved on to other physics."""
    if " + " in p["name"]:
        return (f"`{BEST}`: " if p.get("best") else "") + names_md(p["name"])
    if p.get("best"):
        return f"`{p['name']}`" if p["name"] == BEST else f"`{p['name']}` (`{BEST}`'s physics)"
    if p.get("moved_on"):
        return f"`{p['name']}` (its preset `{p['preset']}` now renders other physics)"
    return f"`{p['name']}`"


def pooled_columns(points: list[dict]) -> list[dict]:
    """One more column per physics that several of the points share: their data sets pooled (the κ scan
    pools data sets of one κ by itself)."""
    return [dict(S.pooled(ps), best=ps[0].get("best", False)) for ps in S.by_physics(points) if len(ps) > 1]


CONVENTIONS = ((0.25, "a mass σ π d², a diameter taken for a radius"),
               (0.5, "a contact of the two disks' springs κ in series"),
               (3.0, "a 3-D sphere's mass σ π d³/6 at d_ave = 0.5 cm"))


def kappa_text(k: dict | None) -> str:
    if k is None:
        return "κ alone: fewer than two points that change only κ have measured the growth."
    f, e = k["x"], k["x"] * k["err_ln"]
    fit = f"χ²/dof {k['chi2_dof']:.2f}" if k["points"] > 2 else "two points, no dof"
    conventions = T.md(["factor", "a convention of the paper's code that would give it (a hypothesis)"],
                       [[f"×{c:g}", what] for c, what in CONVENTIONS])
    return "\n".join([
        f"κ alone meets the growth target at κ d_ave/(m g) = {f:.2f} ± {e:.2f} times the paper's ratio. "
        f"The fit is ln growth against ln κ over {', '.join(names_md(n) for n in k['names'])}. "
        f"Its slope is {k['slope']:.2f} ± {k['slope_err']:.2f} ({fit}). "
        f"Its crossing of the paper's {paper.growth_target()['value']:.1f} carries both errors.", "",
        "A convention of the code could scale the ratio by a constant factor:", "", *conventions])


def clustered_text(p: dict) -> str:
    """The nearest point's null deviation at paper.CLUSTERING_R were the paper's nulls as clustered as its own."""
    c = S.clustered_null_deviation(p)
    if c is None:
        return ""
    factor, zv = c
    return (f"A sensitivity, not a target: the paper calls its nulls at small openings highly correlated. It gives "
            f"no errors for them, and the errors we give them are binomial (from its 1000 avalanches). Were its nulls "
            f"at R = {paper.CLUSTERING_R:g} as clustered as these, that error would be ×{factor:.2f} (this point's null "
            f"error over its binomial one), and the deviation there {sigma(zv)}.")


def verdict(points: list[dict]) -> list[str]:
    """Per point: the targets it measured, those it meets within MET_SIGMAS, and its largest miss (each
    target's deviation is in the targets' table)."""
    rows = []
    for p in points:
        dev = S.deviations(p)
        if not dev:
            continue
        miss = S.misses(p)
        worst = max(miss, key=lambda k: abs(miss[k]), default=None)
        rows.append([column_head(p), str(len(dev)), str(len(dev) - len(miss)),
                     "none" if worst is None else f"{SHORT[worst]} ({sigma(miss[worst])})"])
    return T.md(["point", "targets measured", f"met within {MET_SIGMAS:g}σ", "its largest miss"], rows) if rows else []


def _counts_text(p: dict) -> str:
    """How far a point has come towards search.FULL_PER_R avalanches at each of the paper's R."""
    have = {round(float(r.R), 2): int(r.n) for r in p["per_R"].itertuples()}
    counts = [(R, have.get(round(float(R), 2), 0)) for R in paper.R_RANGE]
    short = [(R, n) for R, n in counts if n < S.FULL_PER_R]
    inside = sum(n for _, n in counts)  # its avalanches past the paper's R are on the verdict's page
    if not short:
        return (f"It has {inside} avalanches at the paper's {len(paper.R_RANGE)} R, "
                f"{min(n for _, n in counts)} or more at each. That is the campaign's bar for this answer (the "
                f"paper had {paper.MIN_AVALANCHES}).")
    return (f"It has {inside} avalanches at the paper's R, {S.FULL_PER_R} or more at {len(paper.R_RANGE) - len(short)} of the "
            f"paper's {len(paper.R_RANGE)} R. It is short of the campaign's bar at " +
            ", ".join(f"R = {R:g} ({n})" for R, n in short) + ", so it is not yet final.")


def _misses(p: dict) -> list[str]:
    return [f"{SHORT[k]} by {sigma(v)}" for k, v in S.misses(p).items()]


def _largest_miss_text(p: dict) -> str:
    """The target a point misses by most, with its deviation; or that it meets all it measured, or that it
    measured none.  Each target's deviation is in the targets' table."""
    dev, miss = S.deviations(p), S.misses(p)
    if not dev:
        return "It has measured none of the targets yet."
    if not miss:
        return f"It meets all {len(dev)} targets it measured within {MET_SIGMAS:g}σ."
    worst = max(miss, key=lambda k: abs(miss[k]))
    return f"Its largest miss is {SHORT[worst]}, {sigma(miss[worst])}."


def _kappa_answer(crossings: dict | None, boot: dict | None) -> list[str]:
    """κ alone's sentences of the answer: its bounded crossings, whether the χ² about their mean and the
    block bootstrap find them apart (and what is open where the two tests differ), and the conventions
    within the ±1σ of their mean."""
    if crossings is None:
        return []
    c = crossings["common"]
    if c is None:
        return ["κ alone: fewer than two of its crossings are bounded, so none are set against each other."]
    each = [f"{SHORT[k]} at {_interval(x['x'], x['err_ln'])}" + ("" if x["inside"] else ", extrapolated")
            for k, x in ((k, crossings["crossings"][k]) for k in crossings["used"])]
    bp = [q["p"] for q in (boot or {}).get("pairs", []) if math.isfinite(q["p"])]
    boot_p = (f"{bp[0]:.2g}" if len(bp) == 1 else f"at most {min(bp):.2g}") if bp else None
    apart, boot_apart = c["p"] < 0.05, bool(bp) and min(bp) < 0.05
    both = "both" if len(crossings["used"]) == 2 else "all of them"
    out = [f"As a factor on the stiffness ratio, κ alone meets {' and '.join(each)}."]
    mean = _interval(c["x"], c["err_ln"])
    by_boot = f"; the block bootstrap: p = {boot_p}" if bp else ""
    if bp and apart != boot_apart:
        out.append(f"The χ² about their mean (p = {c['p']:.2g}) and the block bootstrap (p = {boot_p}) differ on "
                   f"whether they agree. So whether one factor meets {both} is open; their weighted mean is {mean}.")
    elif apart:
        out.append(f"They disagree (p = {c['p']:.2g}{by_boot}). No one factor meets {both}; the compromise is {mean}.")
    else:
        out.append(f"They agree (p = {c['p']:.2g}{by_boot}), at {mean}.")
    inside = [f"×{f:g}, {what}" for f, what in CONVENTIONS
              if c["x"] * math.exp(-c["err_ln"]) <= f <= c["x"] * math.exp(c["err_ln"])]
    out.append("A convention that would scale the stiffness ratio by a constant lies within its ±1σ: "
               + "; ".join(inside) + "." if inside else
               "No convention that would scale the stiffness ratio by a constant lies within its ±1σ.")
    return out


def answer_text(best: dict | None, candidates: list[dict], kn_paper: float, crossings: dict | None,
                boot: dict | None) -> str:
    """The search's answer in short sentences: the best point's counts and its largest miss, whether any
    point of the search meets every target, and what κ alone gives (its crossings).  Each target's
    deviation is in the targets' table, and each second knob's effect in its own."""
    if best is None:
        return f"**The answer.** No data set has `{BEST}`'s physics yet, so the search has no answer."
    pooled = "" if best["name"] == BEST else f" ({names_md(best['name'])})"
    out = [f"**The answer.** `{BEST}`{pooled} is κ d_ave/(m g) ×{best['kn'] / kn_paper:.3g} of the paper's.",
           _counts_text(best), _largest_miss_text(best)]
    full = [c for c in candidates if len(S.deviations(c)) == len(S.TARGETS)]
    meet = [c for c in full if not _misses(c)]
    out.append(f"Of the search's {len(full)} physics that measured all {len(S.TARGETS)} targets, "
               + (f"{', '.join(names_md(c['name']) for c in meet)} meet{'s' if len(meet) == 1 else ''} them all."
                  if meet else "none meets them all."))
    out += _kappa_answer(crossings, boot)
    return " ".join(out)


def _windows(ws: list[tuple[float, float]]) -> str:
    if not ws:
        return "nowhere"
    # a window narrower than the printed digits is printed as the one value it rounds to
    return ", ".join(f"{a:.2f}" if f"{a:.2f}" == f"{b:.2f}" else f"{a:.2f}–{b:.2f}" for a, b in ws)


def windows_text(w: dict | None) -> str:
    if w is None:
        return ""
    rows = [[SHORT[k], _windows(ws), f"{w['ranges'][k][0]:.2g}–{w['ranges'][k][1]:.2g}"]
            for k, ws in w["per_target"].items()]
    lo, hi = w["common_range"]
    rows.append(["all of them at once", _windows(w["all"]) if w["all"] else
                 f"nowhere in {lo:.2g}–{hi:.2g}" if lo < hi else "no range with every target at two κ",
                 f"{lo:.2g}–{hi:.2g}"])
    return "\n".join([
        f"Where κ alone meets each target within {MET_SIGMAS:g}σ, as a factor on the paper's stiffness ratio. "
        f"Each point's deviation is interpolated linearly in ln κ between neighbouring points of "
        f"{', '.join(names_md(n) for n in w['names'])}. This models the scan between its points; a step between "
        "two points defeats it.", "",
        *T.md(["target", "κ alone meets it at", "measured over"], rows)])


def chi2_text(c: dict | None) -> str:
    """The χ² of the independent targets at each measured κ point, and the least of them between its neighbours."""
    if c is None:
        return ""
    b = c["best"]
    zs = ", ".join(f"{SHORT[k]} {sigma(v)}" for k, v in b["z"].items())
    side = [f"×{x:.3g}" for x in (c["below"], c["above"]) if x is not None]
    where = (f"between its neighbours {' and '.join(side)}" if len(side) == 2
             else f"at the end of the scan, beside {side[0]}: the least χ² of κ alone may lie beyond it")
    rows = [[names_md(r["name"]), f"×{r['factor']:.3g}", f"{r['chi2']:.1f}", f"{r['p']:.2g}"] for r in c["points"]]
    return "\n".join([
        f"κ alone at the measured points: the χ² of the {c['dof']} targets that are not fits of the same means "
        f"({', '.join(SHORT[k] for k in S.INDEPENDENT)}), with {c['dof']} dof and nothing fitted.", "",
        *T.md(["point", "κ factor", "χ²", "p"], rows), "",
        f"The least is at ×{b['factor']:.3g}, p = {b['p']:.2g}, with {zs}. A finer scan's least χ² lies {where}. "
        "Its p is a lower bound, since the paper's null errors are lower bounds (its nulls come in clusters)."])


def nearest_text(ranked: list[tuple[dict, dict]], is_best) -> str:
    """Which point comes nearest (search.ranked_points), the next one, its largest deviation from the targets it
    measured and those it did not, whether it is `published`'s physics, and its null deviation were the paper's
    nulls as clustered."""
    if not ranked:
        return (f"No search point has measured every target that is not a fit of the same means with "
                f"{S.MIN_AT_NULL_R} avalanches at each R of the null targets yet.")
    near, fit = ranked[0]
    measured = S.deviations(near)
    worst = max(measured.items(), key=lambda kv: abs(kv[1]))
    lacks = [SHORT[k] for k in S.TARGETS if k not in measured]
    text = (f"The points with {S.MIN_AT_NULL_R} avalanches or more at each R of the null targets are ranked by the "
            f"χ² of the {fit['dof']} targets that are not fits of the same means (data sets of one physics pooled). "
            f"{names_md(near['name'])} comes nearest: {fit['chi2']:.1f} on {fit['dof']} dof (p = {fit['p']:.2g}).")
    text += (f" Its largest deviation from any target is {SHORT[worst[0]]}, {sigma(worst[1])}." if not lacks else
             f" Its largest deviation from the targets it measured is {SHORT[worst[0]]}, {sigma(worst[1])}. It did not "
             f"measure {', '.join(lacks)}.")
    if not is_best(near["name"]):
        text += f" It is not the physics of `{BEST}`, which config.yaml names the best point: that preset is behind the data."
    elif near["name"] != BEST:
        text += f" It is the physics of `{BEST}`."
    if len(ranked) > 1:
        text += f" The next is {names_md(ranked[1][0]['name'])}, χ² {ranked[1][1]['chi2']:.1f} (p = {ranked[1][1]['p']:.2g})."
    if extra := clustered_text(near):
        text += " " + extra
    return text


def _interval(x: float, err_ln: float) -> str:
    """A factor and its ±1σ interval in ln."""
    return f"×{x:.2f} ({x * math.exp(-err_ln):.2f}–{x * math.exp(err_ln):.2f})"


def bootstrap_text(boot: dict | None) -> str:
    """The block bootstrap's verdict on each pair of bounded crossings."""
    if boot is None:
        return ""
    rows = []
    for q in boot["pairs"]:
        pair = f"{SHORT[q['a']]} over {SHORT[q['b']]}"
        if not q["replicates"]:
            rows.append([pair, "no replicate gave both crossings", "", "", ""])
            continue
        rows.append([pair, f"×{math.exp(q['ln_ratio']):.2f}", f"×{math.exp(q['low']):.2f}–×{math.exp(q['high']):.2f}",
                     f"{q['replicates']} of {boot['n_boot']}", f"{q['p']:.2g}"])
    return "\n".join([
        "The same without the delta method or independence: a block bootstrap. The points are resampled in blocks "
        "of 10 consecutive avalanches of their runs (the nulls and the sizes at each R from the same blocks). The "
        f"paper's values are drawn within their errors and the lines refitted, {boot['n_boot']} times.", "",
        *T.md(["crossings", "ratio", "68 % of the replicates", "replicates with both", "two-sided p"], rows)])


def crossings_text(k: dict | None, boot: dict | None = None) -> str:
    """Each independent target met by κ alone near the least-χ² point, the crossings together, and the
    block bootstrap's test of whether they differ."""
    if k is None:
        return ""
    c = k["common"]
    rows = []
    for key, x in k["crossings"].items():
        if "failed" in x:
            rows.append([SHORT[key], f"not fitted ({x['failed']})", "", "", ""])
            continue
        where = ("" if x["inside"] else f"extrapolated beyond ×{x['span'][0]:.3g}–×{x['span'][1]:.3g}")
        if not x["resolved"]:
            where = f"a slope within {S.RESOLVED_SLOPE:g} errors of 0, left out"
        rows.append([SHORT[key], _interval(x["x"], x["err_ln"]) if x["resolved"] else "not bounded",
                     f"{x['slope']:.2f} ± {x['slope_err']:.2f}", f"{x['chi2_dof']:.2f}", where])
    head = "\n".join([
        f"Each target met by κ alone, as a power law in κ over the κ points within ×{S.CROSSING_SPAN:g} of the "
        f"least-χ² point ×{k['around']:.3g}. The nulls are fitted by the binomial likelihood of their counts with a "
        "log link, each point's counts widened by its clustering (Pearson χ²/dof). The growth is fitted by least "
        "squares of its ln. Each crossing's ±1σ is by the delta method, scaled by √(χ²/dof) where that exceeds 1.",
        "", *T.md(["target", "κ alone meets it at (±1σ)", "slope", "χ²/dof", "note"], rows), ""])
    if c is None:
        return head + "\nFewer than two crossings are bounded, so none are set against each other."
    used = " and ".join(SHORT[key] for key in k["used"])
    zs = ", ".join(f"{SHORT[key]} {sigma(z)}" for key, z in zip(k["used"], c["z"]))
    if c["p"] < 0.05:
        text = (f"\nThe crossings of {used} disagree: χ² = {c['chi2']:.1f} on {c['dof']} dof about their weighted "
                f"mean in ln κ (p = {c['p']:.2g}; {zs}). So κ alone does not meet them at one factor. That mean, "
                f"{_interval(c['x'], c['err_ln'])} with its error scaled by √(χ²/dof), is a compromise between them.")
    else:
        text = (f"\nThe crossings of {used} agree (χ² = {c['chi2']:.1f} on {c['dof']} dof, p = {c['p']:.2g}): "
                f"κ alone meets them at one factor, {_interval(c['x'], c['err_ln'])}.")
    more = bootstrap_text(boot)
    return head + text + ("\n\n" + more if more else "")


def machines(records: list[dict]) -> dict[float, str]:
    """R -> the CPUs its runs ran on, with their runs' counts ("AMD EPYC ×8")."""
    by_R = {}
    for rec in records:
        by_R.setdefault(round(float(rec["R"]), 2), []).append(rec.get("cpu_model", "unknown"))
    return {R: ", ".join(f"{m} ×{cpus.count(m)}" for m in sorted(set(cpus))) for R, cpus in by_R.items()}


RATE_NOTE = ("The campaign's rate is the core-seconds of each R's runs over their avalanches, on the machines that ran "
             "them (each run's record names its CPU). A simulated second is the same work at one R, so the range of "
             "its runs' core-seconds per simulated second is the spread of the machines' speeds, which a CPU's name "
             "does not fix.")


def speed_ranges(records: list[dict]) -> dict[float, str]:
    """R -> the range over its runs of core-seconds (cgs: s of CPU) per simulated second ("3.41–7.74"): the
    work of a simulated second is the physics', so the spread is the machines' (and a short run's share of
    relaxation in its first segment)."""
    by_R = {}
    for rec in records:
        if rec.get("simulated_time_s", 0) > 0:
            by_R.setdefault(round(float(rec["R"]), 2), []).append(rec["core_seconds"] / rec["simulated_time_s"])
    return {R: f"{min(v):.3g}" if len(v) == 1 else f"{min(v):.3g}–{max(v):.3g}" for R, v in by_R.items()}


def per_R_costs(p: dict) -> list[str]:
    """Per R: the campaign's rate there (postproc.stats.summary: the core-seconds of all ranks of its runs over their
    avalanches), the range of its runs' cost per simulated second and the CPUs those were measured on."""
    rate = {round(float(r.R), 2): r.core_s_per_avalanche for r in summary(p["table"], p["records"]).itertuples()}
    cpus, speeds = machines(p["records"]), speed_ranges(p["records"])
    rows = []
    for r in p["per_R"].itertuples():
        R, cost = round(r.R, 2), rate.get(round(r.R, 2))
        rows.append([f"{r.R:.2f}", f"{cost:.2f}" if cost is not None and math.isfinite(cost) else "–",
                     speeds.get(R, "–"), cpus.get(R, "–")])
    return T.md(["R", "core-s per avalanche", "core-s per simulated s, over its runs", "CPUs (runs)"], rows)


def ledger_table(points: list[dict]) -> list[str]:
    rows = [[f"`{p['name']}`", f"{min(p['R']):.2f}" + (f"–{max(p['R']):.2f}" if max(p["R"]) > min(p["R"]) else ""),
             str(len(p["R"])), str(p["n"]), str(p["runs"]),
             f"{p['core_hours']:.2f}"] for p in points]
    rows.append(["all", "", "", str(sum(p["n"] for p in points)), str(sum(p["runs"] for p in points)),
                 f"{sum(p['core_hours'] for p in points):.2f}"])
    return T.md(["data set", "hole sizes R", "of them", "avalanches", "runs", "core-hours"], rows)


def variants_table(points: dict, raw: dict, names: list[str]) -> list[str]:
    """Each variant's point against its base's, from the tables the points were built from."""
    R = resolve(raw, VARIANTS_BASE)["analysis"]["variants_R"]
    base = points[VARIANTS_BASE]
    rows = [V.base_row(VARIANTS_BASE, base["table"], base["records"], R)]
    for name in names:
        rows.append(V.row(name, points[name]["table"], points[name]["records"], base["table"], R))
    return [f"Each variant against `{VARIANTS_BASE}` at R = {R:.2f} (postproc.stats.variants). Ratio errors are the larger "
            "of the independent and block-bootstrap ones, and ** marks a ratio beyond 2σ.", "", *T.variants(rows)]


def dip(sizes) -> str:
    """Non-null avalanches with s <= max(1, floor(0.1 <s>)) over the geometric law's count at one R, with its error."""
    d = small_s(sizes)
    if not d["n"] or not d["expected"] > 0:
        return "–"
    return f"{d['observed'] / d['expected']:.2f} ± {math.sqrt(d['variance']) / d['expected']:.2f}"


def against_base_cells(points: dict, raw: dict, names: list[str], selected) -> list[dict]:
    """One comparison per R for each data set `selected(cfg)` picks, set against its base at every R both
    hold: the cells of pages.tables.against."""
    out = []
    for n in names:
        base = base_dataset(points, raw, n)
        if points[n].get("moved_on") or not selected(points[n]["cfg"]) or base is None:
            continue
        out += compare_cells(points, n, base)
    return out


def compare_cells(points: dict, n: str, base: str) -> list[dict]:
    """Data set `n` against `base` at every R both hold (postproc.stats.compare)."""
    out = []
    for R in sorted(set(points[n]["R"]) & set(points[base]["R"])):
        c = compare_sets(points[n]["table"], points[base]["table"], R)
        sizes = [points[k]["table"]["size"][np.isclose(points[k]["table"]["R"], R)] for k in (n, base)]
        out.append({"R": f"{R:.2f}", "a": f"`{n}`", "b": f"`{base}`", "n_a": str(c["n_a"]), "n_b": str(c["n_b"]),
                    "ratio": f"{c['ratio']:.3f} ± {c['ratio_err']:.3f}", "ratio_z": c["ratio_sigmas"],
                    "power": f"±{100 * c['detectable_ratio_change_80pct']:.0f} %",
                    "null_a": T.null_cell(c["null_a"]), "null_b": T.null_cell(c["null_b"]), "null_z": c["null_diff_sigmas"],
                    "ad_p": f"{c['anderson_darling_p']:.3f}", "dip_a": dip(sizes[0]), "dip_b": dip(sizes[1])})
    return out


AGAINST_BASE_NOTE = ("Errors are the larger of the independent and block-bootstrap ones (postproc.stats.compare). The power "
                     "is the change of the ratio detected with 80 % probability at 2σ. The small-s count is the "
                     "non-null avalanches with s ≤ 0.1 ⟨s⟩, over the geometric law's count.")


def protocols_table(points: dict, raw: dict, names: list[str]) -> list[str]:
    """Each data set whose jams the local kick breaks against its base (the tap, or the straight kick)."""
    cells = against_base_cells(points, raw, names, lambda cfg: cfg["protocol"]["unjam"] == "local")
    if not cells:
        return []
    return ["Each data set A whose jams are broken by the local kick (`protocol.unjam: local`) against its base B, "
            f"at the R both hold. {AGAINST_BASE_NOTE}", "", *T.against(cells)]


def _value(v) -> str:
    """A config value as config.yaml writes it."""
    return "its default" if v is None else f"{v:g}" if isinstance(v, float) else str(v)


def null_ratio_cell(a: dict, b: dict) -> str:
    """The ratio of two null probabilities (postproc.stats.nulls.null_probability) with its error (independent
    relative errors); where A has no nulls, the bound its 68 % interval gives; where B has none, no ratio."""
    if b["nulls"] == 0:
        return f"no ratio (0 of {b['n']} in the base)"
    if a["nulls"] == 0:
        return f"×< {archstats.binomial(0, a['n'])['upper68'] / b['p']:.2f}"
    r = a["p"] / b["p"]
    return f"×{r:.2f} ± {r * math.hypot(a['err'] / a['p'], b['err'] / b['p']):.2f}"


def second_knobs(points: dict, raw: dict, search: list[str]) -> list[tuple[str, str, str]]:
    """(data set, the knob it moves, its base's data set) for each of the search's data sets that moves one
    knob (search.knobs_moved) on a κ point of the scan: a base that changes only κ, and not the stated physics."""
    out = []
    for n in search:
        p, base = points[n], base_dataset(points, raw, n)
        if p["moved_on"] or base is None or base == STATED or not S.kappa_only(raw, base, points[base]["cfg"]):
            continue
        moved = S.knobs_moved(p["cfg"], points[base]["cfg"])
        if len(moved) == 1 and moved != ["contact.kn"]:
            out.append((n, moved[0], base))
    return out


def second_knob_table(points: dict, raw: dict, search: list[str]) -> list[str]:
    """Each second knob against its κ point at the R both hold, and what it does to the nulls at each R of
    the paper's null targets beside what those targets ask of that κ point."""
    knobs = second_knobs(points, raw, search)
    cells = against_base_cells(points, raw, [n for n, _, _ in knobs], lambda cfg: True)
    if not cells:
        return []
    rows = []
    for n, knob, base in knobs:
        va, vb = (_value(S.config_value(points[k]["cfg"], knob)) for k in (n, base))
        for R, _ in paper.NULL_PROB:
            t = paper.null_target(R)
            a, b = points[n]["nulls"].get(t["R"]), points[base]["nulls"].get(t["R"])
            if a and b:
                ask = dict(t, p=t["value"], nulls=t["value"] * paper.MIN_AVALANCHES, n=paper.MIN_AVALANCHES)
                rows.append([f"`{n}`", f"`{knob}`: {va}, against {vb}", f"{t['R']:g}", null_ratio_cell(a, b),
                             null_ratio_cell(ask, b), T.null_cell(b)])
    out = ["Each point A of the search that moves one knob besides κ, against its κ point B at the R both hold. "
           f"{AGAINST_BASE_NOTE}", "", *T.against(cells)]
    if rows:
        out += ["", "What each knob does to the nulls of its κ point B, beside what the paper's nulls ask of it:", "",
                *T.md(["A", "the knob", "R", "its nulls over B's", "the paper's over B's", "B's null probability"], rows)]
    return out


def engines_cells(points: dict, raw: dict, names: list[str]) -> list[dict]:
    """Each data set run by LAMMPS against its base, run by LIGGGHTS (the same physics in another engine)."""
    return against_base_cells(points, raw, names,
                             lambda cfg: cfg.get("engine", "liggghts") == "lammps" and cfg["protocol"]["unjam"] == "tap")


def engines_table(points: dict, raw: dict, names: list[str]) -> list[str]:
    cells = engines_cells(points, raw, names)
    if not cells:
        return []
    return ["Each data set A run by LAMMPS (`engine: lammps`) against its base B, the same physics run by LIGGGHTS. "
            f"They are set against each other at the R both hold. {AGAINST_BASE_NOTE} The engines agree where the "
            "ratio is within 2σ of 1 and Anderson–Darling does not reject. Agreement is only as strong as the power "
            "says.", "", *T.against(cells)]


def sim_time_per_avalanche(data: Path, preset: str, R: float) -> tuple[float, float, int] | None:
    """Mean simulated time [s] from a jam to the next (tap, flow, quiet time) of a ledger at R, its s.e.
    and count; None without the ledger or that R."""
    if not (Path(data) / preset / "dataset.json").is_file():
        return None
    table, _ = load([Path(data) / preset])
    sub = table[np.isclose(table["R"], R)]
    if len(sub) < 2:
        return None
    d = (sub["end"] - sub["start"]).to_numpy(dtype=float)
    return float(d.mean()), float(d.std(ddof=1) / math.sqrt(len(d))), len(d)


def benchmark_spread(runs: Path) -> str:
    """How far one benchmark run's costs are from another's: over the committed runs (decks.benchmark
    archive_run: runs/<date>_<digest>/table.csv and meta.json), each setting's range of core-seconds per
    simulated second and of its ratio to the straightforward deck's."""
    import json

    import pandas as pd

    found = sorted(runs.glob("*/table.csv"))
    if len(found) < 2:
        return ("Each cost per simulated second is one run's. With fewer than two committed runs of the "
                "benchmark, its spread from one run to the next is not measured.")
    if missing := [str(f.parent) for f in found if not (f.parent / "meta.json").is_file()]:
        raise ValueError(f"benchmark runs without their meta.json: {', '.join(missing)} (decks.benchmark archive_run "
                         "keeps both files)")
    metas = [json.loads((f.parent / "meta.json").read_text()) for f in found]
    costs: dict[str, list[float]] = {}
    ratios: dict[str, list[float]] = {}
    for f in found:
        tab = pd.read_csv(f, keep_default_na=False)
        ok = {r["setting"]: float(r["core_s_per_sim_s"]) for _, r in tab.iterrows() if not r["failed"]}
        for name, c in ok.items():
            costs.setdefault(name, []).append(c)
            if STRAIGHTFORWARD in ok:
                ratios.setdefault(name, []).append(ok[STRAIGHTFORWARD] / c)
    cpus = [m["machine"].split(",")[0] for m in metas]  # the CPU's name, where the run recorded one
    runs_text = "; ".join(f"{m['date']} on {c if c not in ('x86_64', 'aarch64') else 'a CPU it did not name'}"
                          for m, c in zip(metas, cpus))
    spread = [n for n, v in costs.items() if len(v) > 1]
    if not spread:
        return (f"Each cost per simulated second is one run's. No setting is in two of the benchmark's {len(found)} "
                f"committed runs ({runs_text}), so its spread from one run to the next is not measured.")
    rows = [[n, f"{min(costs[n]):.3g}–{max(costs[n]):.3g}", f"×{max(costs[n]) / min(costs[n]):.2f}",
             f"{min(ratios[n]):.2f}–{max(ratios[n]):.2f}" if len(ratios.get(n, [])) > 1 and n != STRAIGHTFORWARD else "–"]
            for n in spread]
    return "\n".join([
        f"Each cost per simulated second is one run's. The benchmark has {len(found)} committed runs ({runs_text}). "
        "Over them, each setting's cost ranged:", "",
        *T.md(["setting", "core-s per simulated s", "max / min", "ratio to the straightforward deck's"], rows)])


def engine_costs(table_csv: Path, data: Path) -> list[str]:
    """The engines' cost tables from the committed benchmark (decks/benchmark.py --engines): each setting's
    core-seconds per simulated second, and per avalanche as that times the simulated time an avalanche takes
    in its preset's ledger at the benchmark's R (its 6 avalanches of nearly exponential sizes alone would give
    the mean to 1/√6 ≈ 41 %), with the ratio to the straightforward LAMMPS deck's."""
    import json

    import pandas as pd

    tab = pd.read_csv(table_csv, keep_default_na=False)
    meta = json.loads((Path(table_csv).parent / "meta.json").read_text())
    R = float(meta["R"])
    ok = tab[tab["failed"] == ""]
    per_av = {}
    for _, r in ok.iterrows():
        t = sim_time_per_avalanche(data, r["preset"], R)
        if t is not None:
            c = float(r["core_s_per_sim_s"])
            per_av[r["setting"]] = (c * t[0], c * t[1], t[2])
    base = ok[ok["setting"] == STRAIGHTFORWARD]
    base_cost = float(base["core_s_per_sim_s"].iloc[0]) if len(base) else None
    base_av = per_av.get(STRAIGHTFORWARD)
    cost, saving = [], []
    for _, r in tab.iterrows():
        if r["failed"]:
            cost.append([r["setting"], f"failed: {r['failed']}", "", "", "", "", ""])
            continue
        c = float(r["core_s_per_sim_s"])
        av = per_av.get(r["setting"])
        spread = (f"{float(r['restitution_pairs_min']):.3f}–{float(r['restitution_pairs_max']):.3f}"
                  if str(r.get("restitution_pairs_min", "")) not in ("", "nan") else "not measured")
        cost.append([r["setting"], f"{float(r['dt_over_tcoll']):.3g}", f"{c:.3g}", f"{float(r['disk_steps_per_s']):.3g}",
                     f"{float(r['mean_s']):.3g} ± {float(r['sem_s']):.2g}", str(int(float(r["avalanches"]))), spread])
        per_sim = f"{base_cost / c:.2f}" if base_cost else "–"
        if base_cost and av and base_av:
            ratio = base_av[0] / av[0]
            fewer = f"{ratio:.2f} ± {ratio * math.hypot(base_av[1] / base_av[0], av[1] / av[0]):.2f}"
        else:
            fewer = "–"
        saving.append([r["setting"], f"{av[0]:.3g} ± {av[1]:.2g}" if av else "–", f"`{r['preset']}`" if av else "–",
                       str(av[2]) if av else "–", fewer, per_sim])
    return [f"Measured {meta['date']} on {meta['machine']}, at R = {R:g}, {meta['avalanches']} avalanches per "
            f"setting, {meta['jobs']} at a time (`snakemake --cores 2 benchmark_engines`; the full table: "
            "[engines/table.md](../engines/table.md)).", "",
            *T.md(["setting", "dt / t_coll", "core-s per simulated s", "disk-steps per core-s", "⟨s⟩ ± s.e.",
                   "avalanches", "head-on ε over disk pairs"], cost), "",
            "Per avalanche, the cost is the core-seconds per simulated second times the simulated time from one jam "
            "to the next. That time is the mean over the preset's ledger at this R. The ± is its standard error "
            f"alone, not the timing's. {benchmark_spread(Path(table_csv).parent / 'runs')}", "",
            *T.md(["setting", "core-s per avalanche", "the ledger timed", "its avalanches",
                   "fewer core-s than the straightforward deck, per avalanche", "per simulated s"], saving)]


def arch_results(data: Path, names: list[str]) -> dict:
    """postproc.stats.archstats of every data set that has runs harvested with their arches."""
    out = {}
    for n in names:
        table, older = load_arches([Path(data) / n])
        if len(archstats.usable(table)):
            out[n] = archstats.analyse(table, older)
    return out


FLOW_FIGURE = f"flow_{STATED}.png"  # in docs/ (postproc.pages --flow-figure)
FLOW_MIN_R = 5  # hole sizes with flow for the page's Beverloo fit: 3 degrees of freedom or more


def flow_results(points: dict, data: Path) -> dict:
    """postproc.stats.beverloo of every data set with FLOW_MIN_R hole sizes or more that have a non-null
    avalanche, fitted over those; each result names the hole sizes left out because all their avalanches
    were null (`all_null`).  A data set it cannot fit gets the reason (str) in place of its result."""
    out = {}
    for n, pt in points.items():
        table = pt["table"]
        key = table["R"].round(6)
        flowing = table.groupby(key)["size"].max() > 0
        if int(flowing.sum()) < FLOW_MIN_R:
            continue
        try:
            res = B.analyse(table[key.isin(flowing.index[flowing])], pt["records"], B.read_physics([Path(data) / n]))
        except B.BeverlooError as exc:
            out[n] = str(exc)
            continue
        left = sorted(float(R) for R in flowing.index[~flowing])
        out[n] = res | {"all_null": [(R, int((key == R).sum())) for R in left]}
    return out


def _left_out(res: dict) -> str:
    return "".join(f" R = {R:.2f} is left out: its {n} avalanches are all null." for R, n in res["all_null"])


def k_text(n: str, res: dict) -> str:
    """The two estimates' k set against each other, and what the flow time keeps of each avalanche."""
    k, (lo, hi) = B.k_spread(res), B.residual_overhead(res)
    slope = res["fit_slope"]
    head = (f"`{n}`: the two estimates' k differ by {k['diff']:+.2f} ± {k['err']:.2f} ({sigma(k['sigmas'])}). The "
            "errors are taken as independent, though both come from the same avalanches")
    if abs(k["sigmas"]) <= MET_SIGMAS:
        return head + f". They agree within {MET_SIGMAS:g}σ."
    kept = (f"Per avalanche, the intercept of duration against s exceeds the {res['protocol']['overhead_subtracted_s']:.4f} s "
            f"subtracted by {lo:.3f}–{hi:.3f} s over R.")
    if lo > 0:
        kept += (" Σs/Στ keeps that time in its flow time. This lowers W most where avalanches are short, at small R, "
                 "and so raises its k. 1/slope is free of any constant overhead.")
    fit_q = (f" Its fit of the law is poor, though (χ²/dof {slope['chi2_dof']:.2f}, p = {slope['p_value']:.2g})."
             if slope["p_value"] < 0.05 else "")
    return f"{head}. {kept}{fit_q}"


def published_text(fitted: dict) -> str:
    """The published values the search confirmed, set against our k; the other sources counted by why
    none of theirs is quoted."""
    quoted = [s for s in B.PUBLISHED if "k_max" in s or not all(s[c] in (None, B.NONE) for c in ("C", "k"))]
    rest = [s for s in B.PUBLISHED if s not in quoted]
    none = sum(all(s[c] == B.NONE for c in ("C", "k")) for s in rest)
    parts = []
    for s in quoted:
        text = f"Published, as a search of stored public pages confirmed it: {s['source']} ({s['dimension']})."
        if "k_max" in s:
            text += f" Its limit is k_max ∼ {s['k_max']:g}."
        if "k_max" in s:
            ours = [r[key]["k"] for r in fitted.values() for key in ("fit", "fit_slope")]
            side = "below" if max(ours) < s["k_max"] else "not below"
            text += (f" Our k ({min(ours):.2f}–{max(ours):.2f} over the data sets and estimates) is {side} that limit. "
                     "It is a bound from another geometry, not a test of ours.")
        parts.append(text)
    return (" ".join(parts) if parts else "No published value could be confirmed.") + (
        f" Of the other {len(rest)} sources, {none} {'has' if none == 1 else 'have'} no such law. The other "
        f"{len(rest) - none} {'has' if len(rest) - none == 1 else 'have'} constants whose values could not be "
        "confirmed, so none is quoted.")


def flow_summary(flows: dict) -> list[str]:
    """The flow rates' method, the two estimates' k set against each other, and the published values the
    search confirmed; pages.tables.flow_fits holds the fits."""
    fitted = {n: r for n, r in flows.items() if not isinstance(r, str)}
    if not fitted:
        return []
    out = ["The flow rate (postproc.stats.beverloo) is fitted by W = C (R − k)^{3/2}. W is the discharge rate during "
           "flow, the tap and the jam test's quiet time subtracted. Two estimates give it: Σs/Στ, and 1/slope of each "
           "avalanche's duration against its size. No constant per-avalanche overhead biases the second. Where "
           "χ²/dof > 1 the constants' errors are multiplied by sqrt(χ²/dof). C_B takes the packing near the opening "
           "in the jams, below the bulk's, so it is an upper bound.", "",
           *T.md(["data set", "R (hole sizes)", "avalanches", "non-null"],
                 [[f"`{n}`", f"{min(R):.1f}–{max(R):.1f} ({len(R)})", str(sum(r["avalanches"] for r in res["per_R"])),
                   str(sum(r["non_null"] for r in res["per_R"]))]
                  for n, res in fitted.items() for R in [[r["R"] for r in res["per_R"]]]])]
    for n, res in fitted.items():
        out.append("\n" + k_text(n, res) + _left_out(res))
    out.append("\n" + published_text(fitted))
    return out


def small_s_line(p: dict) -> str:
    s = p["fits"]["small_s"]["all"]
    return (f"Avalanches with s ≤ {p['fits']['small_s']['fraction']:g} ⟨s⟩ against the exponential (geometric) law's "
            f"count, pooled over R: {s['ratio']:.2f} ± {s['ratio_err']:.2f} ({s['observed']} observed, "
            f"{s['expected']:.1f} expected, {s['n']} avalanches), the paper's \"weak dip for small s\".")

