"""The paper's published numbers (G. Pérez, "Statistics of Jamming in the discharge of a 2-D silo"),
in one place: its range of hole sizes, its two fits of ⟨s⟩(R) and its null-avalanche probabilities.

The exponential's R_0 = 0.768 is in base 10, ⟨s⟩ = s0 10^(R/R_0): the paper's own power law grows
⟨s⟩ by (3.3/2.2)^8.16 = 27 from R = 3.4 to 4.5, and only 10^(1.1/0.768) = 27 agrees with that.
The paper gives no s0 for either fit, so only ratios of ⟨s⟩ follow from it.
"""

from __future__ import annotations

import math

import numpy as np

R_RANGE = np.round(np.arange(3.4, 4.55, 0.1), 2)  # R = 3.4 ... 4.5 in steps of 0.1 (hole / d_ave)
POWER_LAW = {"R_c": 6.7, "R_c_err": 0.4, "gamma": 8.16, "gamma_err": 1.10, "chi2_dof": 0.41}
EXPONENTIAL = {"R_0_10": 0.768, "R_0": 0.768 / math.log(10.0), "chi2_dof": 1.61}
NULL_PROB = ((3.4, 0.20), (4.4, 0.019))  # (R, probability of a null avalanche)


def power_law_shape(R):
    """1/(R_c − R)^γ of the paper's power law (array-safe; R below R_c): ⟨s⟩ = s0 times this."""
    return 1.0 / (POWER_LAW["R_c"] - np.asarray(R, dtype=float)) ** POWER_LAW["gamma"]


def power_law_ratio(R: float, R_ref: float) -> float:
    """⟨s⟩(R) / ⟨s⟩(R_ref) on the paper's power law s0/(R_c − R)^γ."""
    if max(R, R_ref) >= POWER_LAW["R_c"]:
        raise ValueError(f"R = {max(R, R_ref):g} is at or beyond the paper's R_c = {POWER_LAW['R_c']:g}")
    return float(power_law_shape(R) / power_law_shape(R_ref))
