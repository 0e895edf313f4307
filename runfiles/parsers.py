"""Parsers of what a silo deck writes.  They return plain data and trust nothing.

- `read_events(path)`: the deck's own event log `events.txt` -> DataFrame
  (kind, index, time [s], exits, vmax [cm/s], reason).  Exit counts are exact.
- `read_exits(path)`: `fix massflow/mesh ... file exits.txt writeTime` -> DataFrame
  (id, time, diameter, x, y, z, vx, vy, vz).  LIGGGHTS prints these with `%4.4g`,
  so `time` has 4 significant digits: order crossings by row, never by time.
- `read_reinjections(path)`: `reinjected.txt` -> DataFrame (exits, time, x, y, mass).
- `iter_dump_frames(path)`: frames of a LIGGGHTS custom dump -> `DumpFrame`s.
- `read_params(run_dir)`: the run's `params.json` (derived parameters, cgs).
- `read_engine_log(path)`: the timing an engine's log prints at the end of each `run`
  (LIGGGHTS 3.8 and LAMMPS) -> `EngineLog` (one row per run: loop time [s], steps,
  atoms, the breakdown's section times [s]).

Malformed input raises a subclass of `ParseError` whose message names the
file and the line.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np
import pandas as pd

EVENT_KINDS = ("relaxed", "open", "resume", "jam", "tap", "tapend", "end", "error")
END_REASONS = ("done", "max_time", "segment")


class ParseError(ValueError):
    """Malformed or truncated output; the message names file and line."""

    def __init__(self, path, line: int | None, what: str):
        self.path, self.line = str(path), line
        where = f"{path}, line {line}" if line is not None else str(path)
        super().__init__(f"{where}: {what}")


class EventsFormatError(ParseError):
    pass


class ExitsFormatError(ParseError):
    pass


class ReinjectionFormatError(ParseError):
    pass


class DumpFormatError(ParseError):
    pass


class EngineLogFormatError(ParseError):
    pass


def _lines(path: Path, error_type):
    """Yield (line number, text) of a text file; a last line without newline is a truncation."""
    path = Path(path)
    if not path.is_file():
        raise error_type(path, None, "file does not exist")
    with open(path, "rb") as fh:
        data = fh.read()
    if b"\0" in data:
        raise error_type(path, None, "binary data (NUL bytes) in a text output file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise error_type(path, line, "not UTF-8 text") from exc
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    elif lines:
        raise error_type(path, len(lines), "last line has no newline: the file is truncated")
    for i, line in enumerate(lines, start=1):
        yield i, line


def _number(path, line_no, token, error_type, what, integer=False):
    try:
        value = int(token) if integer else float(token)
    except ValueError:
        raise error_type(path, line_no, f"{what} {token!r} is not {'an integer' if integer else 'a number'}") from None
    if not integer and not math.isfinite(value):
        raise error_type(path, line_no, f"{what} {token!r} is not finite")
    return value


def read_events(path) -> pd.DataFrame:
    """The deck's event log; checks kinds, field counts and that exits and times never decrease."""
    rows = []
    last_exits, last_time = 0, -math.inf
    seen_header = False
    for no, line in _lines(path, EventsFormatError):
        if line.startswith("#"):
            seen_header = True
            continue
        if not line.strip():
            continue
        if not seen_header:
            raise EventsFormatError(path, no, "no '# silo-jamming events' header before the first event: not an events file")
        tok = line.split()
        kind = tok[0]
        if kind not in EVENT_KINDS:
            raise EventsFormatError(path, no, f"unknown event kind {kind!r} (expected one of {', '.join(EVENT_KINDS)})")
        want = 6 if kind in ("end", "error") else 5
        if len(tok) != want:
            raise EventsFormatError(path, no, f"event {kind!r} has {len(tok)} fields, expected {want}")
        index = _number(path, no, tok[1], EventsFormatError, "index", integer=True)
        time = _number(path, no, tok[2], EventsFormatError, "time")
        exits = _number(path, no, tok[3], EventsFormatError, "exit count", integer=True)
        vmax = _number(path, no, tok[4], EventsFormatError, "v_max")
        if exits < last_exits:
            raise EventsFormatError(path, no, f"exit count decreases from {last_exits} to {exits}")
        if time < last_time:
            raise EventsFormatError(path, no, f"time decreases from {last_time} to {time}")
        reason = tok[5] if want == 6 else ""
        if kind == "end" and reason not in END_REASONS:
            raise EventsFormatError(path, no, f"unknown end reason {reason!r}")
        last_exits, last_time = exits, time
        rows.append((kind, index, time, exits, vmax, reason))
    if not seen_header:
        raise EventsFormatError(path, None, "empty file: no header and no event")
    return pd.DataFrame(rows, columns=["kind", "index", "time", "exits", "vmax", "reason"])


EXIT_COLUMNS = ["id", "time", "diameter", "x", "y", "z", "vx", "vy", "vz"]


def read_exits(path) -> pd.DataFrame:
    """One row per crossing of the counting plane, in the order LIGGGHTS wrote them."""
    ids, values = [], []
    header = False
    for no, line in _lines(path, ExitsFormatError):
        if line.startswith("#"):
            if "ID" in line and "time" in line:
                header = True
                continue
            raise ExitsFormatError(path, no, "unexpected comment line")
        if not header:
            raise ExitsFormatError(path, no, "no massflow/mesh header '# ID time diameter ...' (was writeTime set?)")
        tok = line.split()
        if len(tok) != 9:
            raise ExitsFormatError(path, no, f"{len(tok)} fields, expected 9 (ID time diameter x y z u v w)")
        ids.append(_number(path, no, tok[0], ExitsFormatError, "ID", integer=True))
        values.append([_number(path, no, t, ExitsFormatError, name) for t, name in zip(tok[1:], EXIT_COLUMNS[1:])])
    if not header:
        raise ExitsFormatError(path, None, "empty file: no massflow/mesh header")
    arr = np.asarray(values, dtype=float).reshape(-1, 8)
    df = pd.DataFrame(arr, columns=EXIT_COLUMNS[1:])
    df.insert(0, "id", np.asarray(ids, dtype=np.int64))
    return df


def read_exit_files(run_dir) -> pd.DataFrame:
    """exits.txt, or the per-process exits.txt.N files of an MPI run (merged, ordered by their time)."""
    run_dir = Path(run_dir)
    single = run_dir / "exits.txt"
    if single.exists():
        return read_exits(single)
    parts = sorted(run_dir.glob("exits.txt.*"), key=lambda p: int(p.suffix[1:]) if p.suffix[1:].isdigit() else -1)
    if not parts:
        raise ExitsFormatError(single, None, "file does not exist (nor per-process exits.txt.N files)")
    frames = [read_exits(p) for p in parts]
    return pd.concat(frames, ignore_index=True).sort_values("time", kind="stable").reset_index(drop=True)


def read_reinjections(path) -> pd.DataFrame:
    rows = []
    header = False
    expected = None  # a later segment starts where the previous one stopped
    for no, line in _lines(path, ReinjectionFormatError):
        if line.startswith("#"):
            header = True
            continue
        if not header:
            raise ReinjectionFormatError(path, no, "no '# silo-jamming re-injections' header")
        tok = line.split()
        if len(tok) != 5:
            raise ReinjectionFormatError(path, no, f"{len(tok)} fields, expected 5 (exits time x y mass)")
        n = _number(path, no, tok[0], ReinjectionFormatError, "exit count", integer=True)
        expected = n if expected is None else expected
        if n != expected:
            raise ReinjectionFormatError(path, no, f"exit count {n}, expected {expected}: a re-injection is missing or repeated")
        expected += 1
        rows.append([n] + [_number(path, no, t, ReinjectionFormatError, "value") for t in tok[1:]])
    if not header:
        raise ReinjectionFormatError(path, None, "empty file: no header")
    return pd.DataFrame(rows, columns=["exits", "time", "x", "y", "mass"])


@dataclass(frozen=True)
class DumpFrame:
    """One snapshot of a LIGGGHTS custom dump; `columns` maps the ITEM: ATOMS names to arrays."""

    timestep: int
    box: np.ndarray  # (3, 2) lo/hi bounds
    columns: dict

    @property
    def natoms(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]


def iter_dump_frames(path) -> Iterator[DumpFrame]:
    """Frames of a custom dump; the atom count may change between frames; a truncated frame is an error."""
    path = Path(path)
    it = iter(_lines(path, DumpFormatError))

    def expect(marker):
        try:
            no, line = next(it)
        except StopIteration:
            raise DumpFormatError(path, None, f"file ends before '{marker}': truncated frame") from None
        if not line.startswith(marker):
            raise DumpFormatError(path, no, f"expected '{marker}', found {line[:40]!r}")
        return no, line

    def value_line(what):
        try:
            no, line = next(it)
        except StopIteration:
            raise DumpFormatError(path, None, f"file ends before the {what}: truncated frame") from None
        return no, line

    frames = 0
    while True:
        try:
            no, line = next(it)
        except StopIteration:
            break
        if not line.strip():
            continue
        if not line.startswith("ITEM: TIMESTEP"):
            raise DumpFormatError(path, no, f"expected 'ITEM: TIMESTEP', found {line[:40]!r}")
        no, line = value_line("timestep")
        timestep = _number(path, no, line.strip(), DumpFormatError, "timestep", integer=True)
        expect("ITEM: NUMBER OF ATOMS")
        no, line = value_line("atom count")
        natoms = _number(path, no, line.strip(), DumpFormatError, "atom count", integer=True)
        expect("ITEM: BOX BOUNDS")
        box = []
        for _ in range(3):
            no, line = value_line("box bounds")
            tok = line.split()
            if len(tok) < 2:
                raise DumpFormatError(path, no, "box bounds need two numbers")
            box.append([_number(path, no, t, DumpFormatError, "box bound") for t in tok[:2]])
        no, line = expect("ITEM: ATOMS")
        names = line.split()[2:]
        if not names or len(set(names)) != len(names):
            raise DumpFormatError(path, no, "ITEM: ATOMS needs distinct column names")
        data = np.empty((natoms, len(names)))
        for k in range(natoms):
            try:
                no, line = next(it)
            except StopIteration:
                raise DumpFormatError(path, None, f"frame at timestep {timestep} has {k} of {natoms} atoms: truncated") from None
            if line.startswith("ITEM:"):
                raise DumpFormatError(path, no, f"frame at timestep {timestep} declares {natoms} atoms but has {k}")
            tok = line.split()
            if len(tok) != len(names):
                raise DumpFormatError(path, no, f"{len(tok)} values, expected {len(names)} ({' '.join(names)})")
            try:
                data[k] = [float(t) for t in tok]
            except ValueError:
                raise DumpFormatError(path, no, f"non-numeric value in {line[:60]!r}") from None
        cols = {}
        for j, name in enumerate(names):
            col = data[:, j]
            cols[name] = col.astype(np.int64) if name in ("id", "type") else col
        frames += 1
        yield DumpFrame(timestep=timestep, box=np.asarray(box), columns=cols)
    if frames == 0:
        raise DumpFormatError(path, None, "no frame in the dump file")


def read_params(run_dir) -> dict:
    path = Path(run_dir) / "params.json"
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except FileNotFoundError:
        raise ParseError(path, None, "file does not exist: not a rendered deck or run folder") from None
    except json.JSONDecodeError as exc:
        raise ParseError(path, exc.lineno, f"invalid JSON: {exc.msg}") from None


# the sections of the timing breakdown, by the names the engines print: LIGGGHTS 3.8 prints Pair, Neigh,
# Comm, Outpt and Other (its fixes, walls and integration are in Other); LAMMPS prints Modify for the fixes
# and Other for the rest.  Bond and Kspace appear only in decks that have them.
LOG_SECTIONS = {"Pair": "pair", "Bond": "bond", "Kspace": "kspace", "Neigh": "neigh", "Comm": "comm",
                "Outpt": "output", "Output": "output", "Modify": "modify", "Other": "other"}
RUN_COLUMNS = ["line", "loop_s", "procs", "steps", "atoms", "cpu_use"] + list(dict.fromkeys(LOG_SECTIONS.values()))
_LOOP = re.compile(r"Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms(?:,.*)?")
_LIGGGHTS_SECTION = re.compile(r"(\w+)\s+time \(%\) = (\S+) \((\S+)\)")
_CPU_USE = re.compile(r"(\S+)% CPU use with .*")


@dataclass(frozen=True)
class EngineLog:
    """The timing of every `run` of an engine's log.  `runs` has one row per run, in RUN_COLUMNS: the
    line of its 'Loop time' line, the loop's wall seconds, MPI ranks, steps, atoms at its end, the share
    of a core the loop had by LAMMPS' own count (cpu_use, 0-1; NaN in LIGGGHTS, which does not print
    it), and the wall seconds of each section of the breakdown (NaN for a section the engine did not
    print, and for every section of a run without a breakdown: `run ... post no`)."""

    path: str
    runs: pd.DataFrame


def read_engine_log(path) -> EngineLog:
    """The timing the engine prints after each `run` of a LIGGGHTS or LAMMPS log.

    Each run prints 'Loop time of T on P procs for S steps with N atoms'; with `post yes` a breakdown
    follows it, one line per section in LIGGGHTS ('Pair  time (%) = t (pct)') and a table in LAMMPS
    ('Section | min time | avg time | max time | %varavg | %total', whose avg is taken).  A breakdown
    ends at its Other line; one cut short, one without its run, a second one for a run, or a section
    name not in LOG_SECTIONS is an error naming the line."""
    rows: list[dict] = []
    table = None  # the run whose breakdown is being read: (line where it began, "liggghts" | "lammps")
    lammps_rows = False  # inside a LAMMPS table, past its header and its line of dashes

    def number(no, token, what):
        value = _number(path, no, token, EngineLogFormatError, what)
        if value < 0:
            raise EngineLogFormatError(path, no, f"{what} {token!r} is negative")
        return value

    def section(no, name, seconds):
        if name not in LOG_SECTIONS:
            raise EngineLogFormatError(path, no, f"unknown section {name!r} of the timing breakdown "
                                                 f"(expected one of {', '.join(LOG_SECTIONS)})")
        run = rows[-1]
        key = LOG_SECTIONS[name]
        if not math.isnan(run[key]):
            raise EngineLogFormatError(path, no, f"section {name!r} twice in the breakdown of the run at line {run['line']}")
        run[key] = seconds

    for no, line in _lines(path, EngineLogFormatError):
        text = line.strip()
        if table is not None:
            began, kind = table
            if kind == "liggghts":
                m = _LIGGGHTS_SECTION.fullmatch(text)
                if not m:
                    raise EngineLogFormatError(path, no, f"the timing breakdown begun at line {began} is cut short: "
                                                         f"expected a 'NAME time (%) = t (pct)' line, found {text[:60]!r}")
                section(no, m.group(1), number(no, m.group(2), f"{m.group(1)} time"))
                if m.group(1) == "Other":
                    table = None
                continue
            if not lammps_rows:
                if text.startswith("Section |"):
                    continue
                if text and set(text) == {"-"}:
                    lammps_rows = True
                    continue
                raise EngineLogFormatError(path, no, f"the timing breakdown begun at line {began} has no "
                                                     f"'Section |' header and line of dashes, found {text[:60]!r}")
            fields = [f.strip() for f in text.split("|")]
            if len(fields) != 6:
                raise EngineLogFormatError(path, no, f"the timing breakdown begun at line {began} is cut short: "
                                                     f"expected a row 'NAME | min | avg | max | %varavg | %total', found {text[:60]!r}")
            section(no, fields[0], number(no, fields[2], f"{fields[0]} avg time"))
            if fields[0] == "Other":
                table, lammps_rows = None, False
            continue
        if text.startswith("Loop time of"):
            m = _LOOP.fullmatch(text)
            if not m:
                raise EngineLogFormatError(path, no, f"malformed loop line {text[:80]!r} (expected 'Loop time of T on P "
                                                     f"procs for S steps with N atoms')")
            rows.append({"line": no, "loop_s": number(no, m.group(1), "loop time"),
                         "procs": _number(path, no, m.group(2), EngineLogFormatError, "procs", integer=True),
                         "steps": _number(path, no, m.group(3), EngineLogFormatError, "steps", integer=True),
                         "atoms": _number(path, no, m.group(4), EngineLogFormatError, "atoms", integer=True),
                         "cpu_use": math.nan, **{k: math.nan for k in RUN_COLUMNS[6:]}})
            continue
        begins = None
        if _LIGGGHTS_SECTION.fullmatch(text):
            begins = "liggghts"
        elif text == "MPI task timing breakdown:":
            begins = "lammps"
        elif m := _CPU_USE.fullmatch(text):
            if not rows:
                raise EngineLogFormatError(path, no, "a '% CPU use' line before any 'Loop time' line")
            rows[-1]["cpu_use"] = number(no, m.group(1), "CPU use") / 100.0
            continue
        if begins is None:
            continue
        if not rows:
            raise EngineLogFormatError(path, no, "a timing breakdown before any 'Loop time' line")
        if any(not math.isnan(rows[-1][k]) for k in RUN_COLUMNS[6:]):
            raise EngineLogFormatError(path, no, f"a second timing breakdown for the run at line {rows[-1]['line']}")
        table = (no, begins)
        if begins == "liggghts":
            m = _LIGGGHTS_SECTION.fullmatch(text)
            section(no, m.group(1), number(no, m.group(2), f"{m.group(1)} time"))
            if m.group(1) == "Other":
                table = None
    if table is not None:
        raise EngineLogFormatError(path, table[0], "the file ends inside the timing breakdown that begins here: truncated")
    runs = pd.DataFrame(rows, columns=RUN_COLUMNS)
    for col in ("line", "procs", "steps", "atoms"):
        runs[col] = runs[col].astype(np.int64)
    return EngineLog(path=str(path), runs=runs)
