"""The discharge rate during flow per hole size, fitted by the 2-D Beverloo law W = C (R − k)^{3/2}.

    python -m postproc.stats.beverloo data/fast14 [--json] [--figure F.png] [--phi 0.82]

What the ledger's times are (runfiles/avalanches.py, templates/in.silo.j2).  Avalanche k of a run
has `start` = the time of its `tap` event and `end` = the time of jam k+1.  The deck prints the
`tap` line at the very moment jam k is detected (same `tnow`; after a segment boundary, the `resume`
of the next segment carries that same time), so `start` is the *beginning* of the tap, not its end,
and start(k+1) = end(k) exactly.  Between them the deck runs:
  1. the tap: `tap_steps` steps of dt (the silo wiggles by A sin(2π t/period) for half a period minus
     one step, decks/params.py: tap_steps = round(1/(2 ν dt)) − 1), t_tap = tap_steps·dt;
  2. the discharge, checked every Δ = check_steps·dt: each disk whose centre has fallen below the
     re-injection plane is re-injected and resets t_quiet0 = tnow (templates/inject.in.j2), as
     does the end of the tap;
  3. the jam test, which fires at the first check with v_max < v_jam = v_0/c AND
     tnow − t_quiet0 > c·t_0 (t_0 = sqrt(d_ave/g), c = protocol.jam_c): at least the quiet time
     c·t_0 after the last exit (or after the tap, for a null avalanche).
So `end` is the moment the jam test fires, and it includes the quiet time.

The flow time of an avalanche is  τ = (end − start) − t_tap − ⌈c·t_0⌉_Δ : the tap is subtracted
because the silo is being shaken, not discharging steadily (disks leaving during the tap still count
in s); the quiet time because the deck waits it out after the last exit by construction, and it
waits it in whole checks: the jam test first passes quiet_checks = floor(c t0/Δ) + 1 checks after
the last re-injection, ⌈c·t_0⌉_Δ = quiet_checks·Δ (c·t_0 = 0.18061 s, 80 Δ = 0.18129 s for fast14:
0.7 ms more than c·t_0).  What τ still holds, and is not subtracted: the start of the flow (the arch
breaking, the disks accelerating), the fall from the opening to the re-injection plane and the next
check (≤ Δ), and any time v_max stays above v_jam after the quiet window (the packing settling).
These are a near constant per avalanche, which biases W = Σs/Στ low where avalanches are short
(small R).  An estimate free of any constant overhead is the slope of (end − start) against s at
each R: W_slope = 1/slope (OLS), reported beside W with its intercept (the whole per-avalanche
overhead, to compare with the t_tap + ⌈c·t_0⌉_Δ subtracted) and fitted the same way.

Per R, over its non-null avalanches:  W = Σ s / Σ τ  [disks/s], the error from a bootstrap over
runs (seeds) when the R has ≥ 2 runs, else over blocks of BLOCK consecutive avalanches of its run;
the block-bootstrap error is reported as well.  With 2 runs the run bootstrap has a single degree
of freedom and can come out far too small, so the fit is weighted with the larger of the two.

The fit:  W = C (R − k)^{3/2}, weighted least squares (scipy curve_fit, absolute σ), C in disks/s,
k in d_ave, with their standard errors, correlation and χ²/dof.  Conventions of the constant:
  * dimensionless: W = C' sqrt(g/d_ave) (R − k)^{3/2},  C' = C / sqrt(g/d_ave)  (g, d_ave of the
    data set's physics, cgs);
  * the 2-D Beverloo law as usually written, for the mass per unit time of a monolayer of areal
    density ρ_s (g/cm², `disks.density`) and bulk packing fraction φ:
        W_mass = C_B ρ_b sqrt(g) (D − k d)^{3/2},  ρ_b = φ ρ_s,  D = R d_ave,  d = d_ave;
    a disk has mass m = ρ_s π d_ave²/4, so W = W_mass/m = C_B φ (4/π) sqrt(g/d_ave) (R − k)^{3/2},
    i.e. C_B φ = (π/4) C'  and  C_B = π C' / (4 φ).  φ is not in the ledger: C_B φ needs none;
    C_B is given for --phi, or else for the jam-weighted packing near the opening in the records
    (postproc.frames.packing), which is lower than the bulk packing (it includes the hole under the arch),
    so that C_B is an upper bound.  (The mean disk mass exceeds m by < 1 % for the polydispersity
    used, delta_d/d_ave = 0.1.)

The published values printed beside ours are only those a search of stored public pages confirmed
(PUBLISHED); where a source's numbers could not be confirmed it is listed with its law and 'not
confirmed'.
"""

from __future__ import annotations

import math
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from decks.params import derive
from runfiles.atomic import replace_with
from settings.config import with_defaults

from postproc.base.bootstrap import resampled_sums, units
from postproc.base.formatting import emit, ledgers_command, pm
from postproc.storage.ledger import DATASET_FILE, LedgerError, dataset_record, load

BLOCK = 10          # avalanches per block of the block bootstrap (as postproc.stats.compare)
N_BOOT = 4000
BOOT_SEED = 1
MIN_R = 3           # two parameters: at least one degree of freedom

EXPONENT = 1.5      # the 2-D Beverloo exponent


class BeverlooError(ValueError):
    """The table cannot give a flow rate per R, or a fit."""


# ------------------------------------------------------------------ the protocol's times

@dataclass(frozen=True)
class Protocol:
    """The times of the protocol that enter an avalanche's duration (cgs), from a data set's physics.

    dt, tap_steps and check_steps are decks.params' own (`derive`), the numbers the deck was written with."""

    d_ave: float
    gravity: float
    jam_c: float
    t0: float            # sqrt(d_ave / g)
    quiet_time: float    # c t0: the jam test's quiet time after the last exit
    dt: float
    tap_steps: int
    tap_time: float      # tap_steps dt: the duration of the tap (0 for unjam local: the kick is instantaneous)
    check_time: float    # Δ = check_steps dt: the interval between checks
    quiet_checks: int    # the first check after the last exit at which tnow − t_quiet0 > c t0
    quiet_window: float  # quiet_checks Δ: c t0 rounded up to whole checks, as the deck waits it
    density: float       # areal density of the disks [g/cm²]

    @classmethod
    def from_physics(cls, physics: dict, R: float) -> "Protocol":
        """The protocol's times as decks.params derives them for a data set's physics at hole size R."""
        cfg = with_defaults({**physics, "sweep": {}, "output": {}})
        p = derive(dict(cfg, preset=""), R, 1)
        d, g, c = p.d_ave, p.gravity, p.jam_c
        t0 = math.sqrt(d / g)
        check_time = p.check_steps * p.dt
        quiet_checks = int(math.floor(c * t0 / check_time)) + 1  # the test is strict: tnow − t_quiet0 > c t0
        return cls(d_ave=d, gravity=g, jam_c=c, t0=t0, quiet_time=c * t0, dt=p.dt, tap_steps=p.tap_steps,
                   tap_time=0.0 if p.unjam == "local" else p.tap_steps * p.dt, check_time=check_time, quiet_checks=quiet_checks,
                   quiet_window=quiet_checks * check_time, density=float(cfg["disks"]["density"]))

    @property
    def overhead(self) -> float:
        """What is subtracted from each avalanche's duration: the tap and the quiet time (as waited)."""
        return self.tap_time + self.quiet_window

    @property
    def rate_unit(self) -> float:
        """sqrt(g/d_ave) [1/s]: the unit of the dimensionless rate."""
        return math.sqrt(self.gravity / self.d_ave)


def read_physics(ledgers) -> dict:
    """The `physics` of the data sets' dataset.json (all the same, or an error)."""
    out = None
    for folder in map(Path, ledgers):
        physics = dataset_record(folder).get("physics")
        if not isinstance(physics, dict):
            raise LedgerError(f"{folder / DATASET_FILE}: no readable `physics`")
        if out is not None and physics != out:
            raise LedgerError(f"{folder}: another physics than {ledgers[0]}: the flow rates would mix them")
        out = physics
    if out is None:
        raise LedgerError("no ledger given")
    return out


def flow_times(table: pd.DataFrame, proto: Protocol) -> pd.Series:
    """τ = end − start − t_tap − ⌈c t0⌉_Δ of each avalanche [s] (see the module's docstring)."""
    return (table["end"] - table["start"]) - proto.overhead


# ------------------------------------------------------------------ the rate at one R

def _units(sub: pd.DataFrame, proto: Protocol, by: str) -> np.ndarray:
    """Per resampling unit (a run, or a block of BLOCK consecutive avalanches of a run), the sums
    over its non-null avalanches: n, Σs, Στ, Σs², Σs·T (T = end − start), ΣT."""
    rows = []
    for ch in units(sub, None if by == "runs" else BLOCK):
        f = ch[ch["size"] > 0]
        s = f["size"].to_numpy(float)
        T = (f["end"] - f["start"]).to_numpy(float)
        rows.append((len(f), s.sum(), (T - proto.overhead).sum(), (s * s).sum(), (s * T).sum(), T.sum()))
    return np.array(rows, dtype=float)


def _rate(u: np.ndarray) -> np.ndarray:
    """W = Σs/Στ of summed units (rows of _units, or bootstrap sums along axis -1 of shape (..., 6))."""
    return u[..., 1] / u[..., 2]


def _slope_rate(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(1/slope, intercept) of the OLS line T = a + s/W_slope from summed units."""
    n, sx, sxx, sxy, sy = u[..., 0], u[..., 1], u[..., 3], u[..., 4], u[..., 5]
    den = n * sxx - sx ** 2
    slope = (n * sxy - sx * sy) / np.where(den > 0, den, np.nan)
    return 1.0 / slope, (sy - slope * sx) / n


def _boot(per_unit: np.ndarray, rng) -> tuple[float, float]:
    """Bootstrap standard deviations of W and W_slope, resampling the units (rows of _units)."""
    sums, = resampled_sums(rng, N_BOOT, per_unit)
    ok = (sums[:, 0] > 0) & (sums[:, 2] > 0)
    w = _rate(sums[ok])
    ws = _slope_rate(sums[ok])[0]
    ws = ws[np.isfinite(ws)]
    sd = lambda a: float(np.std(a, ddof=1)) if len(a) > 1 else float("nan")  # noqa: E731
    return sd(w), sd(ws)


def _with_tap_and_quiet(flow: pd.DataFrame) -> float:
    """Σs / Σ(end − start) of non-null avalanches [disks/s]."""
    return float(flow["size"].sum() / (flow["end"] - flow["start"]).sum())


def rate_with_tap_and_quiet(sub: pd.DataFrame, n_boot: int = 2000, seed: int = 1) -> tuple[float, float]:
    """Σs / Σ(end − start) over the non-null avalanches of one R [disks/s]: the discharge rate with each
    avalanche's tap and quiet time left in (rate_at's W subtracts them), and its error from a bootstrap
    over runs (NaN with one run)."""
    flow = sub[sub["size"] > 0]
    rate = _with_tap_and_quiet(flow)
    by_run = flow.assign(duration=flow["end"] - flow["start"]).groupby("seed").agg(s=("size", "sum"), t=("duration", "sum"))
    if len(by_run) < 2:
        return rate, float("nan")
    s, t = resampled_sums(np.random.default_rng(seed), n_boot, by_run["s"].to_numpy(), by_run["t"].to_numpy())
    return rate, float(np.std(s / t, ddof=1))


def rate_at(sub: pd.DataFrame, proto: Protocol) -> dict:
    """The discharge rate during flow at one R (the rows of one R of an avalanche table)."""
    R = float(sub["R"].iloc[0])
    flow = sub[sub["size"] > 0]
    if flow.empty:
        raise BeverlooError(f"R = {R:.2f}: no non-null avalanche ({len(sub)} avalanches, all null): no flow rate")
    tau = flow_times(flow, proto)
    if (tau <= 0).any():
        bad = flow[tau <= 0].iloc[0]
        raise BeverlooError(
            f"R = {R:.2f}, seed {bad.seed}, avalanche {bad['index']}: end − start = {bad.end - bad.start:.4g} s is not "
            f"longer than the tap and the quiet time ({proto.overhead:.4g} s): the table is not of this physics")
    nulls = sub[sub["size"] == 0]
    # a null avalanche has no flow: what it lasts beyond the subtraction is the settling after the tap
    null_excess = float(flow_times(nulls, proto).mean()) if len(nulls) else float("nan")
    total = _units(sub, proto, "runs").sum(axis=0)
    W = float(_rate(total))
    W_slope, intercept = (float(v) for v in _slope_rate(total))
    runs = int(sub["seed"].nunique())
    rng = np.random.default_rng(BOOT_SEED)
    err_runs, slope_err_runs = _boot(_units(sub, proto, "runs"), rng) if runs >= 2 else (float("nan"),) * 2
    err_blocks, slope_err_blocks = _boot(_units(sub, proto, "blocks"), rng)
    err = err_runs if runs >= 2 else err_blocks
    fit_err = max(e for e in (err_runs, err_blocks) if math.isfinite(e))
    fit_slope_err = max(e for e in (slope_err_runs, slope_err_blocks) if math.isfinite(e))
    return {"R": R, "avalanches": int(len(sub)), "non_null": int(len(flow)), "runs": runs,
            "disks": int(flow["size"].sum()), "flow_time_s": float(tau.sum()),
            "W": W, "err": err, "err_kind": "runs" if runs >= 2 else f"blocks of {BLOCK}",
            "err_runs": err_runs, "err_blocks": err_blocks, "fit_err": fit_err,
            "W_with_tap_and_quiet": _with_tap_and_quiet(flow),
            "W_slope": W_slope, "W_slope_err": fit_slope_err, "overhead_intercept_s": intercept,
            "nulls": int(len(sub) - len(flow)), "null_excess_s": null_excess}


def rates(table: pd.DataFrame, proto: Protocol) -> list[dict]:
    """rate_at for every R of the table, in increasing R; at least MIN_R of them."""
    key = table["R"].round(6)
    out = [rate_at(table[key == R], proto) for R in sorted(key.unique())]
    if len(out) < MIN_R:
        listed = ", ".join(f"{r['R']:.2f}" for r in out)
        raise BeverlooError(f"{len(out)} hole size(s) ({listed}): the fit of C and k needs at least {MIN_R}")
    return out


# ------------------------------------------------------------------ the fit

def beverloo(R, C, k):
    """W = C (R − k)^{3/2} (0 for R ≤ k)."""
    x = np.clip(np.asarray(R, dtype=float) - k, 0.0, None)
    return C * x ** EXPONENT


def fit(R, W, err) -> dict:
    """Weighted least squares of W = C (R − k)^{3/2}: C, k, their standard errors, their correlation, χ²,
    dof, χ²/dof and its p-value.  The errors are those of the points' absolute σ, multiplied by
    err_scale = sqrt(χ²/dof) where χ²/dof > 1 (the scatter then exceeds the points' errors, and the
    absolute ones would understate the constants'); C_err_abs and k_err_abs keep the unscaled ones."""
    from scipy import optimize, stats

    R, W, err = (np.asarray(a, dtype=float) for a in (R, W, err))
    if len(R) < MIN_R:
        raise BeverlooError(f"{len(R)} points: the fit of C and k needs at least {MIN_R}")
    if not (np.all(np.isfinite(err)) and np.all(err > 0)):
        raise BeverlooError("every point needs a finite, positive error to be weighted")
    # start from the straight line W^{2/3} = C^{2/3} (R − k)
    a, b = np.polyfit(R, W ** (1 / EXPONENT), 1)
    p0 = (a ** EXPONENT, min(-b / a, R.min() - 0.05)) if a > 0 else (W.max(), 0.0)
    (C, k), cov = optimize.curve_fit(beverloo, R, W, p0=p0, sigma=err, absolute_sigma=True,
                                     bounds=([0.0, -np.inf], [np.inf, R.min() - 1e-9]), maxfev=20000)
    resid = (W - beverloo(R, C, k)) / err
    chi2, dof = float(resid @ resid), len(R) - 2
    C_abs, k_abs = (float(math.sqrt(v)) for v in np.diag(cov))
    scale = math.sqrt(max(1.0, chi2 / dof))  # dof >= 1: MIN_R points or more
    return {"C": float(C), "C_err": C_abs * scale, "k": float(k), "k_err": k_abs * scale,
            "C_err_abs": C_abs, "k_err_abs": k_abs, "err_scale": scale,
            "corr_Ck": float(cov[0, 1] / (C_abs * k_abs)) if C_abs > 0 and k_abs > 0 else float("nan"),
            "chi2": chi2, "dof": dof, "chi2_dof": chi2 / dof, "p_value": float(stats.chi2.sf(chi2, dof))}


def conventions(f: dict, proto: Protocol, phi: float | None, phi_source: str) -> dict:
    """C' = C/sqrt(g/d_ave), C_B φ = (π/4) C', and C_B at φ (see the module's docstring)."""
    u = proto.rate_unit
    Cp, Cp_err = f["C"] / u, f["C_err"] / u
    out = {"sqrt_g_over_d": u, "C_prime": Cp, "C_prime_err": Cp_err,
           "CB_phi": math.pi / 4 * Cp, "CB_phi_err": math.pi / 4 * Cp_err,
           "phi": phi, "phi_source": phi_source, "CB": float("nan"), "CB_err": float("nan")}
    if phi is not None and phi > 0:
        out["CB"], out["CB_err"] = math.pi * Cp / (4 * phi), math.pi * Cp_err / (4 * phi)
    return out


def records_packing(records) -> float | None:
    """The jam-weighted packing near the opening over the records that hold it (postproc.frames.packing)."""
    have = [r["orifice_packing"] for r in records if r.get("orifice_packing", {}).get("jams", 0) > 0]
    if not have:
        return None
    n = np.array([h["jams"] for h in have], dtype=float)
    return float(np.sum(n * np.array([h["mean"] for h in have])) / n.sum())


# ------------------------------------------------------------------ published values

NONE = "none"  # the source's law has no such constant (None: it has one, whose value could not be confirmed)

PUBLISHED = [
    {"source": "W. A. Beverloo, H. A. Leniger, J. van de Velde, 'The flow of granular solids through orifices', "
               "Chem. Eng. Sci. 15, 260-269 (1961)",
     "dimension": "3-D (circular orifice)", "law": "W_mass = C ρ_b sqrt(g) (D − k d)^{5/2}",
     "C": None, "k": None,
     "note": "the law and the meaning of C (discharge coefficient) and k (shape coefficient, an effective "
             "'empty annulus' of k d) confirmed (Mankoc et al. 2007, introduction); their numerical values "
             "were not confirmed by the search: not quoted"},
    {"source": "C. Mankoc, A. Janda, R. Arévalo, J. M. Pastor, I. Zuriguel, A. Garcimartín, D. Maza, 'The flow rate "
               "of granular materials through an orifice', Granular Matter 9, 407 (2007), doi:10.1007/s10035-007-0062-2, "
               "arXiv:0707.4550",
     "dimension": "3-D and 2-D (experiments and simulations)",
     "law": "Beverloo's law holds only over a small range of openings; a new law for all sizes",
     "C": None, "k": None,
     "note": "for contrast (3-D) and 2-D data; its fitted constants were not confirmed by the search: not quoted"},
    {"source": "A. Janda, I. Zuriguel, D. Maza, 'Flow rate of particles through apertures obtained from "
               "self-similar density and velocity profiles', Phys. Rev. Lett. 108, 248001 (2012)",
     "dimension": "2-D silo", "law": "W ∝ φ(D) sqrt(g) D^{3/2}, φ(D) with an exponential correction (no k)",
     "C": None, "k": NONE,
     "note": "cited as 'Janda et al. (2012)' / 'Janda's formula' by later 2-D work found; the paper's values were "
             "not confirmed by the search: not quoted"},
    {"source": "I. Zuriguel, A. Garcimartín, D. Maza, L. A. Pugnaloni, J. M. Pastor, 'Jamming during the discharge "
               "of granular matter from a silo', Phys. Rev. E 71, 051303 (2005)",
     "dimension": "2-D and 3-D", "law": "jamming statistics (avalanche sizes), not a flow-rate fit",
     "C": NONE, "k": NONE, "note": "no flow-rate law"},
    {"source": "Y. Cheng, J. D. Treado, B. F. Lonial, P. Habdas, E. R. Weeks, M. D. Shattuck, C. S. O'Hern, "
               "'Hopper flows of deformable particles', Soft Matter 18, 8071-8086 (2022), doi:10.1039/d2sm01079h",
     "dimension": "2-D and 3-D simulations (hoppers)",
     "law": "Q ∝ (w/σ_avg − k)^β, β = d − 1/2 (3/2 in 2-D) when friction dominates the dissipation",
     "C": None, "k": None, "k_max": 3.5,
     "note": "abstract: k grows with particle stiffness until k ∼ k_max in the hard-particle limit, k_max ∼ 3.5 "
             "(larger when viscous drag dominates the dissipation than when friction does); hoppers of deformable "
             "particles, k in mean particle diameters, as our k"},
]


# ------------------------------------------------------------------ the command

def analyse(table: pd.DataFrame, records: list[dict], physics: dict, phi: float | None = None) -> dict:
    proto = Protocol.from_physics(physics, float(table["R"].min()))
    per_R = rates(table, proto)
    R = [r["R"] for r in per_R]
    f = fit(R, [r["W"] for r in per_R], [r["fit_err"] for r in per_R])
    fs = fit(R, [r["W_slope"] for r in per_R], [r["W_slope_err"] for r in per_R])
    if phi is None:
        phi, source = records_packing(records), "packing near the opening in the jams (records; below the bulk: C_B an upper bound)"
    else:
        source = "--phi"
    return {"protocol": asdict(proto) | {"overhead_subtracted_s": proto.overhead}, "per_R": per_R,
            "fit": f | conventions(f, proto, phi, source),
            "fit_slope": fs | conventions(fs, proto, phi, source),
            "published": PUBLISHED}


def rates_lines(res: dict) -> list[str]:
    """The flow time's subtraction and the table of the rate per R."""
    p = res["protocol"]
    out = [f"Flow time per avalanche = end − start − t_tap − c t0 (in whole checks) = end − start − {p['tap_time']:.5f} s − "
           f"{p['quiet_window']:.5f} s (t0 = {p['t0']:.5f} s, c = {p['jam_c']:g}, c t0 = {p['quiet_time']:.5f} s = "
           f"{p['quiet_time'] / p['check_time']:.2f} checks of {p['check_time']:.5f} s, waited {p['quiet_checks']})", "",
           "| R | avalanches (non-null, runs) | disks | W [disks/s] | errors: runs, blocks | W incl. tap+quiet | "
           "W_slope [disks/s] | overhead intercept [s] | nulls: excess [s] |", "|---|---|---|---|---|---|---|---|---|"]
    for r in res["per_R"]:
        runs = "–" if not math.isfinite(r["err_runs"]) else f"{r['err_runs']:.1f}"
        out.append(f"| {r['R']:.2f} | {r['avalanches']} ({r['non_null']}, {r['runs']}) | {r['disks']} | "
                   f"{pm(r['W'], r['fit_err'], 1)} | {runs}, {r['err_blocks']:.1f} | {r['W_with_tap_and_quiet']:.1f} | "
                   f"{pm(r['W_slope'], r['W_slope_err'], 1)} | {r['overhead_intercept_s']:.3f} | "
                   f"{r['nulls']}: {'' if not math.isfinite(r['null_excess_s']) else format(r['null_excess_s'], '.3f')} |")
    out.append(f"\nW's error is the larger of the bootstrap over runs and over blocks of {BLOCK} avalanches (a bootstrap "
               "over 2 runs has one degree of freedom). Subtracted per avalanche: "
               f"{p['overhead_subtracted_s']:.4f} s; the intercept of duration against s "
               "is the whole overhead, the nulls' excess what a null avalanche lasts beyond the subtraction.")
    return out


FIT_HEAD = ["| rate | C [disks/s] | k [d_ave] | corr(C,k) | χ²/dof (p) | C' = C/sqrt(g/d) | C_B φ = πC'/4 | C_B (φ) |",
            "|---|---|---|---|---|---|---|---|"]
ESTIMATES = (("W = Σs/Στ", "fit"), ("W_slope", "fit_slope"))


def fit_row(name: str, f: dict) -> str:
    """One fit's cells, from `rate` on (FIT_HEAD's columns)."""
    cb = "n/a" if not math.isfinite(f["CB"]) else f"{pm(f['CB'], f['CB_err'], 3)} (φ = {f['phi']:.3f})"
    scaled = "" if f["err_scale"] == 1.0 else f"; errors × {f['err_scale']:.2f}"
    return (f"| {name} | {pm(f['C'], f['C_err'], 1)} | {pm(f['k'], f['k_err'], 2)} | {f['corr_Ck']:+.3f} | "
            f"{f['chi2']:.1f}/{f['dof']} = {f['chi2_dof']:.2f} ({f['p_value']:.2g}{scaled}) | "
            f"{pm(f['C_prime'], f['C_prime_err'], 3)} | "
            f"{pm(f['CB_phi'], f['CB_phi_err'], 3)} | {cb} |")


def fits_lines(res: dict) -> list[str]:
    """The two estimates' fits by W = C (R − k)^{3/2}."""
    out = ["W = C (R − k)^{3/2}, weighted by the larger of the run and block errors; where χ²/dof > 1 the "
           "constants' errors are multiplied by sqrt(χ²/dof):", "", *FIT_HEAD,
           *(fit_row(name, res[key]) for name, key in ESTIMATES)]
    if math.isfinite(res["fit"]["CB"]):
        out.append(f"\nφ for C_B: {res['fit']['phi_source']}.")
    return out


def published_lines(published=PUBLISHED) -> list[str]:
    """The published laws and values, only what the search confirmed."""
    out = ["Published (only what the search confirmed):", "", "| source | dimension | law | C | k | note |",
           "|---|---|---|---|---|---|"]
    for s in published:
        k = constant(s["k"]) if "k_max" not in s else f"k_max ∼ {s['k_max']:g}"
        out.append(f"| {s['source']} | {s['dimension']} | {s['law']} | {constant(s['C'])} | {k} | {s['note']} |")
    return out


def constant(value) -> str:
    """A published constant's cell: its value, 'none' (the law has none) or 'not confirmed'."""
    return "not confirmed" if value is None else value if isinstance(value, str) else f"{value:g}"


def k_spread(res: dict) -> dict:
    """The two estimates' k against each other: their difference, its error from each k's error as fit()
    gives it, combined as if the two were independent (they come from the same avalanches), and the
    difference in σ."""
    a, b = res["fit"], res["fit_slope"]
    diff, err = a["k"] - b["k"], math.hypot(a["k_err"], b["k_err"])
    return {"diff": diff, "err": err, "sigmas": diff / err if err > 0 else float("nan")}


def residual_overhead(res: dict) -> tuple[float, float]:
    """The least and largest, over R, of what each avalanche's duration keeps beyond the subtraction: the
    intercept of duration against s less the tap and quiet time subtracted [s]."""
    left = [r["overhead_intercept_s"] - res["protocol"]["overhead_subtracted_s"] for r in res["per_R"]]
    return min(left), max(left)


def markdown(res: dict) -> str:
    return "\n".join([*rates_lines(res), "", *fits_lines(res), "", *published_lines(res["published"])])


def figure(res: dict, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    per = res["per_R"]
    R = np.array([r["R"] for r in per])
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    grid = np.linspace(R.min() - 0.3, R.max() + 0.1, 200)
    for key, err, f, colour, label in (("W", "fit_err", res["fit"], "C0", "Σs / Σ(flow time)"),
                                       ("W_slope", "W_slope_err", res["fit_slope"], "C1", "1 / slope of duration vs s")):
        ax.errorbar(R, [r[key] for r in per], yerr=[r[err] for r in per], fmt="o", ms=4, capsize=3, color=colour,
                    label=label)
        ax.plot(grid, beverloo(grid, f["C"], f["k"]), "-", color=colour, lw=1,
                label=f"C (R − k)$^{{3/2}}$: C = {f['C']:.1f} ± {f['C_err']:.1f} /s, k = {f['k']:.2f} ± {f['k_err']:.2f}, "
                      f"χ²/dof = {f['chi2_dof']:.2f}")
    ax.set_xlabel("R = d_h / d_ave")
    ax.set_ylabel("discharge rate during flow [disks/s]")
    ax.set_title("Flow rate and the 2-D Beverloo law")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    replace_with(path, lambda tmp: fig.savefig(tmp, dpi=120))
    plt.close(fig)


def main(argv=None) -> int:
    ap = ledgers_command(__doc__, figure="W against R with the fits")
    ap.add_argument("--phi", type=float, default=None, help="bulk 2-D packing fraction for C_B (default: the records')")
    args = ap.parse_args(argv)
    try:
        table, records = load([Path(x) for x in args.ledgers])
        res = analyse(table, records, read_physics(args.ledgers), args.phi)
    except (LedgerError, BeverlooError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return emit(_finite_or_none(res) if args.json else res, args.json, markdown, figure, args.figure)


def _finite_or_none(value):
    """The result with NaN and infinities as null, so that --json prints strict JSON."""
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite_or_none(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


if __name__ == "__main__":
    sys.exit(main())
