"""Per-R statistics of avalanche tables (the CSVs of `postproc.avalanches`).

- `per_R(table)`: for each R the number of avalanches, the null probability, and
  ⟨s⟩ over the non-null avalanches with its standard error (std/sqrt(n)); the
  mean over all avalanches (nulls as 0) is given too.
- `histogram(sizes, bin_width)`: n(s) of the non-null sizes in bins [1, 1+b), ...
- `cumulative(sizes)`: w(s) = #(s' >= s) / #(s' >= 1) of the paper, nulls excluded.
- `collapse(table)`: w against s/⟨s⟩ for every R.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .avalanches import COLUMNS


class TableError(ValueError):
    pass


def read_tables(paths) -> pd.DataFrame:
    frames = []
    for p in paths:
        try:
            df = pd.read_csv(p)
        except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
            raise TableError(f"{p}: not an avalanche table ({exc})") from None
        missing = [c for c in COLUMNS if c not in df.columns]
        if missing:
            raise TableError(f"{p}: avalanche table lacks column(s) {', '.join(missing)}")
        if len(df) and ((df["size"] < 0).any() or df["size"].isna().any()):
            raise TableError(f"{p}: negative or missing avalanche sizes")
        frames.append(df[COLUMNS])
    if not frames:
        raise TableError("no avalanche table given")
    table = pd.concat(frames, ignore_index=True)
    table["null"] = table["size"] == 0
    return table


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
            "null_prob_err": np.sqrt((n - n_nz) * n_nz / n**3) if n else np.nan,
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


def nearest_R(table: pd.DataFrame, R: float) -> float:
    values = np.unique(table["R"].to_numpy())
    return float(values[np.argmin(np.abs(values - R))])


def write_csv(df: pd.DataFrame, path) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    df.to_csv(tmp, index=False)
    tmp.replace(path)
