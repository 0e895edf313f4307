"""How each avalanche starts after its tap: the exits during the tap, and the first exit's delay after it.

    python -m runfiles.onset RUN_DIR... [--margin S]

For every tap of every segment folder (a run folder holding seg000, seg001, ... or a single run),
from its events.txt and reinjected.txt: an exit is a disk's re-injection, which is what the events
count and what restarts the jam test's quiet time, and reinjected.txt gives each one's exact count
and time.
- null: no exit from the tap to the next jam;
- in_tap: exits between the tap's start and its end (`tap` and `tapend` events);
- delay [s]: for an avalanche with no exit during the tap, the time from the tap's end to its first
  exit (NaN otherwise).

The deck starts the quiet time c t_0 at the later of the last exit and the end of the tap.  A reading
that starts it at the tap's start instead would leave c t_0 - T/2 after the tap's end (T/2 the tap's
half period; c t_0 for a local kick, which takes no time): an avalanche whose first exit comes later
than that could end as a null under it.  The summary per R counts them (`--margin` sets another bound).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from .avalanches import SequenceError, segment_dirs
from .parsers import ParseError, read_events, read_params, read_reinjections

COLUMNS = ["R", "seed", "segment", "tap", "null", "in_tap", "delay"]


def segment_onsets(seg_dir) -> pd.DataFrame:
    """One row per tap of one segment that a jam follows in the same segment (COLUMNS)."""
    seg_dir = Path(seg_dir)
    params = _params(seg_dir, "R", "seed")
    ev = read_events(seg_dir / "events.txt")
    inj = read_reinjections(seg_dir / "reinjected.txt")
    time_of = dict(zip(inj["exits"].astype(int), inj["time"]))  # exit count -> the time it was reached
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
            first = int(tap.exits) + 1
            if first not in time_of:
                raise SequenceError(f"{seg_dir / 'reinjected.txt'}: no exit {first}, which events.txt counts by "
                                    f"jam {tap['index'] + 1}")
            delay = time_of[first] - float(end.time)
            if delay < 0:
                raise SequenceError(f"{seg_dir / 'reinjected.txt'}: exit {first} at t = {time_of[first]} precedes the "
                                    f"end of tap {tap['index']} (t = {end.time}), where events.txt counts none")
        rows.append((float(params["R"]), int(params["seed"]), seg_dir.name, int(tap["index"]), null, in_tap, delay))
    return pd.DataFrame(rows, columns=COLUMNS)


def _params(run_dir: Path, *keys) -> dict:
    """params.json of a run folder, with a clear error where a key this module needs is missing."""
    p = read_params(run_dir)
    missing = [k for k in keys if k not in p]
    if missing:
        raise ParseError(Path(run_dir) / "params.json", None, f"no {', '.join(missing)}")
    return p


def onsets(run_dirs) -> pd.DataFrame:
    """segment_onsets of every segment of every run folder given."""
    parts = [segment_onsets(s) for r in run_dirs for s in segment_dirs(r)]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=COLUMNS)


def quiet_margin(run_dir) -> float:
    """What a quiet time started at the tap's start leaves after the tap's end [s]: c t_0 - T/2, or c t_0
    where a local kick breaks the jams."""
    p = _params(segment_dirs(run_dir)[0], "jam_quiet_time", "tap_period", "unjam")
    return float(p["jam_quiet_time"]) - (0.0 if p["unjam"] == "local" else 0.5 * float(p["tap_period"]))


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
        margins = {args.margin} if args.margin is not None else {quiet_margin(r) for r in args.runs}
    except (ParseError, SequenceError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if max(margins) > 1.01 * min(margins):  # the tap's period is a whole number of steps: dt moves it a little
        print(f"error: the runs' jam tests leave different margins ({', '.join(f'{m:.4g}' for m in sorted(margins))} s): "
              "give --margin, or runs of one preset", file=sys.stderr)
        return 1
    print(summary(table, min(margins)).to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
