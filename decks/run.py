"""Run one rendered deck with the real LIGGGHTS binary, safely.

    python -m decks.run DECK_DIR RUN_DIR [--segment K --previous PREV_RUN_DIR] [--log FILE] [--np N]

The deck is copied into `RUN_DIR.partial` (with, for segment K > 0, the previous
segment's restart.seg and state.seg as restart.prev and state.prev), LIGGGHTS runs
there, and only a run that ended cleanly is renamed to RUN_DIR: exit status 0, no
ERROR or WARNING line, the `end` event the segment should end with, every jammed
configuration with all N disks, no disk-disk overlap above protocol.max_overlap and no disk-wall one
above protocol.max_wall_overlap
(the largest of each jam are written to jams.csv).  A
`.partial` folder left by a killed run is removed and the segment redone from its start
(the log says so); since a segment starts from a restart file and LIGGGHTS is
deterministic on one machine, the redone segment is the one that was lost.  An flock on
`RUN_DIR.lock` (released by the kernel even on kill -9) keeps two processes from running
the same segment, which is why the workflow profile can run Snakemake with `nolock`.
The wall and CPU seconds of LIGGGHTS are written to RUN_DIR/timing.json, with the wall time at
which each event of events.txt was reported (what the benchmark reads).  A failed run is kept as `RUN_DIR.failed`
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
import fcntl
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from decks.geometry import wall_overlaps
from runfiles.silo import silo_panels
from decks.proc import ENGINE_NAME, die_with_parent, engine_exe
from runfiles.names import TIMING

DECK_FILES = ("in.silo", "inject.in", "data.silo", "silo.stl", "lid.stl", "count.stl", "params.json")
SEGMENT_FILES = ("restart.seg", "state.seg")  # what segment k leaves for segment k+1
TAIL_LINES = 60


class RunError(RuntimeError):
    """LIGGGHTS failed or the run did not end cleanly; `reason` says why, without where the folder is kept."""

    def __init__(self, message: str, reason: str | None = None):
        super().__init__(message)
        self.reason = reason or message


def liggghts_command(np_: int = 1, segment: int = 0, engine: str = "liggghts") -> list[str]:
    """The command line of a segment; LIGGGHTS and LAMMPS take the same options."""
    exe = engine_exe(engine)
    cmd = [exe, "-in", "in.silo", "-echo", "none", "-log", "none", "-var", "segment", str(segment)]
    if shutil.which("stdbuf"):
        cmd = ["stdbuf", "-oL"] + cmd
    if np_ > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(np_)] + cmd
    return cmd


def liggghts_environment() -> dict:
    """The environment of LIGGGHTS: without SLURM's variables.

    Inside a SLURM job step Open MPI sees SLURM_* and tries a direct launch through SLURM's PMI,
    which Debian's Open MPI is not built for (MPI_Init aborts); without them a run is a
    singleton (or, with --np, a local mpirun on the job's node)."""
    return {k: v for k, v in os.environ.items() if not k.startswith(("SLURM_", "PMI_", "PMIX_"))}


def reap(proc: subprocess.Popen) -> float:
    """Wait for `proc` to end, set its returncode, and return its own user + system CPU seconds (its
    MPI ranks included). os.wait4 reads that child's usage alone: RUSAGE_CHILDREN would also add in
    other threads' children that end meanwhile (the benchmark runs two at a time)."""
    _, wstatus, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(wstatus)
    return usage.ru_utime + usage.ru_stime


def run_measured(cmd, cwd, env) -> tuple[int, str, float]:
    """Run a command to its end: (exit status, its stdout and stderr, its CPU seconds by `reap`)."""
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = proc.stdout.read()
    proc.stdout.close()
    cpu = reap(proc)
    return proc.returncode, out, cpu


def _stamp_events(path: Path, seen: int, wall: float, out: list) -> int:
    """Append (wall, kind, index) for the events written to `path` since line `seen`; the new count."""
    try:
        lines = [ln.split() for ln in path.read_text(encoding="utf-8").splitlines() if ln.strip() and not ln.startswith("#")]
    except OSError:
        return seen
    for fields in lines[seen:]:
        out.append([wall, fields[0], int(fields[1]) if len(fields) > 1 and fields[1].isdigit() else None])
    return len(lines)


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


JAM_OVERLAPS = "jams.csv"  # per dumped jam: the largest disk-disk and disk-wall overlaps


def check_jams(run: Path, params: dict) -> str | None:
    """Why the jammed configurations of a finished segment are not to be trusted, or None.

    Every dumped jam must hold all N disks, and neither two disks nor a disk and the silo's walls
    (panels and the opening's edges) may overlap by more than protocol.max_overlap (max_wall_overlap).  The largest
    overlaps of each jam are written to jams.csv in the run folder (step, pair and wall, in d_ave)."""
    from runfiles.parsers import ParseError, iter_dump_frames

    dump = run / "jams.dump"
    if not dump.exists():
        return None
    bound, d = params["max_overlap"], params["d_ave"]
    wall_bound = params.get("max_wall_overlap", bound)
    panels = silo_panels(params["width"], params["hole"], params["wall_height"])
    rows = ["step,pair_overlap_d,wall_overlap_d"]
    reason = None
    try:
        for f in iter_dump_frames(dump):
            if f.natoms != params["n"]:
                reason = f"the jam dumped at step {f.timestep} has {f.natoms} disks, not {params['n']}"
                break
            xy = np.c_[f["x"], f["y"]]
            pair = max_overlap(xy, f["radius"])
            wall = max(0.0, float(wall_overlaps(xy, f["radius"], panels).max()))
            rows.append(f"{f.timestep},{pair / d:.6g},{wall / d:.6g}")
            if wall > wall_bound:
                reason = (f"a disk overlaps the silo's wall by {wall:.3g} cm ({wall / d:.3g} d_ave) in the jam dumped "
                          f"at step {f.timestep}, more than protocol.max_wall_overlap = {wall_bound / d:g} d_ave")
                break
            if pair > bound:
                reason = (f"disks overlap by {pair:.3g} cm in the jam dumped at step {f.timestep}, more than "
                          f"protocol.max_overlap = {bound / d:g} d_ave")
                break
    except ParseError as exc:
        reason = str(exc)
    (run / JAM_OVERLAPS).write_text("\n".join(rows) + "\n", encoding="utf-8")
    return reason


def pair_overlaps(xy: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """r_i + r_j - |x_i - x_j| of every overlapping pair i < j (cell list of width 2 r_max)."""
    cell = 2.0 * radius.max()
    keys = np.floor(xy / cell).astype(np.int64)
    buckets: dict = {}
    for idx, key in enumerate(map(tuple, keys)):
        buckets.setdefault(key, []).append(idx)
    found = []
    for (cx, cy), members in buckets.items():
        near = [j for dx in (-1, 0, 1) for dy in (-1, 0, 1) for j in buckets.get((cx + dx, cy + dy), ())]
        a, b = np.asarray(members), np.asarray(near)
        d = np.linalg.norm(xy[a][:, None] - xy[b][None], axis=-1)
        ov = radius[a][:, None] + radius[b][None] - d
        found.append(ov[(a[:, None] < b[None]) & (ov > 0)])
    return np.concatenate(found) if found else np.zeros(0)


def max_overlap(xy: np.ndarray, radius: np.ndarray) -> float:
    """Largest overlap of any pair (0 when nothing touches)."""
    ov = pair_overlaps(xy, radius)
    return float(ov.max()) if len(ov) else 0.0


def run_deck(deck: Path, out: Path, log=sys.stderr, np_: int = 1, overwrite: bool = False,
             segment: int = 0, previous: Path | None = None) -> Path:
    deck, out = Path(deck), Path(out)
    if out.exists() and not overwrite:
        raise RunError(f"{out} exists: a finished run is never replaced unless asked (--overwrite)")
    missing = [f for f in DECK_FILES if not (deck / f).is_file()]
    if missing:
        raise RunError(f"deck folder {deck} lacks {', '.join(missing)}")
    with open(deck / "params.json", encoding="utf-8") as fh:
        params = json.load(fh)
    if not 0 <= segment < params["n_segments"]:
        raise RunError(f"segment {segment} does not exist: the run has {params['n_segments']} segments")
    if segment > 0:
        if previous is None:
            raise RunError(f"segment {segment} needs the previous segment's folder (--previous)")
        for f in SEGMENT_FILES:
            if not (Path(previous) / f).is_file():
                raise RunError(f"{previous} lacks {f}: segment {segment - 1} did not end at a jam")
    out.parent.mkdir(parents=True, exist_ok=True)
    lock = open(out.with_name(out.name + ".lock"), "w")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        lock.close()
        raise RunError(f"{out}: another process is running this segment") from None
    try:
        return _run_locked(deck, out, log, np_, segment, previous, params)
    finally:
        Path(lock.name).unlink(missing_ok=True)
        lock.close()


def _run_locked(deck: Path, out: Path, log, np_: int, segment: int, previous, params: dict) -> Path:
    partial = out.with_name(out.name + ".partial")
    failed = out.with_name(out.name + ".failed")
    if partial.exists():
        print(f"found a partly written segment {partial} (a killed run): it is redone from its start",
              file=log, flush=True)
        shutil.rmtree(partial)
    if failed.exists():
        shutil.rmtree(failed)
    partial.mkdir(parents=True)
    for f in DECK_FILES:
        shutil.copy2(deck / f, partial / f)
    if segment > 0:
        for f in SEGMENT_FILES:
            shutil.copy2(Path(previous) / f, partial / f.replace(".seg", ".prev"))

    tail: collections.deque[str] = collections.deque(maxlen=TAIL_LINES)
    errors: list[str] = []
    proc = subprocess.Popen(liggghts_command(np_, segment, params.get("engine", "liggghts")), cwd=partial, env=liggghts_environment(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, errors="replace", preexec_fn=die_with_parent(signal.SIGKILL))
    assert proc.stdout is not None
    start = time.monotonic()
    events, seen = [], 0  # (wall seconds, kind, index) of every event of events.txt, stamped when the deck reports it
    for line in proc.stdout:
        line = line.rstrip("\n")
        tail.append(line)
        if _interesting(line):
            wall = time.monotonic() - start
            print(f"[{wall:9.1f} s wall] {line}", file=log, flush=True)
            if "ERROR" in line or "WARNING" in line:
                errors.append(line)
            seen = _stamp_events(partial / "events.txt", seen, wall, events)
    cpu = reap(proc)
    status = proc.returncode
    (partial / "screen.tail").write_text("\n".join(tail) + "\n", encoding="utf-8")
    wall = time.monotonic() - start
    _stamp_events(partial / "events.txt", seen, wall, events)
    timing = {"wall_s": wall, "cpu_s": cpu, "ranks": np_, "events": events}
    (partial / TIMING).write_text(json.dumps(timing, indent=2) + "\n", encoding="utf-8")

    end = last_event(partial / "events.txt")
    want = "segment" if segment < params["n_segments"] - 1 else "done"
    reason = None
    engine = ENGINE_NAME[params.get("engine", "liggghts")]
    if status != 0:
        reason = f"{engine} exited with status {status}"
    elif errors:
        reason = f"{engine} reported: {errors[0]}"
    elif end is None or end[0] != "end":
        reason = f"the run did not reach an end event (last event: {' '.join(end) if end else 'none'})"
    elif end[-1] == "max_time":
        reason = (f"the run reached protocol.max_time = {params['max_time']:g} s of simulated time after "
                  f"{int(end[1]) - 1} avalanches (never jammed again, or too slow): raise max_time or lower avalanches")
    elif end[-1] != want:
        reason = f"segment {segment} ended with '{end[-1]}', expected '{want}'"
    else:
        reason = check_jams(partial, params)
    if reason:
        print(f"---- last lines of the {engine} screen output ----", file=log)
        print("\n".join(tail), file=log, flush=True)
        partial.rename(failed)
        raise RunError(f"{deck}: {reason}; the run folder is kept as {failed}", reason)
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
    ap.add_argument("--segment", type=int, default=0, help="segment number (0 starts from the data file)")
    ap.add_argument("--previous", default=None, help="the previous segment's run folder (for --segment > 0)")
    args = ap.parse_args(argv)
    log = open(args.log, "a", encoding="utf-8") if args.log else sys.stderr
    try:
        run_deck(Path(args.deck), Path(args.out), log=log, np_=args.np, overwrite=args.overwrite,
                 segment=args.segment, previous=Path(args.previous) if args.previous else None)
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
