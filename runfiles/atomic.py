"""Files written whole or not at all: a temporary name in the same folder, then a rename."""

from __future__ import annotations

import os
from pathlib import Path


def write_text_atomic(path, text: str) -> Path:
    """Write `text` to `path` so that a reader (or a kill at any moment) sees the old file or the new one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def write_bytes_atomic(path, data: bytes) -> Path:
    """Bytes (a copied figure) written whole or not at all."""
    return replace_with(path, lambda tmp: Path(tmp).write_bytes(data))


def write_csv_atomic(df, path) -> Path:
    """A DataFrame as CSV (no index), written whole or not at all."""
    return write_text_atomic(path, df.to_csv(index=False))


def replace_with(path, write) -> Path:
    """Call write(tmp) for a temporary file next to `path` (keeping its suffix), then rename it to `path`:
    for writers that want a file name (e.g. matplotlib's savefig)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        write(tmp)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return path



def write_together(writers: dict) -> list[Path]:
    """{path: write(tmp)}: call every writer on a temporary file next to its path, and only when all have
    succeeded rename each into place, so that a failing writer leaves every old file as it was (a set of
    pages and figures is not left half old, half new).  The temporary files are removed either way."""
    staged = {}
    try:
        for path, write in writers.items():
            path = Path(path)
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(f".{path.stem}.{os.getpid()}.stage{path.suffix}")
            staged[path] = tmp
            write(tmp)
        for path, tmp in staged.items():
            tmp.replace(path)
    finally:
        for tmp in staged.values():
            tmp.unlink(missing_ok=True)
    return list(staged)
