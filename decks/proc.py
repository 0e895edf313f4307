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


def liggghts_exe() -> str:
    """The LIGGGHTS binary every part of the project runs: $SILO_LIGGGHTS, or `liggghts` on the PATH."""
    return os.environ.get("SILO_LIGGGHTS", "liggghts")
