"""The paper's published numbers (G. Pérez, "Statistics of Jamming in the discharge of a 2-D silo"),
in one place: its range of hole sizes, its two fits of ⟨s⟩(R) and its null-avalanche probabilities.

The exponential's R_0 = 0.768 is in base 10, ⟨s⟩ = s0 10^(R/R_0): the paper's own power law grows
⟨s⟩ by (3.3/2.2)^8.16 = 27 from R = 3.4 to 4.5, and only 10^(1.1/0.768) = 27 agrees with that.
The paper gives no s0 for either fit, so only ratios of ⟨s⟩ follow from it.
"""

from __future__ import annotations

import math

import numpy as np

from postproc.base.binomial import binomial_error

R_RANGE = np.round(np.arange(3.4, 4.55, 0.1), 2)  # R = 3.4 ... 4.5 in steps of 0.1 (hole / d_ave)
R_MAX = float(R_RANGE.max())  # the paper's largest hole: its fits are over R <= this
POWER_LAW = {"R_c": 6.7, "R_c_err": 0.4, "gamma": 8.16, "gamma_err": 1.10, "chi2_dof": 0.41}
EXPONENTIAL = {"R_0_10": 0.768, "R_0": 0.768 / math.log(10.0), "chi2_dof": 1.61}
NULL_PROB = ((3.4, 0.20), (4.4, 0.019))  # (R, probability of a null avalanche)
# "These null avalanches are highly correlated among themselves, in the sense that, for small openings,
# they tend to appear next to each other in the time record": a statement without a number, compared at
# the smallest R, where the nulls are most frequent
CLUSTERING_R = 3.4


def in_range(R):
    """Whether hole sizes R [d_ave] lie within the paper's range (array-safe): at or below R_MAX."""
    return np.asarray(R, dtype=float) <= R_MAX + 1e-9


def power_law_shape(R):
    """1/(R_c − R)^γ of the paper's power law (array-safe; R below R_c): ⟨s⟩ = s0 times this."""
    return 1.0 / (POWER_LAW["R_c"] - np.asarray(R, dtype=float)) ** POWER_LAW["gamma"]


def power_law_ratio(R: float, R_ref: float) -> float:
    """⟨s⟩(R) / ⟨s⟩(R_ref) on the paper's power law s0/(R_c − R)^γ."""
    if max(R, R_ref) >= POWER_LAW["R_c"]:
        raise ValueError(f"R = {max(R, R_ref):g} is at or beyond the paper's R_c = {POWER_LAW['R_c']:g}")
    return float(power_law_shape(R) / power_law_shape(R_ref))


# ---------------------------------------------------------------- the targets, with the errors the paper implies
#
# The paper gives no error for its null probabilities, its R_0 or the growth of ⟨s⟩; what it does
# give is "at least 1000 avalanches" at each R.  The targets take their errors from that count:
# - a null probability p: binomial, sqrt(p (1 − p) / 1000) (a lower bound: the paper's nulls are
#   "highly correlated among themselves", which widens the true error);
# - ⟨s⟩ at one R: exponential sizes, s.e. = ⟨s⟩ / sqrt(1000), so the growth ⟨s⟩(R_b)/⟨s⟩(R_a) of its
#   power law has a relative error sqrt(2/1000);
# - R_0_10: the slope error of a weighted straight line of log10⟨s⟩ through the paper's 12 R with
#   that s.e., scaled by sqrt(χ²/dof) of its fit.
# The growth's spread from R_c ± 0.4 and γ ± 1.10 taken as independent is also given
# (`growth_from_fit_errors`): far wider, since a fit's R_c and γ are strongly correlated and the
# paper gives no covariance.
MIN_AVALANCHES = 1000   # "for each size we have obtained at least 1000 avalanches"
GROWTH_R = (3.4, 4.4)   # the growth target spans the R where both null targets are


def null_target(R: float) -> dict:
    """The paper's null probability at R (3.4 or 4.4), with its binomial error from 1000 avalanches."""
    for r, p in NULL_PROB:
        if abs(r - R) < 1e-9:
            return {"R": r, "value": p, "err": binomial_error(p, MIN_AVALANCHES)}
    raise ValueError(f"the paper gives no null probability at R = {R:g} (it gives {', '.join(f'{r:g}' for r, _ in NULL_PROB)})")


def growth_target(R_a: float = GROWTH_R[0], R_b: float = GROWTH_R[1]) -> dict:
    """⟨s⟩(R_b)/⟨s⟩(R_a) on the paper's power law, with the error of its 1000 avalanches per R (in ln)."""
    return {"R_a": R_a, "R_b": R_b, "value": power_law_ratio(R_b, R_a),
            "err_ln": math.sqrt(2.0 / MIN_AVALANCHES)}


def growth_from_fit_errors(R_a: float = GROWTH_R[0], R_b: float = GROWTH_R[1]) -> dict:
    """The growth's spread (in ln) from the paper's R_c and γ errors, taken as independent."""
    Rc, g = POWER_LAW["R_c"], POWER_LAW["gamma"]
    d_gamma = math.log((Rc - R_a) / (Rc - R_b))
    d_Rc = g * (1.0 / (Rc - R_a) - 1.0 / (Rc - R_b))
    err = math.hypot(d_gamma * POWER_LAW["gamma_err"], d_Rc * POWER_LAW["R_c_err"])
    value = power_law_ratio(R_b, R_a)
    return {"value": value, "err_ln": err, "low": value * math.exp(-err), "high": value * math.exp(err)}


def r0_target() -> dict:
    """R_0_10 = 0.768 with the slope error of log10⟨s⟩ over the paper's R at 1000 avalanches each."""
    R = R_RANGE
    sigma_log10 = 1.0 / math.sqrt(MIN_AVALANCHES) / math.log(10.0)
    slope_err = sigma_log10 / math.sqrt(float(np.sum((R - R.mean()) ** 2)))
    r0 = EXPONENTIAL["R_0_10"]
    return {"value": r0, "err": r0**2 * slope_err * math.sqrt(EXPONENTIAL["chi2_dof"])}
