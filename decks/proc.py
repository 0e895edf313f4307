"""Child processes that do not outlive their parent."""

from __future__ import annotations

import ctypes
import os
import signal

_PR_SET_PDEATHSIG = 1


def die_with_parent(sig: int = signal.SIGTERM):
    """A `preexec_fn` for subprocess: the child gets `sig` when its parent dies, even by kill -9 (Linux).

    Kept across exec (stdbuf, mpirun), so a killed runner or campaign leaves no LIGGGHTS behind."""
    def preexec():
        try:
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(_PR_SET_PDEATHSIG, int(sig))
        except (OSError, AttributeError):
            pass
    return preexec


def descendants(pid: int) -> list[int]:
    """The pids of every process below `pid` (Linux /proc), parents before their children."""
    children: dict[int, list[int]] = {}
    for stat in os.scandir("/proc"):
        if not stat.name.isdigit():
            continue
        try:
            with open(f"/proc/{stat.name}/stat", encoding="utf-8", errors="replace") as fh:
                ppid = int(fh.read().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue  # gone meanwhile
        children.setdefault(ppid, []).append(int(stat.name))
    out, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(0), []):
            out.append(child)
            todo.append(child)
    return out


def signal_tree(pid: int, sig: int = signal.SIGTERM, passes: int = 3) -> None:
    """Send `sig` to `pid` and to everything below it: a Snakemake told SIGTERM alone lets its running
    job finish (up to an hour of LIGGGHTS), so its shell, decks.run and LIGGGHTS are told too.  A few
    passes catch a process that was being started during the first."""
    seen: set[int] = set()
    for _ in range(passes):
        new = [p for p in [pid, *descendants(pid)] if p not in seen]
        if not new:
            break
        for p in new:
            try:
                os.kill(p, sig)
            except ProcessLookupError:
                pass
        seen.update(new)


def liggghts_exe() -> str:
    """The LIGGGHTS binary every part of the project runs: $SILO_LIGGGHTS, or `liggghts` on the PATH."""
    return engine_exe("liggghts")


ENGINE_EXE = {"liggghts": ("SILO_LIGGGHTS", "liggghts"), "lammps": ("SILO_LAMMPS", "lmp")}
ENGINE_NAME = {"liggghts": "LIGGGHTS", "lammps": "LAMMPS"}  # as messages name the engines


def engine_exe(engine: str) -> str:
    """The binary of an engine (config `engine`): $SILO_LIGGGHTS or `liggghts`, $SILO_LAMMPS or `lmp`."""
    if engine not in ENGINE_EXE:
        raise ValueError(f"unknown engine {engine!r} (have: {', '.join(ENGINE_EXE)})")
    var, default = ENGINE_EXE[engine]
    return os.environ.get(var, default)
