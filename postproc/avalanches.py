"""Avalanche sequences from a run's exact event log.

An avalanche is the discharge between two consecutive taps, measured from jam
to jam: avalanche k (k = 1, 2, ...) starts with the tap after jam k and ends at
jam k+1; its size is exits(jam k+1) - exits(jam k), exact integers from
`events.txt`.  The first discharge (opening -> jam 1) is not an avalanche, nor is
flow after the last jam (unfinished).  A size of 0 is a null avalanche: the tap
did not break the arch.

    python -m postproc.avalanches RUN_DIR... --out FILE.csv

writes one row per avalanche: R, seed, index, size, start, end [s], null.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from .parsers import ParseError, read_events, read_params

COLUMNS = ["R", "seed", "index", "size", "start", "end", "null"]


class SequenceError(ValueError):
    """An event log whose jams and taps do not form a valid sequence."""


def avalanche_table(events: pd.DataFrame, R: float, seed: int, source: str = "events") -> pd.DataFrame:
    """One row per complete avalanche of one run."""
    errors = events[events.kind == "error"]
    if len(errors):
        e = errors.iloc[0]
        raise SequenceError(f"{source}: the run failed ({e.reason} at t = {e.time:g} s); its avalanches are not used")
    jams = events[events.kind == "jam"].reset_index(drop=True)
    taps = events[events.kind == "tap"].reset_index(drop=True)
    if (jams["index"].to_numpy() != np.arange(1, len(jams) + 1)).any():
        raise SequenceError(f"{source}: jam indices are not 1, 2, 3, ...")
    # every jam but possibly the last is followed by its tap
    if len(taps) < len(jams) - 1 or len(taps) > len(jams):
        raise SequenceError(f"{source}: {len(jams)} jams but {len(taps)} taps")
    if len(taps) and (taps["index"].to_numpy() != np.arange(1, len(taps) + 1)).any():
        raise SequenceError(f"{source}: tap indices are not 1, 2, 3, ...")
    rows = []
    for k in range(1, len(jams)):
        before, after = jams.iloc[k - 1], jams.iloc[k]
        tap = taps.iloc[k - 1]
        if not (before.time <= tap.time <= after.time):
            raise SequenceError(f"{source}: tap {k} at t = {tap.time} is not between jams {k} and {k + 1}")
        size = int(after.exits - before.exits)
        rows.append((float(R), int(seed), k, size, float(tap.time), float(after.time), size == 0))
    return pd.DataFrame(rows, columns=COLUMNS).astype({"index": "int64", "size": "int64", "seed": "int64", "null": "bool"})


def assign_crossings(exits: pd.DataFrame, events: pd.DataFrame) -> pd.Series:
    """Avalanche index of each massflow crossing (0 = first discharge, -1 = after the last jam).

    The n-th crossing (row order) belongs to avalanche k when exits(jam k) < n <= exits(jam k+1):
    exact counts, never the 4-digit times of the massflow file."""
    bounds = events.loc[events.kind == "jam", "exits"].to_numpy()
    n = np.arange(1, len(exits) + 1)
    k = np.searchsorted(bounds, n, side="left")  # number of jams with exits < n
    k = np.where(k >= len(bounds), -1, k)
    return pd.Series(k, index=exits.index, name="avalanche")


def run_table(run_dir) -> pd.DataFrame:
    run_dir = Path(run_dir)
    params = read_params(run_dir)
    events = read_events(run_dir / "events.txt")
    return avalanche_table(events, params["R"], params["seed"], source=str(run_dir))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="run folders (each with events.txt and params.json)")
    ap.add_argument("--out", required=True, help="CSV file to write")
    args = ap.parse_args(argv)
    try:
        tables = [run_table(r) for r in args.runs]
    except (ParseError, SequenceError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    table = pd.concat(tables, ignore_index=True) if tables else pd.DataFrame(columns=COLUMNS)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    table.to_csv(tmp, index=False)
    tmp.replace(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
