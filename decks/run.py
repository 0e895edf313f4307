"""Run one rendered deck with the real LIGGGHTS binary, safely.

    python -m decks.run DECK_DIR RUN_DIR [--log FILE] [--np N]

The deck is copied into `RUN_DIR.partial`, LIGGGHTS runs there, and only a run
that ended cleanly (exit status 0, no ERROR line, an `end` event in
events.txt) is renamed to RUN_DIR.  A failed run is kept as `RUN_DIR.failed`
for inspection and the command exits non-zero with the reason.  An existing
RUN_DIR is refused unless --overwrite is given, and even then only a clean run
replaces it.

LIGGGHTS prints a thermo block for every check interval; the log given by
--log receives only the lines worth reading (the deck's `silo:` progress lines,
one per avalanche, each stamped with the wall time since the start, and every
ERROR/WARNING), plus the last screen lines when a
run fails.
"""

from __future__ import annotations

import argparse
import collections
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

DECK_FILES = ("in.silo", "inject.in", "data.silo", "silo.stl", "lid.stl", "count.stl", "params.json")
TAIL_LINES = 60


class RunError(RuntimeError):
    """LIGGGHTS failed or the run did not end cleanly."""


def liggghts_command(np_: int = 1) -> list[str]:
    exe = os.environ.get("SILO_LIGGGHTS", "liggghts")
    cmd = [exe, "-in", "in.silo", "-echo", "none", "-log", "none"]
    if shutil.which("stdbuf"):
        cmd = ["stdbuf", "-oL"] + cmd
    if np_ > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(np_)] + cmd
    return cmd


def _interesting(line: str) -> bool:
    return line.startswith("silo:") or "ERROR" in line or "WARNING" in line


def last_event(events: Path) -> list[str] | None:
    if not events.exists():
        return None
    last = None
    with open(events, encoding="utf-8") as fh:
        for line in fh:
            if line.strip() and not line.startswith("#"):
                last = line.split()
    return last


def run_deck(deck: Path, out: Path, log=sys.stderr, np_: int = 1, overwrite: bool = False) -> Path:
    deck, out = Path(deck), Path(out)
    if out.exists() and not overwrite:
        raise RunError(f"{out} exists: a finished run is never replaced unless asked (--overwrite)")
    missing = [f for f in DECK_FILES if not (deck / f).is_file()]
    if missing:
        raise RunError(f"deck folder {deck} lacks {', '.join(missing)}")
    partial = out.with_name(out.name + ".partial")
    failed = out.with_name(out.name + ".failed")
    for stale in (partial, failed):
        if stale.exists():
            shutil.rmtree(stale)
    partial.mkdir(parents=True)
    for f in DECK_FILES:
        shutil.copy2(deck / f, partial / f)

    tail: collections.deque[str] = collections.deque(maxlen=TAIL_LINES)
    errors: list[str] = []
    proc = subprocess.Popen(liggghts_command(np_), cwd=partial, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, errors="replace")
    assert proc.stdout is not None
    start = time.monotonic()
    for line in proc.stdout:
        line = line.rstrip("\n")
        tail.append(line)
        if _interesting(line):
            print(f"[{time.monotonic() - start:9.1f} s wall] {line}", file=log, flush=True)
            if "ERROR" in line:
                errors.append(line)
    status = proc.wait()
    (partial / "screen.tail").write_text("\n".join(tail) + "\n", encoding="utf-8")

    end = last_event(partial / "events.txt")
    reason = None
    if status != 0:
        reason = f"LIGGGHTS exited with status {status}"
    elif errors:
        reason = f"LIGGGHTS reported: {errors[0]}"
    elif end is None or end[0] != "end":
        reason = f"the run did not reach an end event (last event: {' '.join(end) if end else 'none'})"
    if reason:
        print("---- last lines of the LIGGGHTS screen output ----", file=log)
        print("\n".join(tail), file=log, flush=True)
        partial.rename(failed)
        raise RunError(f"{deck}: {reason}; the run folder is kept as {failed}")
    if out.exists():
        shutil.rmtree(out)
    partial.rename(out)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("deck")
    ap.add_argument("out")
    ap.add_argument("--log", default=None, help="file receiving progress and error lines (default: stderr)")
    ap.add_argument("--np", type=int, default=1, help="MPI ranks")
    ap.add_argument("--overwrite", action="store_true", help="replace RUN_DIR after a successful run")
    args = ap.parse_args(argv)
    log = open(args.log, "a", encoding="utf-8") if args.log else sys.stderr
    try:
        run_deck(Path(args.deck), Path(args.out), log=log, np_=args.np, overwrite=args.overwrite)
    except RunError as exc:
        print(f"error: {exc}", file=log)
        if log is not sys.stderr:
            print(f"error: {exc}", file=sys.stderr)
        return 1
    finally:
        if log is not sys.stderr:
            log.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
