"""The avalanche tables (the CSVs of `runfiles.avalanches`) read and written: each read is checked, and a
refusal names the file and the line.  Every layer above reads its tables through here."""

from __future__ import annotations

import csv
import io

import numpy as np
import pandas as pd

from runfiles.atomic import write_csv_atomic


class TableError(ValueError):
    pass


NEEDED = ("R", "seed", "index", "size")  # what the statistics and fits use; start, end and null are optional


def _where(path, row: int) -> str:
    return f"{path}, line {row + 2}"  # the header is line 1


def _check_lines(path, text: str) -> None:
    """Every line of a table's text complete: as many fields as its header, and an end of line after
    the last (every table is written whole, so a missing one means the file was cut)."""
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return
    width = len(rows[0])
    for i, row in enumerate(rows[1:]):
        if not row:
            raise TableError(f"{_where(path, i)}: an empty line (a table has none)")
        if len(row) < width:
            raise TableError(f"{_where(path, i)}: {len(row)} fields, its header has {width} (a line cut short?)")
        if len(row) > width:
            raise TableError(f"{_where(path, i)}: {len(row)} fields, its header has {width}")
    if not text.endswith("\n"):
        raise TableError(f"{_where(path, len(rows) - 2)}: no end of line after it (the file was cut short?)")


def read_table(path, columns=NEEDED) -> pd.DataFrame:
    """One avalanche table, checked: the `columns` asked for present and numeric (R a number, seed,
    index and size non-negative integers), no (R, seed, index) twice, and a `null` column, where
    there is one, that says size == 0.  A table cut short (its last line without its end of line, or a
    line with fewer fields than the header) is refused too, since a cut can leave numbers that still
    parse; so are an empty line and a line of more fields than the header.  Errors name the file and line."""
    try:
        with open(path, encoding="utf-8", newline="") as fh:
            text = fh.read()
        _check_lines(path, text)
        df = pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, csv.Error, UnicodeDecodeError, OSError) as exc:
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


def write_csv(df: pd.DataFrame, path) -> None:
    write_csv_atomic(df, path)
