"""Avalanche sequences from a run's exact event log.

An avalanche is the discharge between two consecutive taps, measured from jam
to jam: avalanche k (k = 1, 2, ...) starts with the tap after jam k and ends at
jam k+1; its size is exits(jam k+1) - exits(jam k), exact integers from
`events.txt`.  The first discharge (opening -> jam 1) is not an avalanche, nor is
flow after the last jam (unfinished).  A size of 0 is a null avalanche: the tap
did not break the arch.

    python -m runfiles.avalanches RUN_DIR... --out FILE.csv
    python -m runfiles.avalanches --chain SEG0 SEG1 ... --out FILE.csv

writes one row per avalanche: R, seed, index, size, start, end [s], null.  A RUN_DIR
holding segment folders seg000, seg001, ... is read as one chain; --chain names the
segment folders of one run explicitly, in order.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from .atomic import write_csv_atomic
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


def chain_events(segment_dirs) -> pd.DataFrame:
    """The events of a chain of segments (in order) as one uninterrupted sequence.

    Segment k > 0 must start with `resume k` at the time and exit count where segment k-1
    ended (`end ... segment`); the bookkeeping lines themselves are dropped."""
    parts = []
    previous_end = None
    for k, d in enumerate(segment_dirs):
        ev = read_events(Path(d) / "events.txt")
        if k == 0:
            if len(ev) and ev.kind.iloc[0] == "resume":
                raise SequenceError(f"{d}: the first segment of a chain starts with a resume")
        else:
            if previous_end is None or previous_end.reason != "segment":
                raise SequenceError(f"{segment_dirs[k - 1]}: segment does not end with 'end ... segment' but more follow")
            if not len(ev) or ev.kind.iloc[0] != "resume" or ev["index"].iloc[0] != k:
                raise SequenceError(f"{d}: segment {k} does not start with 'resume {k}'")
            first = ev.iloc[0]
            if first.exits != previous_end.exits or abs(first.time - previous_end.time) > 1e-9 * max(1.0, first.time):
                raise SequenceError(f"{d}: resumes at t = {first.time}, {first.exits} exits but segment {k - 1} "
                                    f"ended at t = {previous_end.time}, {previous_end.exits} exits")
        ends = ev[ev.kind == "end"]
        previous_end = ends.iloc[-1] if len(ends) else None
        parts.append(ev[~((ev.kind == "resume") | ((ev.kind == "end") & (ev.reason == "segment")))])
    return pd.concat(parts, ignore_index=True)


def segment_dirs(run_dir) -> list[Path]:
    """A run folder holding seg000, seg001, ... (a chain), or a single run folder."""
    run_dir = Path(run_dir)
    segs = sorted(p for p in run_dir.glob("seg[0-9][0-9][0-9]") if p.is_dir())
    return segs if segs else [run_dir]


def run_table(run_dir, segments=None) -> pd.DataFrame:
    """Avalanches of one run: a single folder, or the chain of segment folders given (or found inside)."""
    segs = [Path(s) for s in segments] if segments else segment_dirs(run_dir)
    params = read_params(segs[0])
    for s in segs[1:]:
        q = read_params(s)
        if (q["R"], q["seed"]) != (params["R"], params["seed"]):
            raise SequenceError(f"{s}: R = {q['R']}, seed = {q['seed']} in a chain of R = {params['R']}, seed = {params['seed']}")
    events = chain_events(segs)
    return avalanche_table(events, params["R"], params["seed"], source=str(segs[0].parent if segments else run_dir))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="run folders (each with events.txt and params.json, or seg* folders)")
    ap.add_argument("--chain", action="store_true", help="the folders are the segments of one run, in order")
    ap.add_argument("--out", required=True, help="CSV file to write")
    args = ap.parse_args(argv)
    try:
        tables = [run_table(None, args.runs)] if args.chain else [run_table(r) for r in args.runs]
    except (ParseError, SequenceError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    table = pd.concat(tables, ignore_index=True) if tables else pd.DataFrame(columns=COLUMNS)
    write_csv_atomic(table, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
