"""One knob scanned: ⟨s⟩ at one R against the value of a physics parameter, over the variant data sets
that change only that parameter from their base (e.g. κ: does ⟨s⟩ converge as the disks stiffen?).

    python -m postproc.stats.scan --knob contact.kn --R 3.6 --base data/fast data/fast_kn4e5 data/fast_kn1.3e6 ... \
        [--json] [--figure F]

The knob's value of each data set is read from its ledger's dataset.json (`physics`, the resolved
config the physics hash was made from, with the schema's defaults for keys that did not exist when
it was written).  A data set joins the scan when its physics differs from
the base's in the knob alone; the guards (`protocol.max_*`: bounds that stop a run, not physics) and
the keys given with `--allow` may differ too.  The others are listed as left out, with the keys in
which they differ (with fewer than two points the scan says so and fits nothing).  For each point, with its counts: ⟨s⟩ (non-null) ± s.e. (the larger of the
independent and the block-bootstrap error, as postproc.stats.compare) and the null probability.  Then,
with x the knob's value:
- the local exponents d ln⟨s⟩ / d ln x between neighbouring values, each ± its error (independent
  data sets; two neighbouring exponents share a point, so they are correlated);
- a power law ⟨s⟩ = A x^α over all points (weighted least squares in ln⟨s⟩), α ± its error, and its
  χ²/dof with the p-value: a small p says that one exponent does not describe the scan (e.g. ⟨s⟩
  levels off);
- with four points or more, a levelling off ⟨s⟩ = s_∞ + C x^−β (weighted least squares in ⟨s⟩):
  s_∞ and β with their errors and the fit's χ²/dof;
- the last exponent against the first, in σ (independent when they share no point): a convergence
  shows as a last exponent nearer 0.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from scipy import stats

from decks.provenance import is_guard
from runfiles.figure import save_figure
from settings.config import with_defaults

from postproc.base.formatting import emit, refuses
from postproc.stats.compare import block_mean_error
from postproc.stats.statistics import per_R
from postproc.stats.variants import against_base_command
from postproc.storage.ledger import DATASET_FILE, LedgerError, dataset_record, has_runs, load


def flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out


def physics_of(folder) -> dict:
    rec = dataset_record(folder)
    if not isinstance(rec.get("physics"), dict):
        raise LedgerError(f"{Path(folder) / DATASET_FILE}: no readable `physics`")
    return flatten(with_defaults(rec["physics"]))


def differing(a: dict, b: dict) -> list[str]:
    return sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k) and not is_guard(k))


def point(name: str, table, value: float, R: float) -> dict | None:
    sub = table[np.isclose(table["R"], R)]
    if sub.empty:
        return None
    row = per_R(sub).iloc[0]
    return {"data_set": name, "value": float(value), "avalanches": int(row["n"]), "runs": int(row["n_runs"]),
            "nonnull": int(row["n_nonnull"]), "mean": float(row["mean"]),
            "sem": max(float(row["sem"]), block_mean_error(sub)), "null": float(row["null_prob"])}


def fit_power_law(points: list[dict]) -> dict:
    """⟨s⟩ = A x^α, weighted least squares in ln⟨s⟩ (σ = s.e./⟨s⟩)."""
    x = np.log([p["value"] for p in points])
    y = np.log([p["mean"] for p in points])
    w = 1.0 / np.array([p["sem"] / p["mean"] for p in points]) ** 2
    X = np.column_stack([np.ones_like(x), x])
    cov = np.linalg.inv(X.T @ (w[:, None] * X))
    a, alpha = cov @ (X.T @ (w * y))
    chi2 = float(np.sum(w * (y - a - alpha * x) ** 2))
    dof = len(points) - 2
    return {"alpha": float(alpha), "alpha_err": float(math.sqrt(cov[1, 1])), "A": float(math.exp(a)),
            "chi2": chi2, "dof": dof, "p": float(stats.chi2.sf(chi2, dof)) if dof > 0 else float("nan")}


def fit_plateau(points: list[dict]) -> dict | None:
    """⟨s⟩ = s_∞ + C x^−β (β > 0: ⟨s⟩ levels off at s_∞ as x grows), weighted least squares in ⟨s⟩;
    None if the fit does not converge."""
    from scipy.optimize import curve_fit

    x = np.array([p["value"] for p in points])
    y, e = np.array([p["mean"] for p in points]), np.array([p["sem"] for p in points])
    x0 = float(np.exp(np.mean(np.log(x))))  # scale x for conditioning

    def f(x, s_inf, c, beta):
        return s_inf + c * (x / x0) ** (-beta)
    try:
        th, cov = curve_fit(f, x, y, p0=[0.5 * y.min(), y[0] - 0.5 * y.min(), 1.0], sigma=e, absolute_sigma=True,
                            bounds=([0.0, -np.inf, 1e-3], [np.inf, np.inf, 10.0]), maxfev=20000)
    except (RuntimeError, ValueError):
        return None
    chi2 = float(np.sum(((y - f(x, *th)) / e) ** 2))
    dof = len(points) - 3
    err = np.sqrt(np.diag(cov))
    return {"s_inf": float(th[0]), "s_inf_err": float(err[0]), "beta": float(th[2]), "beta_err": float(err[2]),
            "chi2": chi2, "dof": dof, "p": float(stats.chi2.sf(chi2, dof)) if dof > 0 else float("nan"),
            "c": float(th[1]), "x0": x0}


def local_exponents(points: list[dict]) -> list[dict]:
    out = []
    for p, q in zip(points, points[1:]):
        dx = math.log(q["value"] / p["value"])
        err = math.hypot(p["sem"] / p["mean"], q["sem"] / q["mean"]) / abs(dx)
        out.append({"from": p["value"], "to": q["value"], "exponent": math.log(q["mean"] / p["mean"]) / dx, "err": err})
    return out


def scan_sets(knob: str, sets: list[dict], R: float, allow=()) -> dict:
    """The scan over data sets {"name", "physics" (flat), "table"}, the first being the base; a set
    whose table is None is left out as having no runs."""
    base = sets[0]
    if knob not in base["physics"]:
        raise LedgerError(f"the base {base['name']}'s physics has no {knob} (keys: {', '.join(sorted(base['physics']))})")
    pts, left_out = [], []
    for i, d in enumerate(sets):
        if d["table"] is None:
            left_out.append({"data_set": d["name"], "why": "no runs yet"})
            continue
        other = [k for k in differing(d["physics"], base["physics"]) if k != knob and k not in allow]
        if other or knob not in d["physics"]:
            left_out.append({"data_set": d["name"], "why": f"differs in {', '.join(other) or knob + ' (missing)'}"})
            continue
        if not isinstance(d["physics"][knob], (int, float)) or d["physics"][knob] <= 0:
            left_out.append({"data_set": d["name"], "why": f"{knob} = {d['physics'][knob]!r} (the scan is in ln {knob})"})
            continue
        if i > 0 and d["physics"][knob] == base["physics"][knob]:
            left_out.append({"data_set": d["name"], "why": f"{knob} is the base's"})
            continue
        p = point(d["name"], d["table"], d["physics"][knob], R)
        if p is None:
            left_out.append({"data_set": d["name"], "why": f"no avalanches at R = {R:.2f}"})
        else:
            pts.append(p)
    pts.sort(key=lambda p: p["value"])
    out = {"knob": knob, "R": R, "base": base["name"], "points": pts, "left_out": left_out,
           "local_exponents": local_exponents(pts), "power_law": fit_power_law(pts) if len(pts) >= 3 else None,
           "plateau": fit_plateau(pts) if len(pts) >= 4 else None}
    le = out["local_exponents"]
    if len(le) >= 2:
        first, last = le[0], le[-1]
        out["last_vs_first_sigmas"] = (last["exponent"] - first["exponent"]) / math.hypot(first["err"], last["err"])
        out["last_and_first_share_a_point"] = len(le) < 3
    return out


def scan(knob: str, base, variants, R: float, allow=()) -> dict:
    """The scan over ledger folders (the base first)."""
    sets = []
    for folder in [base, *variants]:
        runs = has_runs(folder)
        sets.append({"name": Path(folder).name, "physics": physics_of(folder) if runs else {},
                     "table": load([folder])[0] if runs else None})
    if sets[0]["table"] is None:
        raise LedgerError(f"the base {base} has no runs")
    return scan_sets(knob, sets, R, allow)


def markdown(res: dict) -> str:
    lines = [f"**{res['knob']}** at R = {res['R']:.2f} (base `{res['base']}`)", "",
             f"| {res['knob']} | data set | avalanches (runs) | ⟨s⟩ ± s.e. | null prob. |", "|---|---|---|---|---|"]
    for p in res["points"]:
        lines.append(f"| {p['value']:.4g} | {p['data_set']} | {p['avalanches']} ({p['runs']}) | "
                     f"{p['mean']:.1f} ± {p['sem']:.1f} | {p['null']:.3f} |")
    if len(res["points"]) < 2:
        lines += ["", f"{len(res['points'])} data set(s) with avalanches here: a scan needs 2 (nothing fitted)"]
    else:
        lines += ["", "local exponents d ln⟨s⟩ / d ln x: " + "; ".join(
            f"{e['from']:.3g} → {e['to']:.3g}: {e['exponent']:+.2f} ± {e['err']:.2f}" for e in res["local_exponents"])]
    if res["power_law"]:
        f = res["power_law"]
        lines.append(f"power law ⟨s⟩ ∝ x^α: α = {f['alpha']:+.3f} ± {f['alpha_err']:.3f}, "
                     f"χ²/dof = {f['chi2']:.2f}/{f['dof']} (p = {f['p']:.2g})")
    if res.get("plateau"):
        f = res["plateau"]
        lines.append(f"levelling off, ⟨s⟩ = s_∞ + C x^−β: s_∞ = {f['s_inf']:.1f} ± {f['s_inf_err']:.1f}, "
                     f"β = {f['beta']:.2f} ± {f['beta_err']:.2f}, χ²/dof = {f['chi2']:.2f}/{f['dof']} (p = {f['p']:.2g})")
    if "last_vs_first_sigmas" in res:
        lines.append(f"last exponent against the first: {res['last_vs_first_sigmas']:+.1f} σ"
                     + (" (they share a point)" if res["last_and_first_share_a_point"] else ""))
    if res["left_out"]:
        lines.append("left out: " + "; ".join(f"{o['data_set']} ({o['why']})" for o in res["left_out"]))
    return "\n".join(lines)


def figure(res: dict, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FormatStrFormatter, NullFormatter

    pts = res["points"]
    x = np.array([p["value"] for p in pts] or [1.0])
    fig, ax = plt.subplots(figsize=(6, 4.2))
    ax.errorbar(x, [p["mean"] for p in pts], yerr=[p["sem"] for p in pts], fmt="o", capsize=3, label="ledger (±1 s.e.)")
    for p in pts:
        ax.annotate(f"{p['avalanches']}", (p["value"], p["mean"]), textcoords="offset points", xytext=(6, 4), fontsize=8)
    b = next(p for p in pts if p["data_set"] == res["base"]) if any(p["data_set"] == res["base"] for p in pts) else None
    if b:
        ax.plot([b["value"]], [b["mean"]], "s", mfc="none", ms=12, color="k", label=f"base ({res['base']})")
    if res["power_law"]:
        f = res["power_law"]
        xs = np.geomspace(x.min(), x.max(), 50)
        ax.plot(xs, f["A"] * xs ** f["alpha"], "--", lw=1,
                label=f"⟨s⟩ ∝ x^{f['alpha']:.2f}, χ²/dof {f['chi2']:.1f}/{f['dof']}")
    if res.get("plateau"):
        f = res["plateau"]
        xs = np.geomspace(x.min(), x.max(), 50)
        ax.plot(xs, f["s_inf"] + f["c"] * (xs / f["x0"]) ** (-f["beta"]), "-", lw=1,
                label=f"s_∞ + C x^−β: s_∞ = {f['s_inf']:.1f} ± {f['s_inf_err']:.1f}, χ²/dof {f['chi2']:.1f}/{f['dof']}")
        ax.axhline(f["s_inf"], color="0.5", ls=":", lw=1)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.xaxis.set_minor_formatter(NullFormatter())
    for f in (ax.yaxis.set_major_formatter, ax.yaxis.set_minor_formatter):
        f(FormatStrFormatter("%g"))
    ax.set_xlabel(res["knob"])
    ax.set_ylabel(f"⟨s⟩ at R = {res['R']:.2f}")
    ax.set_title(f"⟨s⟩ against {res['knob']} (one knob, the rest as the base)")
    if len(pts) < 2:
        ax.text(0.5, 0.5, f"{len(pts)} data set(s): a scan needs 2", transform=ax.transAxes, ha="center")
    ax.legend(fontsize=8)
    save_figure(fig, path)


@refuses(LedgerError)
def main(argv=None) -> int:
    ap = against_base_command(__doc__, "variant ledger folders (data/<preset>); those that change more are left out",
                              "⟨s⟩ against the knob")
    ap.add_argument("--knob", required=True, help="the physics key scanned, dotted (contact.kn, disks.n)")
    ap.add_argument("--allow", action="append", default=[], help="a key that may differ as well (repeatable)")
    args = ap.parse_args(argv)
    res = scan(args.knob, args.base, args.variants, args.R, tuple(args.allow))
    return emit(res, args.json, markdown, figure, args.figure)


if __name__ == "__main__":
    sys.exit(main())
