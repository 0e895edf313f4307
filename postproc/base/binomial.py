"""k of n: a probability estimated by a count, and its binomial error.  One definition for every page
(the null probability per R, the paper's null targets at its 1000 avalanches, the arches' P(tap fails),
the clustering of nulls and a design's probability of a decision)."""

from __future__ import annotations

import math

import numpy as np

ONE_SIGMA_TAIL = 0.1587  # P(z > 1): the end of a central 68 % (±1σ) Clopper-Pearson interval, 0 of n: p < 1 - 0.1587^(1/n)


def binomial_error(p, n):
    """sqrt(p (1 - p) / n), the binomial error of a probability p estimated from n trials (NaN for n = 0);
    p and n may be arrays."""
    if np.ndim(p) == 0 and np.ndim(n) == 0:
        return math.sqrt(p * (1.0 - p) / n) if n else float("nan")
    p, n = np.asarray(p, dtype=float), np.asarray(n, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(n > 0, np.sqrt(p * (1.0 - p) / n), np.nan)


def binomial(k: int, n: int) -> dict:
    """k of n: p, its binomial error, and where k is 0 or n (error 0) the bound on p that a central 68 %
    interval, the counterpart of ±1σ, gives instead."""
    p = k / n if n else float("nan")
    out = {"p": p, "err": binomial_error(p, n), "k": int(k), "n": int(n)}
    if n and k == 0:
        out["upper68"] = 1.0 - ONE_SIGMA_TAIL ** (1.0 / n)
    elif n and k == n:
        out["lower68"] = ONE_SIGMA_TAIL ** (1.0 / n)
    return out


def cell(b: dict, d: int = 3) -> str:
    """A table cell of binomial(k, n): 'p ± err' to d decimals, or the 68 % bound where k is 0 or n."""
    if "upper68" in b:
        return f"< {b['upper68']:.{d}f}"
    if "lower68" in b:
        return f"> {b['lower68']:.{d}f}"
    return f"{b['p']:.{d}f} ± {b['err']:.{d}f}"
