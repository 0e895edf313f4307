"""Per-R statistics of avalanche tables (the CSVs of `postproc.avalanches`).

- `per_R(table)`: for each R the number of avalanches, the null probability with the
  error of postproc.nulls (the larger of the binomial and the block-bootstrap one), and
  ⟨s⟩ over the non-null avalanches [disks] with its standard error (std/sqrt(n)); the
  mean over all avalanches (nulls as 0) is given too.
- `histogram(sizes, bin_width)`: n(s) of the non-null sizes in bins [1, 1+b), ...
- `cumulative(sizes)`: w(s) = #(s' >= s) / #(s' >= 1) of the paper, nulls excluded.
- `collapse(table)`: w against s/⟨s⟩ for every R.
"""

from __future__ import annotations


import numpy as np
import pandas as pd

from runfiles.atomic import write_csv_atomic
from .nulls import null_probability_at


class TableError(ValueError):
    pass


NEEDED = ("R", "seed", "index", "size")  # what the statistics and fits use; start, end and null are optional


def _where(path, row: int) -> str:
    return f"{path}, line {row + 2}"  # the header is line 1


def read_table(path, columns=NEEDED) -> pd.DataFrame:
    """One avalanche table, checked: the `columns` asked for present and numeric (R a number, seed,
    index and size non-negative integers), no (R, seed, index) twice, and a `null` column, where
    there is one, that says size == 0.  Errors name the file and line."""
    try:
        df = pd.read_csv(path, dtype=str, keep_default_na=False)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, OSError) as exc:
        raise TableError(f"{path}: not an avalanche table ({exc})") from None
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise TableError(f"{path}: avalanche table lacks column(s) {', '.join(missing)}")
    out = pd.DataFrame(index=df.index)
    for c in [c for c in columns if c != "null"]:
        values = pd.to_numeric(df[c].str.strip(), errors="coerce")
        bad = values.isna()
        integer = c in ("seed", "index", "size")
        if integer:
            bad |= (values < 0) | (values != values.round())
        if bad.any():
            i = int(np.flatnonzero(bad.to_numpy())[0])
            kind = "a non-negative integer" if integer else "a number"
            raise TableError(f"{_where(path, i)}: {c} = {df[c].iloc[i]!r} is not {kind}")
        out[c] = values.astype("int64" if integer else float)
    if "null" in df.columns and "size" in out:
        flag = df["null"].str.strip().str.lower()
        known = flag.isin(["true", "false", "1", "0"])
        wrong = ~known | (flag.isin(["true", "1"]) != (out["size"] == 0))
        if wrong.any():
            i = int(np.flatnonzero(wrong.to_numpy())[0])
            raise TableError(f"{_where(path, i)}: null = {df['null'].iloc[i]!r} with size = {out['size'].iloc[i]}"
                             " (an avalanche is null exactly when its size is 0)")
    return out


def read_tables(paths, columns=NEEDED) -> pd.DataFrame:
    """Avalanche tables concatenated (each checked by `read_table`); an avalanche (R, seed, index)
    given twice, in one file or in two, is refused with both places."""
    frames, seen = [], {}
    for p in paths:
        df = read_table(p, columns)
        if {"R", "seed", "index"} <= set(df.columns):
            for row, key in enumerate(zip(df["R"].round(6), df["seed"], df["index"])):
                if key in seen:
                    raise TableError(f"{_where(p, row)}: avalanche R = {key[0]:g}, seed = {key[1]}, index = {key[2]} "
                                     f"is also at {seen[key]}")
                seen[key] = _where(p, row)
        frames.append(df)
    if not frames:
        raise TableError("no avalanche table given")
    table = pd.concat(frames, ignore_index=True)
    if "size" in table:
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


def write_csv(df: pd.DataFrame, path) -> None:
    write_csv_atomic(df, path)
