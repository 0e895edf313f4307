"""The search for the paper's numbers: each data set's targets and its deviations from the paper, and
what the points that change only κ say about one factor on the stiffness ratio κ d_ave/(m g).

- `point` gathers one data set's quantities, with the physics its ledger records (`dataset_config`),
  or `pooled` those of several data sets of one physics (`physics_of`);
  `targets_of` sets each against postproc.base.paper's targets, in σ (the paper's error and ours combined).
- The κ scan: the points whose physics is `fast14`'s with only κ (and the overlap guards) changed,
  data sets of the same κ pooled into one point.  From them:
  - `kappa_scan`: the factor where the growth of ⟨s⟩ crosses the paper's (a power law in κ, postproc.stats.models);
  - `kappa_windows`: where each target is met within MET_SIGMAS, its deviation interpolated linearly in
    ln κ between neighbouring points (a model of the scan between its points, not a measurement);
  - `kappa_chi2`: at each measured point, the χ² of the targets that do not share their data's means
    (INDEPENDENT), and the point of least χ² between its neighbours.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from decks.params import wall_friction
from decks.provenance import is_guard, physics_hash, physics_record
from settings.config import PHYSICS_SECTIONS, STATED, deep_merge, resolve, with_defaults

from postproc.base import paper
from postproc.base.binomial import binomial_error
from postproc.stats.compare import block_mean_error, block_replicates, null_clustering
from postproc.stats.models import common_crossing, crossing_of_log_binomial, crossing_of_power_law, paper_shape
from postproc.stats.models import compare as fit_models
from postproc.stats.nulls import null_probability_at
from postproc.stats.statistics import per_R
from postproc.storage.ledger import DATASET_FILE, LedgerError, dataset_record, differing_keys, load

MET_SIGMAS = 2.0   # a target is met within 2σ (the paper's error and ours combined)
TARGETS = ("null_3.4", "null_4.4", "growth", "R_0_10", "shape")  # the targets with a deviation in σ
# the targets that are not fits of the same per-R means: R_0 and the shape are fitted to the ⟨s⟩(R) that
# the growth is the ratio of (over three R, R_0's slope is nearly the growth itself)
INDEPENDENT = ("null_3.4", "null_4.4", "growth")
MIN_AT_NULL_R = 150  # avalanches at each R of the null targets before a point can be the nearest one
FULL_PER_R = 300     # avalanches at each of the paper's R before the answer on the best point is final


def unjamming(cfg: dict) -> str:
    """How a data set's jams are broken, as the targets table names it."""
    pr = cfg["protocol"]
    if pr["unjam"] == "local":
        return f"local kick, ±{pr['local_spread']:g}°" if pr.get("local_spread", 0) > 0 else "local kick"
    return f"tap ({pr['tap_moves']})"


# ---------------------------------------------------------------- one data set's numbers

def _fnum(v) -> float:
    return float(v) if v is not None else float("nan")


def point_of(name: str, table: pd.DataFrame, records: list, cfg: dict) -> dict:
    """The targets' quantities of one avalanche table: per-R statistics, nulls at every R (binomial or
    block-bootstrap error, the larger), the clustering of nulls, the growth of ⟨s⟩ over paper.GROWTH_R, the fits."""
    st = per_R(table)
    out = {"name": name, "n": int(st["n"].sum()), "runs": len(records),
           "core_hours": sum(r["core_seconds"] for r in records) / 3600.0,
           "R": [float(r) for r in st["R"]], "per_R": st, "table": table, "records": records, "cfg": cfg,
           "kn": cfg["contact"]["kn"], "wall_friction": wall_friction(cfg["contact"]), "unjamming": unjamming(cfg), "nulls": {}, "means": {}}
    for R in st["R"]:
        sub = table[np.isclose(table["R"], R)]
        row = st[np.isclose(st["R"], R)].iloc[0]
        out["nulls"][round(float(R), 2)] = null_probability_at(sub)
        out["means"][round(float(R), 2)] = (float(row["mean"]), max(_fnum(row["sem"]), block_mean_error(sub)))
    near = table[np.isclose(table["R"], paper.CLUSTERING_R)]
    if len(near):
        out["clustering"] = null_clustering(near)
    a, b = paper.GROWTH_R
    if a in out["means"] and b in out["means"]:
        (ma, ea), (mb, eb) = out["means"][a], out["means"][b]
        out["growth"] = {"value": mb / ma, "err_ln": math.hypot(ea / ma, eb / mb)}
    if len(st) >= 3:
        with np.errstate(all="ignore"):
            out["fits"] = fit_models(table, st)
        out["paper_shape"] = paper_shape(st["R"], st["mean"], st["sem"])
    return out


def dataset_config(raw: dict, ledger: Path) -> tuple[dict, bool]:
    """(the run config of a ledger folder, whether its preset has moved on): the preset its dataset.json
    records, as `raw` resolves it; or, when that preset now renders other physics than the data set's
    hash (or is gone from the config), the preset (or `fast14`) with the data set's recorded physics in
    its place, and True."""
    return _config_of_record(raw, dataset_record(ledger), ledger)


def _config_of_record(raw: dict, ds: dict, ledger: Path) -> tuple[dict, bool]:
    """`dataset_config` of the dataset.json `ds` of a ledger folder, read already."""
    missing = [k for k in ("preset", "physics_hash", "liggghts_version", "physics") if k not in ds]
    if missing:
        raise LedgerError(f"{Path(ledger) / DATASET_FILE}: no {', '.join(missing)}")
    known = ds["preset"] in (raw.get("presets") or {})
    cfg = resolve(raw, ds["preset"] if known else STATED)
    if known and physics_hash(cfg, ds["liggghts_version"]) == ds["physics_hash"]:
        return cfg, False
    recorded = with_defaults({k: v for k, v in ds["physics"].items() if k in PHYSICS_SECTIONS})
    return deep_merge(cfg, recorded), True


PAPER_KEYS = ("fits", "paper_shape")  # the fits over R, which the paper's numbers are over its range alone


def in_paper_range(table: pd.DataFrame) -> pd.DataFrame:
    """The avalanches at or below the paper's largest hole size (R_RANGE): its numbers are fits over its
    range, and the runs past it are the subject of postproc.stats.predictions and postproc.pages.verdict."""
    return table[paper.in_range(table["R"])]


def point(name: str, data: Path, raw: dict) -> dict:
    """`point_of` the ledger data/<name>, with the physics its dataset.json records (`dataset_config`),
    and the preset that dataset.json names (`preset`).  Its counts, costs and per-R quantities hold every
    R; its fits (PAPER_KEYS) the paper's range alone (`in_paper_range`)."""
    ledger = Path(data) / name
    table, records = load([ledger])
    ds = dataset_record(ledger)
    cfg, moved_on = _config_of_record(raw, ds, ledger)
    return dict(paper_range_point(name, table, records, cfg), moved_on=moved_on, preset=ds["preset"])


def paper_range_point(name: str, table: pd.DataFrame, records: list, cfg: dict) -> dict:
    """`point_of` every avalanche, with the fits (PAPER_KEYS) of the paper's range alone."""
    out = point_of(name, table, records, cfg)
    inside = in_paper_range(table)
    if len(inside) < len(table):
        targets = point_of(name, inside, records, cfg)
        for key in PAPER_KEYS:
            out.pop(key, None)
            if key in targets:
                out[key] = targets[key]
    return out


def physics_of(p: dict) -> str:
    """A point's physics hash (one per data set, which the ledger's check makes sure of)."""
    return p["records"][0]["physics_hash"]


def of_physics_of(raw: dict, preset: str, points: dict[str, dict]) -> set[str]:
    """The names of the points whose physics the preset renders, with the engine version line their runs
    recorded (so that no engine is run, and another build of it does not change the answer); the preset is
    hashed once per version line."""
    cfg, hashes = resolve(raw, preset), {}
    out = set()
    for name, p in points.items():
        version = p["records"][0]["liggghts_version"]
        if version not in hashes:
            hashes[version] = physics_hash(cfg, version)
        if hashes[version] == physics_of(p):
            out.add(name)
    return out


def by_physics(points: list[dict]) -> list[list[dict]]:
    """The points grouped by physics (`physics_of`), in the order of each group's first point."""
    groups = {}
    for p in points:
        groups.setdefault(physics_of(p), []).append(p)
    return list(groups.values())


def one_per_physics(points: list[dict]) -> list[dict]:
    """The points with the data sets of each physics pooled into one (`pooled`): one candidate per physics,
    so that no physics gets a chance per data set."""
    return [pooled(ps) for ps in by_physics(points)]


def pooled(points: list[dict]) -> dict:
    """One point of several data sets of one physics: their tables joined (runs keep their seeds)."""
    if len(points) == 1:
        return points[0]
    table = pd.concat([p["table"] for p in points], ignore_index=True)
    return paper_range_point(" + ".join(p["name"] for p in points), table, [r for p in points for r in p["records"]],
                             points[0]["cfg"])


def z(ours: float, ours_err: float, target: float, target_err: float) -> float:
    den = math.hypot(ours_err, target_err)
    return (ours - target) / den if den > 0 else float("nan")


def null_z(nl: dict, t: dict, widen: float = 1.0) -> float:
    """The deviation of a null probability (nulls.null_probability) from the paper's target `t`, whose
    error is multiplied by `widen`.  Our error is taken no smaller than the target's own binomial error at
    our count (a score test), so that 0 nulls of n, whose binomial error is 0, is not infinitely far."""
    err = max(nl["err"], binomial_error(t["value"], nl["n"]))
    return z(nl["p"], err, t["value"], t["err"] * widen)


def targets_of(p: dict) -> dict:
    """Each target's value, error and deviation from the paper in σ (paper's and ours combined)."""
    out = {}
    for R in (r for r, _ in paper.NULL_PROB):
        t = paper.null_target(R)
        if R in p["nulls"]:
            nl = p["nulls"][R]
            out[f"null_{R:g}"] = {"value": nl["p"], "err": nl["err"], "count": f"{nl['nulls']} of {nl['n']}",
                                  "nulls": nl, "z": null_z(nl, t)}
    if "clustering" in p:
        out["clustering"] = p["clustering"]
    if "growth" in p:
        g, t = p["growth"], paper.growth_target()
        out["growth"] = {"value": g["value"], "err": g["value"] * g["err_ln"],
                         "z": z(math.log(g["value"]), g["err_ln"], math.log(t["value"]), t["err_ln"])}
    if "fits" in p:
        ex = p["fits"]["models"]["exponential"]["wls"]
        if "params" in ex:
            t = paper.r0_target()
            out["R_0_10"] = {"value": ex["params"]["R_0_10"], "err": ex["errors"]["R_0_10"],
                             "z": z(ex["params"]["R_0_10"], ex["errors"]["R_0_10"], t["value"], t["err"])}
        ps = p["paper_shape"]
        if "chi2_dof" in ps and ps["dof"] > 0:
            # its deviation as the one-sided normal quantile of its p (0 for a fit better than the median)
            out["shape"] = {"value": ps["chi2_dof"], "dof": ps["dof"], "p": ps["p_value"],
                            "z": max(0.0, float(stats.norm.isf(ps["p_value"])))}
    return out


def clustered_null_deviation(p: dict) -> tuple[float, float] | None:
    """(clustering factor, deviation) of the null target at paper.CLUSTERING_R, the small opening where the
    paper finds its nulls correlated, with the error we give the paper's nulls (binomial from its 1000
    avalanches) multiplied by the point's own clustering factor: its null error over its binomial one, both at
    its own p (nulls.null_probability takes the larger of the binomial and block-bootstrap errors, so the
    factor is never below 1).  A sensitivity, not a target: the paper gives no null errors.  None when the
    point has no nulls there."""
    nl = p["nulls"].get(paper.CLUSTERING_R)
    if not nl or nl["err_binomial"] <= 0:
        return None
    factor = nl["err"] / nl["err_binomial"]
    return factor, null_z(nl, paper.null_target(paper.CLUSTERING_R), factor)


def deviations(p: dict) -> dict:
    """Target key -> signed deviation in σ of every target in TARGETS that a point measured (finite)."""
    t = targets_of(p)
    return {k: t[k]["z"] for k in TARGETS if k in t and math.isfinite(t[k]["z"])}


def misses(p: dict) -> dict:
    """Target key -> signed deviation in σ of every target a point measured and missed (beyond MET_SIGMAS)."""
    return {k: z for k, z in deviations(p).items() if abs(z) > MET_SIGMAS}


def independent_chi2(p: dict) -> dict | None:
    """The χ² of a point's INDEPENDENT targets: {"z": target key -> deviation in σ, "chi2": Σ z², "dof": as
    many as the targets (nothing is fitted at a measured point), "p": its p}; None where the point did not
    measure them all."""
    d = deviations(p)
    if not all(k in d for k in INDEPENDENT):
        return None
    zs = {k: d[k] for k in INDEPENDENT}
    c2 = float(sum(v ** 2 for v in zs.values()))
    return {"z": zs, "chi2": c2, "dof": len(INDEPENDENT), "p": float(stats.chi2.sf(c2, len(INDEPENDENT)))}


def ranked_points(points: list[dict]) -> list[tuple[dict, dict]]:
    """(point, its independent_chi2), least χ² first, of the points that measured every INDEPENDENT target with
    MIN_AT_NULL_R avalanches or more at each R of the null targets (so that a point's large errors alone do
    not bring it near); the first is the nearest point.  The rule kappa_chi2 ranks the κ points by.  Not the
    largest |deviation| over all TARGETS: R_0 and the fixed power law are fits of the same means as the
    growth, over whichever R a point ran, so their σ shrink with its R and counts, and their largest would
    rank a point that ran fewer R (looser errors at the same value) ahead of one that ran them all."""
    rows = []
    for p in points:
        fit = independent_chi2(p)
        counted = all(p["nulls"].get(R, {}).get("n", 0) >= MIN_AT_NULL_R for R, _ in paper.NULL_PROB)
        if counted and fit is not None:
            rows.append((p, fit))
    return sorted(rows, key=lambda r: r[1]["chi2"])


# ---------------------------------------------------------------- κ alone

def knobs_moved(a: dict, b: dict) -> list[str]:
    """The dotted physics keys in which two run configs differ, the guards that check a run
    (decks.provenance.GUARDS: not physics) left out."""
    return [k for k in differing_keys(physics_record(a), physics_record(b)) if not is_guard(k)]


def config_value(cfg: dict, dotted: str):
    """The value of a dotted key of a run config ('contact.wall_friction'), as its physics record holds it."""
    v = physics_record(cfg)
    for k in dotted.split("."):
        v = v[k]
    return v


def kappa_only(raw: dict, name: str, cfg: dict | None = None) -> bool:
    """Is the data set's physics (`cfg`, by default its preset's) `fast14`'s with only κ (and the overlap
    guards) changed?"""
    return set(knobs_moved(cfg or resolve(raw, name), resolve(raw, STATED))) <= {"contact.kn"}


def kappa_points(points: list[dict], raw: dict) -> list[dict]:
    """The κ-only points, ascending in κ, the data sets of one κ pooled into one point."""
    by_kn = {}
    for p in points:
        if kappa_only(raw, p["name"], p.get("cfg")):
            by_kn.setdefault(p["kn"], []).append(p)
    return [pooled(by_kn[kn]) for kn in sorted(by_kn)]


def kappa_series(kpoints: list[dict], kn_paper: float) -> dict:
    """Target -> (factors, deviations) over the κ points that measured it, for targets measured at two or more."""
    out = {}
    for key in TARGETS:
        xz = [(p["kn"] / kn_paper, d[key]) for p in kpoints for d in [deviations(p)] if key in d]
        if len(xz) >= 2:
            out[key] = ([x for x, _ in xz], [v for _, v in xz])
    return out


def kappa_scan(kpoints: list[dict], kn_paper: float) -> dict | None:
    """The growth target met by κ alone: ln growth against ln(κ/κ_paper) over the κ points, and the factor on
    the stiffness ratio where it crosses the paper's growth (postproc.stats.models)."""
    use = [p for p in kpoints if "growth" in p]
    if len(use) < 2:
        return None
    t = paper.growth_target()
    out = crossing_of_power_law([p["kn"] / kn_paper for p in use], [p["growth"]["value"] for p in use],
                                [p["growth"]["err_ln"] for p in use], t["value"], t["err_ln"])
    out["names"] = [p["name"] for p in use]
    return out


def met_windows(x, zs, limit: float = MET_SIGMAS) -> list[tuple[float, float]]:
    """Where a target is met within `limit`σ between measured points: the deviation z interpolated
    linearly in ln x between neighbours, as [(lo, hi)] in x, touching intervals merged.  x must be
    strictly ascending and z finite; a point alone that meets it is an interval of zero width."""
    lx, zs = np.log(np.asarray(x, float)), np.asarray(zs, float)
    if not np.all(np.isfinite(zs)) or not np.all(np.diff(lx) > 0):
        raise ValueError("met_windows needs finite deviations at strictly ascending x")
    out = []
    for i in range(len(lx)):
        if i + 1 < len(lx):
            a, b, za, zb = lx[i], lx[i + 1], zs[i], zs[i + 1]
            # z(t) = za + (zb - za) t on t in [0, 1]; -limit <= z(t) <= limit
            lo, hi = 0.0, 1.0
            dz = zb - za
            if dz == 0:
                if abs(za) > limit:
                    continue
            else:
                t1, t2 = sorted(((-limit - za) / dz, (limit - za) / dz))
                lo, hi = max(lo, t1), min(hi, t2)
                if lo > hi:
                    continue
            seg = (a + lo * (b - a), a + hi * (b - a))
        elif len(lx) == 1 and abs(zs[0]) <= limit:
            seg = (lx[0], lx[0])
        else:
            continue
        if out and seg[0] <= out[-1][1] + 1e-12:
            out[-1] = (out[-1][0], max(out[-1][1], seg[1]))
        else:
            out.append(seg)
    return [(math.exp(a), math.exp(b)) for a, b in out]


def intersect_windows(a: list[tuple[float, float]], b: list[tuple[float, float]]) -> list[tuple[float, float]]:
    out = []
    for lo1, hi1 in a:
        for lo2, hi2 in b:
            lo, hi = max(lo1, lo2), min(hi1, hi2)
            if lo <= hi:
                out.append((lo, hi))
    return out


def kappa_windows(kpoints: list[dict], kn_paper: float) -> dict | None:
    """Per target, the factors on the paper's stiffness ratio at which the κ points meet it within MET_SIGMAS
    (met_windows), and where all are met at once, over the range on which every target was measured."""
    series = kappa_series(kpoints, kn_paper)
    if not series:
        return None
    per = {k: met_windows(xs, zs) for k, (xs, zs) in series.items()}
    ranges = {k: (xs[0], xs[-1]) for k, (xs, _) in series.items()}
    lo, hi = max(r[0] for r in ranges.values()), min(r[1] for r in ranges.values())
    common = [(lo, hi)] if lo < hi else []
    for w in per.values():
        common = intersect_windows(common, w)
    return {"per_target": per, "ranges": ranges, "all": common, "common_range": (lo, hi),
            "names": [p["name"] for p in kpoints]}


def kappa_chi2(kpoints: list[dict], kn_paper: float) -> dict | None:
    """At each κ point that measured every target in INDEPENDENT: χ² = Σ z² and its p over as many dof
    (no parameter is fitted at a measured point), and the point of least χ² with its neighbours in κ,
    between which the least χ² of a finer scan would lie."""
    rows = []
    for p in kpoints:
        if (fit := independent_chi2(p)) is not None:
            rows.append({"name": p["name"], "factor": p["kn"] / kn_paper, **fit})
    if len(rows) < 2:
        return None
    i = min(range(len(rows)), key=lambda j: rows[j]["chi2"])
    return {"points": rows, "best": rows[i], "dof": rows[i]["dof"],
            "below": rows[i - 1]["factor"] if i > 0 else None,
            "above": rows[i + 1]["factor"] if i + 1 < len(rows) else None}


CROSSING_SPAN = 2.0  # the κ points within this factor of the least-χ² point (kappa_chi2) give the crossings
RESOLVED_SLOPE = 2.0  # a crossing enters the common factor only if its slope is this many errors from 0


def measured(p: dict, key: str) -> bool:
    """Whether a point measured one of the INDEPENDENT targets (a null target with or without nulls)."""
    return "growth" in p if key == "growth" else float(key.removeprefix("null_")) in p["nulls"]


def null_counts(p: dict, key: str) -> tuple[int, int, float | None] | None:
    """(nulls, avalanches, dispersion) of a null target at a point, None where that R was not run; the
    dispersion is the square of the point's null error over its binomial one (clustered nulls), at least 1,
    and None where it has no nulls (no binomial error to set the block one against)."""
    nl = p["nulls"].get(float(key.removeprefix("null_")))
    if not nl:
        return None
    phi = max(1.0, (nl["err"] / nl["err_binomial"]) ** 2) if nl["err_binomial"] > 0 else None
    return nl["nulls"], nl["n"], phi


def crossing_of(key: str, xs: list[float], pts: list[dict], target: float, target_err: float,
                nulls: list[float] | None = None, ys: list[float] | None = None) -> dict:
    """One INDEPENDENT target's crossing over points at factors xs: the nulls by the binomial fit with a log
    link (their counts, or the counts `nulls` of a resample; a point without nulls takes the median
    dispersion of the others, since its own cannot be measured and 1 would weight it above them), the
    growth by least squares of its ln (its values, or `ys`).  ValueError where the fit has no crossing."""
    if key == "growth":
        return crossing_of_power_law(xs, ys if ys is not None else [p["growth"]["value"] for p in pts],
                                     [p["growth"]["err_ln"] for p in pts], target, target_err)
    counts = [null_counts(p, key) for p in pts]
    known = [f for _, _, f in counts if f is not None]
    fill = float(np.median(known)) if known else 1.0
    return crossing_of_log_binomial(xs, nulls if nulls is not None else [k for k, _, _ in counts],
                                    [n for _, n, _ in counts], [fill if f is None else f for _, _, f in counts],
                                    target, target_err)


def target_of(key: str) -> tuple[float, float]:
    """(the paper's value, the error of its ln) of one of the INDEPENDENT targets."""
    if key == "growth":
        t = paper.growth_target()
        return t["value"], t["err_ln"]
    t = paper.null_target(float(key.removeprefix("null_")))
    return t["value"], t["err"] / t["value"]


def kappa_crossings(kpoints: list[dict], kn_paper: float) -> dict | None:
    """κ alone, each INDEPENDENT target met by itself: a power law in κ/κ_paper over the κ points within
    CROSSING_SPAN of the least-χ² point (crossing_of: the nulls' counts by a binomial fit with a log link, the
    growth by least squares of its ln), and its crossing of the paper's value (postproc.stats.models), marked
    `resolved` (its slope RESOLVED_SLOPE errors from 0) and `inside` the points' span or not; then the
    crossings whose slopes are resolved together, their weighted mean and whether they agree
    (common_crossing; None with fewer than two).  None with fewer than three points for a target."""
    c = kappa_chi2(kpoints, kn_paper)
    if c is None:
        return None
    x0 = c["best"]["factor"]
    near = [p for p in kpoints if x0 / CROSSING_SPAN <= p["kn"] / kn_paper <= x0 * CROSSING_SPAN]
    crossings = {}
    for key in INDEPENDENT:
        pts = [p for p in near if measured(p, key)]
        if len(pts) < 3:
            return None
        xs = [p["kn"] / kn_paper for p in pts]
        try:
            k = crossing_of(key, xs, pts, *target_of(key))
        except ValueError as e:  # counts that separate, or none at all: the target is named, not fitted
            crossings[key] = {"failed": str(e), "resolved": False, "inside": False, "span": (min(xs), max(xs))}
            continue
        # a slope within RESOLVED_SLOPE errors of 0 puts no bound on the crossing that the delta method can give
        k["resolved"] = abs(k["slope"]) >= RESOLVED_SLOPE * k["slope_err"]
        k["inside"] = min(xs) <= k["x"] <= max(xs)  # else extrapolated beyond the points
        k["span"] = (min(xs), max(xs))
        crossings[key] = k
    use = [key for key, k in crossings.items() if k["resolved"]]
    common = (common_crossing([crossings[key]["x"] for key in use], [crossings[key]["err_ln"] for key in use])
              if len(use) >= 2 else None)
    return {"crossings": crossings, "common": common, "used": use, "names": [p["name"] for p in near], "around": x0}


CROSSING_BOOT = 2000  # block-bootstrap replicates of the crossings


def crossings_bootstrap(k: dict, kpoints: list[dict], kn_paper: float, n_boot: int = CROSSING_BOOT,
                        seed: int = 1) -> dict | None:
    """Whether the bounded crossings of kappa_crossings differ, without the delta method or independence:
    every point of the crossings is resampled in blocks of consecutive avalanches of its runs at each R of
    paper.GROWTH_R (the nulls and the sizes from the same blocks), each target's line refitted with the
    points' own weights, the paper's values drawn within their errors, and the crossings found again.
    Per pair of crossings: ln of their ratio as measured, the replicates' central 68 % of it (a line whose
    slope a replicate makes small throws its crossing far, so no standard deviation), and the two-sided p
    of the ratio's sign (twice the replicates' smaller tail about 1; 1/replicates at least).  A replicate
    whose fit has no crossing (its counts separate) is left out: `replicates` counts those kept, and the
    page names how many of n_boot were lost.  None without two bounded crossings."""
    if k is None or len(k["used"]) < 2:
        return None
    rng = np.random.default_rng(seed)
    pts = [p for p in kpoints if p["name"] in k["names"]]
    reps = {}
    for p in pts:
        for R in paper.GROWTH_R:
            sub = p["table"][np.isclose(p["table"]["R"], R)]
            reps[p["name"], R] = block_replicates(sub, rng, n_boot) if len(sub) else None
    draws = {key: np.log(target_of(key)[0]) + target_of(key)[1] * rng.standard_normal(n_boot) for key in k["used"]}
    found = {key: np.full(n_boot, np.nan) for key in k["used"]}
    use = {key: [p for p in pts if measured(p, key)] for key in k["used"]}
    xs = {key: [p["kn"] / kn_paper for p in use[key]] for key in k["used"]}
    ns = {key: [null_counts(p, key)[1] for p in use[key]] for key in k["used"] if key != "growth"}
    for b in range(n_boot):
        for key in k["used"]:
            if key == "growth":
                kw = {"ys": [reps[p["name"], paper.GROWTH_R[1]][1][b] / reps[p["name"], paper.GROWTH_R[0]][1][b]
                             for p in use[key]]}
            else:
                R = float(key.removeprefix("null_"))
                kw = {"nulls": [reps[p["name"], R][0][b] * n for p, n in zip(use[key], ns[key])]}
            try:
                lx = crossing_of(key, xs[key], use[key], math.exp(draws[key][b]), 0.0, **kw)["ln_x"]
            except ValueError:  # a resample whose counts separate or hold no nulls: counted, and named on the page
                continue
            found[key][b] = lx
    pairs = []
    for i, a in enumerate(k["used"]):
        for c in k["used"][i + 1:]:
            d = found[a] - found[c]
            d = d[np.isfinite(d)]
            obs = k["crossings"][a]["ln_x"] - k["crossings"][c]["ln_x"]
            tail = min(np.mean(d <= 0), np.mean(d >= 0)) if len(d) else float("nan")
            lo, hi = np.quantile(d, [0.1587, 0.8413]) if len(d) else (float("nan"), float("nan"))
            pairs.append({"a": a, "b": c, "ln_ratio": obs, "low": float(lo), "high": float(hi),
                          "tail": float(tail), "p": max(2.0 * tail, 1.0 / max(len(d), 1)) if len(d) else float("nan"),
                          "replicates": int(len(d))})
    return {"pairs": pairs, "n_boot": n_boot}

