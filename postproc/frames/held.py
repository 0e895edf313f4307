"""The held jam judged: did the step keep the jam (decks.heldjam's hold of one dumped jam)?

    python -m postproc.frames.held --dump RUN/jams.dump --frame K --params RUN/params.json --preset P
                                   [--dt-over-tcoll X ...] [--seconds 30] [--json]

A hold passes when, after it settled, it stays a jam by the silo deck's own test and loses nothing:
- every check's largest disk speed after the settling time is below the jam test's v_0/c [cm/s];
- no disk falls below the re-injection plane, and none leaves the box;
- the blocking arch (postproc.frames.arches) has the same disks at the end as at the start.

The settling time is the jam test's quiet time c t_0 [s]: the dumped frame starts its contacts without
their tangential springs and with its positions rounded to the dump's six digits, and the packing
takes that long to reload them.  The peak speed within it is reported, not judged.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

from decks.heldjam import HOLD_SECONDS, HeldJamError, frame_of, held_params, hold
from postproc.frames.arches import ArchInputError, dump_arches
from runfiles.parsers import ParseError
from settings.config import ConfigError, load_config


def verdict(res: dict, params: dict) -> dict:
    """The judgement of one hold (decks.heldjam.hold's result) of a run with these params."""
    tr = res["trace"]
    settle = float(params["jam_quiet_time"])
    late = [v for t, v in zip(tr["time"], tr["vmax"]) if t > settle]
    start = dump_arches(res["start"], params)[0]
    try:
        end, end_error = dump_arches(res["end"], params)[0], None
    except ArchInputError as exc:  # not jammed at the end, or a disk out of the silo
        end, end_error = None, str(exc)
    out = {
        "dt_over_tcoll": res["dt_over_tcoll"], "seconds": res["seconds"], "v_jam": res["v_jam"],
        "core_s": res.get("core_s"),
        "settle_s": settle, "peak_v_settling": max(v for t, v in zip(tr["time"], tr["vmax"]) if t <= settle),
        "max_v_held": max(late) if late else math.nan, "max_below": max(tr["below"]),
        "lost": res["n"] - min(tr["natoms"]), "arch_start": start["ids"], "arch_end": end["ids"] if end else None,
        "end_error": end_error,
    }
    out["stays_jammed"] = bool(late) and out["max_v_held"] < res["v_jam"]
    out["keeps_disks"] = out["max_below"] == 0 and out["lost"] == 0
    out["keeps_arch"] = end is not None and bool(start["ids"]) and sorted(start["ids"]) == sorted(end["ids"])
    out["passed"] = out["stays_jammed"] and out["keeps_disks"] and out["keeps_arch"]
    return out


def text(v: dict) -> str:
    if v["keeps_arch"]:
        arch = f"its arch of {len(v['arch_start'])} disks kept"
    else:
        arch = f"its arch of {len(v['arch_start'])} disks not kept (at the end: {v['arch_end'] or v['end_error']})"
    return (f"dt = {v['dt_over_tcoll']:.3f} t_coll, {v['seconds']:g} s held: {'passed' if v['passed'] else 'FAILED'}; "
            f"max speed after {v['settle_s']:.3f} s {v['max_v_held']:.3g} cm/s (v_jam {v['v_jam']:.3g}; "
            f"{v['peak_v_settling']:.3g} while settling); {v['max_below']} disks below the plane, {v['lost']} lost; {arch}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dump", required=True, help="a jams.dump of a run (or one frame of it)")
    ap.add_argument("--frame", type=int, default=0, help="the frame of the dump, from 0")
    ap.add_argument("--params", required=True, help="the run's params.json (its R, seed and thresholds)")
    ap.add_argument("--config", default="config.yaml")
    ap.add_argument("--preset", required=True, help="the physics held: the run's preset")
    ap.add_argument("--dt-over-tcoll", type=float, nargs="+", default=None, help="steps to hold at (default: the preset's)")
    ap.add_argument("--seconds", type=float, default=HOLD_SECONDS)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    try:
        params = json.loads(Path(args.params).read_text(encoding="utf-8"))
        cfg = load_config(args.config, args.preset)
        frame = frame_of(args.dump, args.frame)
        results = []
        with tempfile.TemporaryDirectory(prefix="held-") as tmp:
            for x in args.dt_over_tcoll or [cfg["time"]["dt_over_tcoll"]]:
                p = held_params(cfg, float(params["R"]), int(params["seed"]), x)
                results.append(verdict(hold(p, frame, args.seconds, Path(tmp) / f"dt{x:g}"), params))
    except (OSError, ParseError, ConfigError, HeldJamError, KeyError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(results, indent=2) if args.json else "\n".join(text(v) for v in results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
