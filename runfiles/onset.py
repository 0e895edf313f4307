"""How each avalanche starts after its tap: the exits during the tap, and the first exit's delay after it.

    python -m runfiles.onset RUN_DIR... [--margin S]

For every tap of every segment folder (a run folder holding seg000, seg001, ... or a single run),
from its events.txt (exact exit counts and times) and exits.txt (the crossings' times, to the 4
significant digits fix massflow/mesh writes):
- null: no exit from the tap to the next jam;
- in_tap: exits between the tap's start and its end (`tap` and `tapend` events);
- delay [s]: for an avalanche with no exit during the tap, the time from the tap's end to its first
  exit (NaN otherwise).

The deck starts the jam test's quiet time c t_0 at the later of the last exit and the end of the
tap.  A reading that starts it at the tap's start instead would leave c t_0 - T/2 after the tap's
end (T/2 the tap's half period, from params.json): an avalanche whose first exit comes later than
that could end as a null under it.  The summary per R counts them (`--margin` sets another bound).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from .avalanches import SequenceError, segment_dirs
from .parsers import ParseError, read_events, read_exit_files, read_params

COLUMNS = ["R", "seed", "segment", "tap", "null", "in_tap", "delay"]


def segment_onsets(seg_dir) -> pd.DataFrame:
    """One row per tap of one segment that a jam follows in the same segment (COLUMNS)."""
    seg_dir = Path(seg_dir)
    params = read_params(seg_dir)
    ev = read_events(seg_dir / "events.txt")
    times = read_exit_files(seg_dir)["time"].to_numpy()  # crossing order: the n-th exit of the segment is row n - 1
    offset = int(ev["exits"].iloc[0]) if len(ev) else 0  # the exits counted before this segment began
    taps, ends, jams = (ev[ev.kind == k].reset_index(drop=True) for k in ("tap", "tapend", "jam"))
    rows = []
    for _, tap in taps.iterrows():
        end = ends[ends["index"] == tap["index"]]
        jam = jams[jams["index"] == tap["index"] + 1]
        if not len(jam):
            continue  # the segment ended before the next jam
        if not len(end):
            raise SequenceError(f"{seg_dir / 'events.txt'}: tap {tap['index']} has no tapend before jam {tap['index'] + 1}")
        end, jam = end.iloc[0], jam.iloc[0]
        if not tap.time <= end.time <= jam.time:
            raise SequenceError(f"{seg_dir / 'events.txt'}: tap {tap['index']} does not end between its start and the next jam")
        null, in_tap = int(jam.exits) == int(tap.exits), int(end.exits - tap.exits)
        delay = float("nan")
        if not null and in_tap == 0:
            first = int(tap.exits) - offset  # row of the avalanche's first crossing
            if first >= len(times):
                raise SequenceError(f"{seg_dir}: events.txt counts {int(jam.exits) - offset} exits by jam "
                                    f"{tap['index'] + 1}, exits.txt holds {len(times)}")
            # 4 significant digits: the crossing may print up to half a digit before the tap's end
            delay = max(0.0, float(times[first] - end.time))
        rows.append((float(params["R"]), int(params["seed"]), seg_dir.name, int(tap["index"]), null, in_tap, delay))
    return pd.DataFrame(rows, columns=COLUMNS)


def onsets(run_dirs) -> pd.DataFrame:
    """segment_onsets of every segment of every run folder given."""
    parts = [segment_onsets(s) for r in run_dirs for s in segment_dirs(r)]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=COLUMNS)


def quiet_margin(run_dir) -> float:
    """c t_0 - T/2 [s] of a run: what a quiet time started at the tap's start leaves after the tap's end."""
    p = read_params(segment_dirs(run_dir)[0])
    return float(p["jam_quiet_time"]) - 0.5 * float(p["tap_period"])


def summary(table: pd.DataFrame, margin: float) -> pd.DataFrame:
    """Per R: taps, nulls, avalanches with exits during the tap, those without, their delays' quantiles
    and maximum [s], and how many came later than `margin` after the tap's end."""
    rows = []
    for R, t in table.groupby("R"):
        d = t["delay"].dropna().to_numpy()
        q = np.quantile(d, [0.5, 0.9, 0.99]) if len(d) else [np.nan] * 3
        rows.append({"R": R, "taps": len(t), "nulls": int(t["null"].sum()), "exits_in_tap": int((t["in_tap"] > 0).sum()),
                     "after_tap": len(d), "delay_median": q[0], "delay_90": q[1], "delay_99": q[2],
                     "delay_max": float(d.max()) if len(d) else np.nan, "margin": margin,
                     "later_than_margin": int((d > margin).sum())})
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="run folders (seg* folders inside, or one segment's files)")
    ap.add_argument("--margin", type=float, default=None,
                    help="delay bound [s] (default: c t_0 - T/2 of the first run's params.json)")
    args = ap.parse_args(argv)
    try:
        table = onsets(args.runs)
        margin = args.margin if args.margin is not None else quiet_margin(args.runs[0])
    except (ParseError, SequenceError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(summary(table, margin).to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
