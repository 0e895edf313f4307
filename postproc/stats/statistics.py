"""Per-R statistics of avalanche tables (the CSVs of `runfiles.avalanches`).

- `per_R(table)`: for each R the number of avalanches, the null probability with the
  error of postproc.stats.nulls (the larger of the binomial and the block-bootstrap one), and
  ⟨s⟩ over the non-null avalanches [disks] with its standard error (std/sqrt(n)); the
  mean over all avalanches (nulls as 0) is given too.
- `histogram(sizes, bin_width)`: n(s) of the non-null sizes in bins [1, 1+b), ...
- `cumulative(sizes)`: w(s) = #(s' >= s) / #(s' >= 1) of the paper, nulls excluded.
- `collapse(table)`: w against s/⟨s⟩ for every R.
"""

from __future__ import annotations


import numpy as np
import pandas as pd

from postproc.stats.nulls import null_probability_at


def per_R(table: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for R, grp in table.groupby("R", sort=True):
        s = grp["size"].to_numpy()
        nz = s[s > 0]
        n, n_nz = len(s), len(nz)
        rows.append({
            "R": float(R),
            "n": n,
            "n_nonnull": n_nz,
            "n_runs": grp["seed"].nunique(),
            "null_prob": (n - n_nz) / n if n else np.nan,
            "null_prob_err": null_probability_at(grp)["err"] if n else np.nan,
            "mean": nz.mean() if n_nz else np.nan,
            "sem": nz.std(ddof=1) / np.sqrt(n_nz) if n_nz > 1 else np.nan,
            "mean_all": s.mean() if n else np.nan,
            "sem_all": s.std(ddof=1) / np.sqrt(n) if n > 1 else np.nan,
        })
    return pd.DataFrame(rows)


def histogram(sizes, bin_width: int):
    """(left edges, counts) of n(s) for s >= 1, bins [1, 1+b), [1+b, 1+2b), ..."""
    s = np.asarray(sizes)
    s = s[s > 0]
    if len(s) == 0:
        return np.array([]), np.array([])
    edges = np.arange(1, s.max() + bin_width + 1, bin_width)
    counts, _ = np.histogram(s, bins=edges)
    return edges[:-1], counts


def cumulative(sizes):
    """(s, w(s)) at every distinct non-null size: the fraction of non-null avalanches with s' >= s."""
    s = np.sort(np.asarray(sizes)[np.asarray(sizes) > 0])
    if len(s) == 0:
        return np.array([]), np.array([])
    values = np.unique(s)
    w = 1.0 - np.searchsorted(s, values, side="left") / len(s)
    return values, w


def collapse(table: pd.DataFrame) -> dict:
    """R -> (s/⟨s⟩, w(s)) for the collapse of the cumulatives."""
    out = {}
    for R, grp in table.groupby("R", sort=True):
        s = grp["size"].to_numpy()
        nz = s[s > 0]
        if len(nz) == 0:
            continue
        values, w = cumulative(nz)
        out[float(R)] = (values / nz.mean(), w)
    return out


def nearest(values, R: float):
    """The entry of `values` (numbers, or texts of numbers) nearest R."""
    values = list(values)
    return values[int(np.argmin([abs(float(v) - R) for v in values]))]


def nearest_R(table: pd.DataFrame, R: float) -> float:
    return float(nearest(np.unique(table["R"].to_numpy()), R))
