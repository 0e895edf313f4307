"""The ledger: the committed record of finished runs, from which the paper's figures are made.

    data/<dataset>/dataset.json            the data set: preset, physics hash, LIGGGHTS, the physics
    data/<dataset>/R3.60/seed<seed>.csv    one run's avalanches (the columns of runfiles.avalanches)
    data/<dataset>/R3.60/seed<seed>.json   its provenance record

A run may be the finished prefix of its chain: the record says how many segments ended.  Every
file is written under a temporary name and renamed; a record is only ever replaced by one of the
same run with more segments, never fewer, and never by another physics.  A harvest writes the
table as .seed<seed>.csv.pending, then the record (the commit point), then renames the table:
`recover` finishes or undoes one that a kill stopped, and `check` names a committed pending table.

    python -m postproc.storage.ledger check data/fast            exit 1, naming the file, on any problem
    python -m postproc.storage.ledger table data/fast --out A.csv one table (refuses mixed physics)
    python -m postproc.storage.ledger packing data/fast --runs results/fast/runs [DIR ...]
                                                          φ near the opening, for records harvested without it
    python -m postproc.storage.ledger move data/fast data/other   every run of one data set into another of its physics
    python -m postproc.storage.ledger recover data/fast           finish or undo the harvests a kill stopped
    python -m postproc.storage.ledger amend-limits data/fast      drop the hash's fixed limits from an old dataset.json

`check` refuses a record whose physics hash is not its data set's (or another record's), a table
that does not match its record (avalanche or null count, R, seed, checksum), a table without a
record or a record without a table, and a seed that appears twice at one R.  Of a run's record it
compares R and seed with its folder and file names (R3.60/seed<seed>); no field is compared with the
data set's folder name.  `move` renames the one field that names the data set, `dataset` (in each
record and in dataset.json), and keeps the old names in `moved_from`.

A table's columns are those of runfiles.avalanches (R, seed, index, size, start, end, null) and,
for runs harvested with their arches, the arch that ended each avalanche
(`arch_columns`; the record's `arches` says how many rows have one and why the others do not):

    arch_n          disks in the blocking arch of the jam that ended the avalanche (0: that frame has
                    no arch; empty: no dumped frame of that jam, see the record)
    arch_max_angle  its largest angle [degrees] (postproc.frames.arches; > 180 a defect); empty with < 3 disks
    arch_convex     True when no angle exceeds 180 degrees (so for 1 or 2 disks); empty without an arch
    arch_span       horizontal distance between the centres of its end disks [cm]; empty without an arch
    tap_broke       did the next tap break it: the next avalanche is not null (empty on the last row)
    arch_height     the highest centre of an arch disk above the bottom [cm] (the aspect ratio is
                    arch_height / (arch_span / 2)); empty without an arch.  Tables harvested before it
                    end at tap_broke, and keep that form until their run gains segments and is
                    harvested again.

Tables of all three forms check and load together; `load` gives the avalanche columns only, and
`load_arches` leaves arch_height empty for the tables without it.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime as _dt
import functools
import hashlib
import json
import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from decks.provenance import BOOKKEEPING, LIMITS, without_limits
from runfiles.names import TIMING
from settings.config import with_defaults

from postproc.base.avalanche_csv import TableError, read_tables
from postproc.frames.arches import ArchInputError, Silo, check_frame, find_arch, frame_arrays
from postproc.frames.packing import orifice_packing
from runfiles.atomic import write_bytes_atomic, write_text_atomic
from runfiles.avalanches import COLUMNS, SequenceError, run_table
from runfiles.conservation import check_segment
from runfiles.parsers import DumpFormatError, ParseError, iter_dump_frames, read_events

DATASET_FILE = "dataset.json"
MOVED_FROM = "moved_from"  # a record's earlier data set names, oldest first (`move`)
RUN_NAME = re.compile(r"^seed(\d+)\.(csv|json)$")
R_NAME = re.compile(r"^R(\d+\.\d+)$")
DATASET_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")  # a data set folder's name (config.yaml's plans' dataset)


class LedgerError(ValueError):
    """The ledger is inconsistent, or a write would lose or mix data."""


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()


def _sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _text_sha256(text: str) -> str:
    """The checksum a record keeps of its table's CSV text."""
    return hashlib.sha256(text.encode()).hexdigest()


def _read_json(path: Path) -> dict:
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except (OSError, json.JSONDecodeError) as exc:
        raise LedgerError(f"{path}: not a readable JSON record ({exc})") from None


def run_paths(ledger: Path, R: str, seed: int) -> tuple[Path, Path]:
    """(table, record) of one run; R is the canonical text, e.g. '3.60'."""
    folder = Path(ledger) / f"R{R}"
    return folder / f"seed{seed}.csv", folder / f"seed{seed}.json"


def files_digest(root: Path, folders) -> str:
    """SHA-256 (first 12 hex digits) of every file under each of `folders` in turn: each file's name
    relative to `root`, then its bytes."""
    h = hashlib.sha256()
    for folder in folders:
        for path in sorted(Path(folder).rglob("*")):
            if path.is_file():
                h.update(f"== {path.relative_to(root)}\n".encode())
                h.update(path.read_bytes())
    return h.hexdigest()[:12]


def dataset_digest(folder: Path) -> str:
    """The digest of one data set folder, its files named relative to it."""
    return files_digest(folder, [folder])


def datasets_of_physics(data: Path, physics_hash: str) -> list[Path]:
    """The data set folders under `data` whose dataset.json records this physics hash, in name order."""
    return [rec.parent for rec in sorted(Path(data).glob(f"*/{DATASET_FILE}"))
            if _read_json(rec).get("physics_hash") == physics_hash]


def dataset_record(ledger: Path) -> dict:
    """A ledger folder's dataset.json: its name, preset, physics hash, engine version line and physics."""
    path = Path(ledger) / DATASET_FILE
    if not path.exists():
        raise LedgerError(f"{path}: missing (the data set's preset and physics hash)")
    rec = _read_json(path)
    if isinstance(rec.get("physics"), dict):
        rec["physics"] = without_limits(rec["physics"])  # the runs' limits are in their own records
    return rec


def recorded_run(ledger: Path, R: str, seed: int) -> dict | None:
    """The record of one run in the ledger (R the canonical text, e.g. '3.60'), or None if it has none."""
    rec_path = run_paths(ledger, R, seed)[1]
    return _read_json(rec_path) if rec_path.exists() else None


# ---------------------------------------------------------------- writing

def _dotted(mapping: dict, key: str):
    """The value of a dotted key ('protocol.max_overlap') in a nested mapping, or None."""
    for part in key.split("."):
        mapping = mapping.get(part) if isinstance(mapping, dict) else None
    return mapping


def differing_keys(a: dict, b: dict, prefix: str = "") -> list[str]:
    """The dotted keys whose values differ between two nested mappings."""
    out = []
    for key in sorted(set(a) | set(b)):
        va, vb = a.get(key), b.get(key)
        if isinstance(va, dict) and isinstance(vb, dict):
            out += differing_keys(va, vb, f"{prefix}{key}.")
        elif va != vb:
            out.append(f"{prefix}{key}")
    return out


def open_dataset(ledger: Path, dataset: dict) -> dict:
    """The data set's description, created from `dataset` if new; refuses another physics.  Runs of
    another preset that renders the same physics (the same hash) join it: a data set is one physics,
    and each run's record names the preset that made it.

    `dataset` holds at least dataset, preset, physics_hash, liggghts_version and physics."""
    ledger = Path(ledger)
    path = ledger / DATASET_FILE
    if path.exists():
        have = _read_json(path)
        if have.get("physics_hash") != dataset["physics_hash"]:
            raise LedgerError(
                f"{path}: this data set holds physics_hash {have.get('physics_hash')!r}, the runs to add (preset "
                f"{dataset['preset']!r}) have {dataset['physics_hash']!r}. A change of physics starts a new data set "
                "and the old one stays as it is: give the new one another name (a plan's dataset, ./run campaign "
                "--dataset NAME, or a new preset in config.yaml)")
        if "physics" in have and "physics" in dataset:
            # runs join only with the data set's guards as well, whichever preset made them: the overlap bounds
            # that check a run are recorded but not hashed, and runs censored otherwise are another data set
            old, new = (without_limits(with_defaults(d["physics"])) for d in (have, dataset))
            differ = differing_keys(old, new)
            if differ:
                values = "; ".join(f"{k}: {_dotted(old, k)!r} recorded, {_dotted(new, k)!r} now" for k in differ)
                raise LedgerError(f"{path}: the runs to add (preset {dataset['preset']!r}) have the data set's physics "
                                  f"hash but other values of {', '.join(differ)} ({values}): give them another data set")
        return have
    desc = dict(dataset, created=_now())
    write_text_atomic(path, json.dumps(desc, indent=2, sort_keys=True) + "\n")
    return desc


def finished_segments(chain: Path) -> list[Path]:
    """seg000, seg001, ... of a chain folder that ended cleanly, up to the first one missing."""
    out = []
    for k in range(1000):
        seg = Path(chain) / f"seg{k:03d}"
        if not (seg / "events.txt").is_file() or not (seg / TIMING).is_file():
            break
        out.append(seg)
    return out


# ---------------------------------------------------------------- the arch that ended each avalanche

ARCH_COLUMNS = ["arch_n", "arch_max_angle", "arch_convex", "arch_span", "tap_broke", "arch_height"]
TABLE_COLUMNS = COLUMNS + ARCH_COLUMNS  # a table harvested with its arches now (TABLE_FORMS: the older forms)
ARCH_COLUMNS_BEFORE_HEIGHT = ARCH_COLUMNS[:-1]  # the arch columns of tables harvested before arch_height
TABLE_FORMS = (COLUMNS, COLUMNS + ARCH_COLUMNS_BEFORE_HEIGHT, TABLE_COLUMNS)


@functools.lru_cache(maxsize=4096)
def _dump_arches(path: str, mtime_ns: int, size: int, silo: Silo) -> tuple:
    """(timestep, n_disks, max_angle, convex, span, why no arch, height) of every frame of one jam dump
    (postproc.frames.arches), cached on the file's identity like the packing, so that a campaign harvesting a
    chain after each segment analyses each finished segment's dump once.  A malformed, truncated or
    mismatched dump raises."""
    out = []
    for k, f in enumerate(iter_dump_frames(path)):
        xy, r, v, ids = frame_arrays(f, path, k)
        check_frame(xy, r, v, ids, silo, path, k, f.timestep)
        a = find_arch(xy, r, ids, silo)
        out.append((int(f.timestep), a.n_disks, a.max_angle, a.convex, a.span, a.reason, a.height))
    return tuple(out)


def segment_arches(seg: Path, silo: Silo) -> tuple[dict, str | None, bool]:
    """(timestep -> frame tuple of `_dump_arches`, why the segment's jams.dump gives no arches or None,
    whether the file is at least a readable dump, for the packing)."""
    dump = Path(seg) / "jams.dump"
    if not dump.is_file():
        return {}, f"{dump}: missing", False
    try:
        st = dump.stat()
        frames = _dump_arches(str(dump), st.st_mtime_ns, st.st_size, silo)
    except ArchInputError as exc:
        return {}, f"{exc} (its arches are not used)", True
    except DumpFormatError as exc:
        return {}, f"{exc} (its arches are not used)", False
    except Exception as exc:  # noqa: BLE001 -- the avalanches never depend on the dump: say why and go on
        return {}, f"{dump}: {type(exc).__name__}: {exc} (its arches are not used)", False
    steps = [f[0] for f in frames]
    if len(set(steps)) != len(steps):
        twice = sorted({s for s in steps if steps.count(s) > 1})
        return {}, (f"{dump}: {len(steps)} frames for {len(set(steps))} timesteps (step {twice[0]} twice: "
                    "written twice?); its arches are not used"), True
    return {f[0]: f for f in frames}, None, True


def arch_columns(table: pd.DataFrame, segs, params: dict) -> tuple[pd.DataFrame, dict, list[Path]]:
    """The ARCH_COLUMNS of a chain's avalanche table (`run_table` of `segs`), what the run's record says
    of them, and the segments' dumps that are readable (for the packing near the opening).

    Avalanche k ends at jam k+1 (runfiles.avalanches; jam 1 ends the first discharge, not in the table).
    The deck dumps jam j (its `njam`) into its segment's jams.dump when j is a multiple of
    output.jam_dump_every, at the jam's own step, and events.txt prints the jam's time as step*dt (the
    step count goes on across a restart).  So the frame of avalanche k is the frame of the dump of the
    segment where jam k+1 happened whose timestep is round(end / dt): matched by step, never by counting
    frames.  A row whose jam was not dumped (jam_dump_every), or whose segment's dump is missing or
    unusable or lacks that step, gets empty arch columns, and the record says why.  An arch-less frame
    gives arch_n 0 and empty angle, convexity and span.  tap_broke: the next avalanche is not null (the
    tap after the jam that ended this one broke it); empty on the last row, whose next tap is not in the
    table."""
    n = len(table)
    every = int(params.get("jam_dump_every", 1))
    problems, readable, frames, seg_of_jam = [], [], [], {}
    try:
        silo = Silo.from_params(params, Path(segs[0]) / "params.json")
        dt = float(params["dt"])
    except (ParseError, KeyError, TypeError, ValueError) as exc:
        silo = None
        problems.append(f"{Path(segs[0]) / 'params.json'}: no arches ({exc})")
    for s, seg in enumerate(map(Path, segs)):
        ev = read_events(seg / "events.txt")
        jams = [int(j) for j in ev.loc[ev.kind == "jam", "index"]]
        seg_of_jam.update((j, s) for j in jams)
        dumped = [j for j in jams if j % every == 0]
        skip = silo is None or (not dumped and not (seg / "jams.dump").exists())
        by_step, why, ok = ({}, None, False) if skip else segment_arches(seg, silo)
        frames.append(by_step)
        if ok:
            readable.append(seg / "jams.dump")
        if why and dumped:
            problems.append(why)
        if by_step:
            steps = {int(round(t / dt)) for t in ev.loc[ev.kind == "jam", "time"]}
            extra = sorted(set(by_step) - steps)
            if extra:
                problems.append(f"{seg / 'jams.dump'}: {len(extra)} frame(s) at a step that is no jam of the "
                                f"segment (step {extra[0]}): not used")
    arch_n = pd.array([pd.NA] * n, dtype="Int64")
    convex = pd.array([pd.NA] * n, dtype="boolean")
    max_angle, span, height = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    not_dumped = missing = 0
    absent: dict[int, list] = {}  # segment -> (jam, step) of the jams its usable dump lacks
    for row, (k, end) in enumerate(zip(table["index"], table["end"])):
        jam = int(k) + 1
        if jam % every:
            not_dumped += 1
            continue
        s = seg_of_jam[jam]
        f = frames[s].get(int(round(float(end) / dt))) if frames[s] else None
        if f is None:
            missing += 1
            if frames[s]:  # a usable dump without this jam (an unusable one is listed already)
                absent.setdefault(s, []).append((jam, int(round(float(end) / dt))))
            continue
        _, nd, ang, cvx, sp, _, h = f
        arch_n[row] = nd
        if nd:
            max_angle[row] = np.nan if ang is None else ang
            span[row], convex[row], height[row] = sp, cvx, h
    for s, lacking in absent.items():
        (jam, step), more = lacking[0], len(lacking) - 1
        problems.append(f"{Path(segs[s]) / 'jams.dump'}: no frame at step {step} of jam {jam} (the end of avalanche "
                        f"{jam - 1})" + (f" nor at the steps of {more} more of its jams" if more else ""))
    null = table["null"].to_numpy(dtype=bool)
    broke = pd.array([pd.NA] * n, dtype="boolean")
    if n > 1:
        broke[:-1] = ~null[1:]
    cols = pd.DataFrame({"arch_n": arch_n, "arch_max_angle": max_angle, "arch_convex": convex,
                         "arch_span": span, "tap_broke": broke, "arch_height": height}, index=table.index)
    note = {"with_frame": int(cols["arch_n"].notna().sum()), "with_arch": int((cols["arch_n"] > 0).sum()),
            "jam_dump_every": every, "not_dumped": not_dumped, "frame_missing": missing, "problems": problems}
    return cols, note, readable


def _check_arch_columns(path: Path) -> list[str]:
    """A table's arch columns, if it has them: one of TABLE_FORMS; arch_n a non-negative integer or empty;
    angle, span, convexity and height empty unless arch_n > 0, span, convexity and height then given;
    tap_broke the next row's null negated, empty on the last row."""
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    cols = list(df.columns)
    if cols == COLUMNS:
        return []
    if cols not in TABLE_FORMS:
        return [f"{path}: columns {', '.join(cols)}; a ledger table has {', '.join(COLUMNS)} "
                f"(harvested before the arches) or those and {', '.join(ARCH_COLUMNS)} "
                f"(before arch_height: without it)"]
    measures = [c for c in ("arch_max_angle", "arch_convex", "arch_span", "arch_height") if c in cols]
    out = []

    def bad(row, what):
        out.append(f"{path}, line {row + 2}: {what}")

    n = pd.to_numeric(df["arch_n"], errors="coerce")
    for c in (c for c in measures if c != "arch_convex"):
        v = pd.to_numeric(df[c], errors="coerce")
        for i in np.flatnonzero((v.isna() & (df[c] != "")).to_numpy()):
            bad(i, f"{c} = {df[c].iloc[i]!r} is not a number")
        for i in np.flatnonzero((v.notna() & ~np.isfinite(v)).to_numpy()):
            bad(i, f"{c} = {df[c].iloc[i]!r} is not finite")
    for i in range(len(df)):
        a = df["arch_n"].iloc[i]
        if a == "":
            if any(df[c].iloc[i] != "" for c in measures):
                bad(i, "arch measures without arch_n")
            continue
        if pd.isna(n.iloc[i]) or n.iloc[i] < 0 or n.iloc[i] != round(n.iloc[i]):
            bad(i, f"arch_n = {a!r} is not a non-negative integer")
            continue
        if n.iloc[i] == 0 and any(df[c].iloc[i] != "" for c in measures):
            bad(i, "no arch (arch_n = 0) but arch measures")
        if n.iloc[i] > 0 and (df["arch_span"].iloc[i] == "" or df["arch_convex"].iloc[i] not in ("True", "False")
                              or ("arch_height" in cols and df["arch_height"].iloc[i] == "")):
            bad(i, f"an arch of {a} disks without its span, convexity or height")
        if n.iloc[i] >= 3 and df["arch_max_angle"].iloc[i] == "":
            bad(i, f"an arch of {a} disks without its largest angle")
    null = df["null"].str.strip().str.lower().isin(["true", "1"]).to_numpy()
    for i in range(len(df)):
        want = "" if i == len(df) - 1 else str(not null[i + 1])
        if df["tap_broke"].iloc[i] != want:
            bad(i, f"tap_broke = {df['tap_broke'].iloc[i]!r}, "
                   f"the next avalanche says {want or 'empty (the last row)'!r}")
    return out[:10] + ([f"{path}: {len(out) - 10} more problems in its arch columns"] if len(out) > 10 else [])


def _base_text(path: Path) -> str:
    """The CSV text a table's avalanche columns (COLUMNS, its first ones) alone would have: the table
    `run_table` gives, whether or not the arches were harvested beside it."""
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    return "".join(",".join(line.split(",")[:len(COLUMNS)]) + "\n" for line in lines)


# The guards a run's deck used (decks.provenance.GUARDS), as its params.json holds them, by record key
RUN_GUARDS = {"max_time_s": "max_time", "max_null_taps": "max_null_taps", "max_relax_steps": "max_relax_steps",
              "max_overlap_cm": "max_overlap", "max_wall_overlap_cm": "max_wall_overlap", "max_speed_cm_s": "v_blowup"}


def run_guards(params: dict) -> dict:
    """The bounds that checked one run, from its first segment's params.json: the limits that end it (the
    simulated time [s], the null taps in a row, the relaxation's steps) and the overlaps [cm] and the speed
    [cm/s] past which it is an error.  A deck rendered before a bound existed has none of it."""
    return {name: params[key] for name, key in RUN_GUARDS.items() if key in params}


def harvest(ledger: Path, chain: Path, meta: dict) -> dict | None:
    """Write the finished prefix of one chain (results/<preset>/runs/R<R>/seed<seed>) to the ledger.

    `meta` holds the data set's keys (dataset, preset, physics_hash, liggghts_version), the run's
    plan (run_avalanches, segment_avalanches), commit and machine (cpu_model, cores).  Returns the
    record, or None when no segment has finished.  The table is written before the record, each
    atomically; a record is replaced only by a longer prefix of the same run.

    The table has TABLE_COLUMNS: the avalanches (`run_table`) and the arch that ended each one
    (`arch_columns`).  The avalanches come from events.txt alone: a segment's jams.dump missing,
    truncated or not matching its params costs only its arch columns (left empty), and the record's
    `arches` says which and why; the packing near the opening is measured on the readable dumps."""
    segs = finished_segments(chain)
    if not segs:
        return None
    try:
        table = run_table(None, segs)
        last = read_events(segs[-1] / "events.txt")
    except (ParseError, SequenceError) as exc:
        raise LedgerError(f"{chain}: {exc}") from None
    params = _read_json(segs[0] / "params.json")
    R_text, seed = f"{params['R']:.2f}", int(params["seed"])
    csv_path, rec_path = run_paths(ledger, R_text, seed)
    old = recorded_run(ledger, R_text, seed)
    if old is not None:
        if old["physics_hash"] != meta["physics_hash"]:
            raise LedgerError(f"{rec_path}: recorded with physics {old['physics_hash'][:12]}, "
                              f"the chain {chain} has {meta['physics_hash'][:12]}: not mixed")
        if old["segments"] > len(segs):
            raise LedgerError(f"{rec_path}: records {old['segments']} segments, {chain} has only {len(segs)} "
                              "finished: a record never shrinks")
        if old["segments"] == len(segs):
            return old
    timings = [_read_json(s / TIMING) for s in segs]
    end = last[last.kind == "end"]
    arches, arch_note, dumps = arch_columns(table, segs, params)
    table = pd.concat([table, arches], axis=1)[TABLE_COLUMNS]
    text = table.to_csv(index=False)
    record = {
        "R": float(params["R"]), "seed": seed,
        "dataset": meta["dataset"], "preset": meta["preset"],
        "physics_hash": meta["physics_hash"], "liggghts_version": meta["liggghts_version"],
        "commit": meta["commit"],
        "segments": len(segs), "segment_avalanches": meta["segment_avalanches"],
        "run_avalanches": meta["run_avalanches"],
        "avalanches": int(len(table)), "null_avalanches": int(table["null"].sum()),
        "simulated_time_s": float(end.time.iloc[-1]) if len(end) else float("nan"),
        "core_seconds": float(sum(t["cpu_s"] for t in timings)),
        "wall_seconds": float(sum(t["wall_s"] for t in timings)),
        "cpu_model": meta["cpu_model"], "cores": int(meta["cores"]),
        "started": old["started"] if old else _now(), "date": _now(),
        "table_sha256": _text_sha256(text),
        "arches": arch_note,
        "guards": run_guards(params),
    }
    if old and MOVED_FROM in old:  # a run moved from another data set keeps that history as it grows
        record[MOVED_FROM] = old[MOVED_FROM]
    if dumps:  # the jammed configurations themselves are not kept: their packing near the opening is
        try:
            record["orifice_packing"] = orifice_packing(dumps, float(params["hole"]))
        except (ParseError, OSError, KeyError, ValueError) as exc:  # a dump without radius, x or y
            arch_note["problems"].append(f"no packing near the opening: {type(exc).__name__}: {exc}")
    record["conservation"] = run_conservation(segs, params)
    # the record is the commit point: the table waits beside it under a hidden name until the record that
    # names its checksum is written, so a kill at any moment leaves the old run or the new one (`recover`)
    pending = pending_table(csv_path)
    write_text_atomic(pending, text)
    write_text_atomic(rec_path, json.dumps(record, indent=2, sort_keys=True) + "\n")
    os.replace(pending, csv_path)
    return record


PENDING = ".pending"  # the suffix of a table that `harvest` has written and its record not yet named


def pending_table(csv_path: Path) -> Path:
    """Where `harvest` writes a run's table before its record: .seed<seed>.csv.pending beside it."""
    return csv_path.with_name(f".{csv_path.name}{PENDING}")


def _pending_tables(ledger: Path) -> list[tuple[Path, Path, Path]]:
    """(pending table, the run's table, its record) of every table a harvest left pending in `ledger`."""
    out = []
    for pending in sorted(Path(ledger).glob(f"R*/.seed*.csv{PENDING}")):
        csv_path = pending.with_name(pending.name[1:-len(PENDING)])
        out.append((pending, csv_path, csv_path.with_suffix(".json")))
    return out


def _committed(pending: Path, rec_path: Path) -> bool:
    """Does the run's record name the pending table by its checksum (the harvest stopped after its record)?"""
    return rec_path.exists() and _read_json(rec_path).get("table_sha256") == _sha256(pending)


def recover(ledger: Path) -> list[str]:
    """Finish or undo the harvests that a kill stopped in `ledger`.  A pending table that its run's record
    names (by checksum) was committed: it takes its place.  Any other was cut short before its record:
    it is removed, and the run is as it was (its chain still holds the segments for the next harvest).
    Returns what was done, one line per table."""
    done = []
    for pending, csv_path, rec_path in _pending_tables(ledger):
        if _committed(pending, rec_path):
            os.replace(pending, csv_path)
            done.append(f"{csv_path}: its record's table put in place (the harvest had stopped after the record)")
        else:
            pending.unlink()
            done.append(f"{pending}: removed (the harvest had stopped before the record; the run is as it was)")
    return done


def run_conservation(segs, params: dict) -> dict:
    """What re-injection conserved over a run's finished segments (runfiles.conservation): the disks of
    its jams, the fill height's largest distance from each segment's median [d_ave], the longest
    avalanche's exits and the change of its flow in Poisson σ, and the problems, each naming its file."""
    jams, disks, spread, longest, problems = 0, set(), 0.0, None, []
    for seg in segs:
        try:
            m, bad = check_segment(seg, int(params["n"]), float(params["d_ave"]))
        except (ParseError, OSError) as exc:
            problems.append(f"{seg}: not measured: {exc}")
            continue
        jams += m["jams"]
        disks |= set(m["disks"])
        spread = max(spread, m["fill_height_spread_d"])
        flow = m["longest_flow"]
        if flow is not None and (longest is None or flow["exits"] > longest["exits"]):
            longest = {k: flow[k] for k in ("exits", "seconds", "sigmas")}
        problems += bad
    return {"jams": jams, "disks": sorted(disks), "fill_height_spread_d": round(spread, 4),
            "longest_flow": longest, "problems": problems}


def add_packing(ledger: Path, runs_dirs) -> tuple[int, list[str]]:
    """Give each record harvested before the packing was measured (no `orifice_packing`) the packing
    near the opening of its own jams, from its chain's jam dumps (`runs_dirs`: folders holding
    R<R>/seed<seed>/seg<k>).  The chain must be that very run: its first `segments` finished
    segments must give the record's table, byte for byte (sha256), and each must hold its dump.
    Nothing else in the record changes.  Returns the records given a packing, and why the others
    were not."""
    added, skipped = 0, []
    for run in _runs(Path(ledger))[0]:
        rec = run.record
        if "orifice_packing" in rec:
            continue
        where = f"{run.record_path}"
        chains = [Path(d) / f"R{rec['R']:.2f}" / f"seed{rec['seed']}" for d in runs_dirs]
        chain = next((c for c in chains if c.is_dir()), None)
        if chain is None:
            skipped.append(f"{where}: no chain R{rec['R']:.2f}/seed{rec['seed']} under {', '.join(map(str, runs_dirs))}")
            continue
        segs = finished_segments(chain)[:rec["segments"]]
        if len(segs) < rec["segments"]:
            skipped.append(f"{where}: {chain} has {len(segs)} finished segments, the record {rec['segments']}")
            continue
        try:
            text = run_table(None, segs).to_csv(index=False)
        except (ParseError, SequenceError) as exc:
            skipped.append(f"{where}: {chain}: {exc}")
            continue
        if "arches" in rec:  # a table with its arches: the chain must give its avalanche columns
            if _sha256(run.table_path) != rec["table_sha256"]:
                skipped.append(f"{where}: {run.table_path} is not the table of its record (edited by hand?)")
                continue
            same = _base_text(run.table_path) == text
        else:
            same = _text_sha256(text) == rec["table_sha256"]
        if not same:
            skipped.append(f"{where}: {chain} does not give the record's table: another run")
            continue
        dumps = [sg / "jams.dump" for sg in segs]
        if not all(d.is_file() for d in dumps):
            skipped.append(f"{where}: {chain}: a segment has no jams.dump")
            continue
        hole = float(_read_json(segs[0] / "params.json")["hole"])
        write_text_atomic(run.record_path, json.dumps({**rec, "orifice_packing": orifice_packing(dumps, hole)},
                                                      indent=2, sort_keys=True) + "\n")
        added += 1
    return added, skipped


# ---------------------------------------------------------------- reading and checking

@dataclass(frozen=True)
class Run:
    record: dict
    table_path: Path
    record_path: Path


def _runs(ledger: Path) -> tuple[list[Run], list[str]]:
    runs, problems = [], []
    for folder in sorted(Path(ledger).glob("R*")):
        if not folder.is_dir():
            continue
        mR = R_NAME.match(folder.name)
        if not mR:
            problems.append(f"{folder}: not a hole-size folder (R<R> with the R's decimals)")
            continue
        names: dict[tuple[int, str], Path] = {}
        for f in sorted(folder.iterdir()):
            if f.name.startswith("."):
                continue
            m = RUN_NAME.match(f.name)
            if not m:
                problems.append(f"{f}: not a run's table or record (seed<seed>.csv / .json)")
                continue
            key = (int(m.group(1)), m.group(2))
            if key in names:
                problems.append(f"{f}: duplicated seed {key[0]} at R = {mR.group(1)} (also {names[key].name})")
                continue
            names[key] = f
        seeds = sorted({s for s, _ in names})
        for s in seeds:
            csv, rec = names.get((s, "csv")), names.get((s, "json"))
            if csv is None or rec is None:
                problems.append(f"{csv or rec}: a run needs both its table (.csv) and its record (.json)")
                continue
            try:
                record = _read_json(rec)
            except LedgerError as exc:
                problems.append(str(exc))
                continue
            if f"{record.get('R', float('nan')):.2f}" != mR.group(1) or record.get("seed") != s:
                problems.append(f"{rec}: record says R = {record.get('R')}, seed = {record.get('seed')}, "
                                f"its name says R = {mR.group(1)}, seed = {s}")
                continue
            runs.append(Run(record, csv, rec))
    return runs, problems


def _check_table(run: Run) -> list[str]:
    rec, path = run.record, run.table_path
    try:
        table = read_tables([path], COLUMNS)
    except TableError as exc:
        return [str(exc)]
    out = []
    if len(table) != rec.get("avalanches"):
        out.append(f"{path}: {len(table)} avalanches, its record {run.record_path.name} says {rec.get('avalanches')}")
    if int(table["null"].sum()) != rec.get("null_avalanches"):
        out.append(f"{path}: {int(table['null'].sum())} null avalanches, its record says {rec.get('null_avalanches')}")
    if len(table) and (not np.allclose(table["R"], rec["R"]) or (table["seed"] != rec["seed"]).any()):
        out.append(f"{path}: rows of another R or seed than its record (R = {rec['R']}, seed = {rec['seed']})")
    if len(table) and (table["index"].to_numpy() != np.arange(1, len(table) + 1)).any():
        out.append(f"{path}: avalanche indices are not 1, 2, ..., {len(table)}")
    if _sha256(path) != rec.get("table_sha256"):
        out.append(f"{path}: its checksum is not the one in {run.record_path.name} (edited by hand?)")
    arch_form = has_arch_columns(path)
    if arch_form != ("arches" in rec):
        out.append(f"{path}: {'has' if arch_form else 'lacks'} the arch columns but its record "
                   f"{run.record_path.name} {'does not say how they were found' if arch_form else 'says it has them'}")
    return out + _check_arch_columns(path)


AMENDED = "amended"  # dataset.json's list of the changes `amend_limits` made to it, each dated and explained
HASHED_LIMITS = {f"protocol.{key}": value for key, value in BOOKKEEPING["protocol"].items()}


def recorded_limits(ds: dict) -> dict:
    """The LIMITS (dotted key -> value) that a dataset.json's physics holds; none in a record of today's."""
    return {key: v for key in LIMITS if (v := _dotted(ds.get("physics") or {}, key)) is not None}


def amend_limits(ledger: Path) -> dict:
    """Remove from a data set's dataset.json the limits it recorded (the physics hash's fixed values of
    them, not its runs'), and list the removal under AMENDED.  Refuses a value that is not the hash's fixed
    one: that would be a real value, not a placeholder.  Returns what was removed (empty: nothing to do)."""
    path = Path(ledger) / DATASET_FILE
    if not path.exists():
        raise LedgerError(f"{path}: missing (the data set's preset and physics hash)")
    raw = _read_json(path)
    held = recorded_limits(raw)
    real = [f"{k} = {v!r}" for k, v in held.items() if v != HASHED_LIMITS[k]]
    if real:
        raise LedgerError(f"{path}: records {', '.join(real)}, not the physics hash's fixed value: left as it is")
    if held:
        raw = dict(raw, physics=without_limits(raw["physics"]))
        raw.setdefault(AMENDED, []).append({
            "date": _now(), "removed": held,
            "why": "the physics hash's fixed values of the limits that end a run, not its runs' own; "
                   "each run's record holds its own under `guards`"})
        write_text_atomic(path, json.dumps(raw, indent=2, sort_keys=True) + "\n")
    return held


def check(ledgers) -> list[str]:
    """Every problem of one or more ledger folders, each naming its file (empty: all is well)."""
    problems, hashes = [], {}
    for ledger in map(Path, ledgers):
        if not ledger.is_dir():
            problems.append(f"{ledger}: no such ledger folder")
            continue
        ds_path = ledger / DATASET_FILE
        ds = None
        if ds_path.exists():
            try:
                ds = _read_json(ds_path)
            except LedgerError as exc:
                problems.append(str(exc))
        else:
            problems.append(f"{ds_path}: missing (the data set's preset and physics hash)")
        if ds is not None:
            hashes.setdefault(ds.get("physics_hash"), str(ds_path))
            if held := recorded_limits(ds):
                problems.append(f"{ds_path}: records {', '.join(held)}, the physics hash's fixed values, "
                                f"not its runs' (each run records its own): python -m postproc.storage.ledger amend-limits {ledger}")
        runs, found = _runs(ledger)
        problems += found
        for pending, _, rec_path in _pending_tables(ledger):
            try:
                committed = _committed(pending, rec_path)
            except LedgerError:  # an unreadable record is named below, with the run's other problems
                committed = False
            if committed:
                problems.append(f"{pending}: the table that {rec_path.name} records, left by a harvest that stopped after "
                                f"the record: python -m postproc.storage.ledger recover {ledger}")
        for run in runs:
            h = run.record.get("physics_hash")
            if ds is not None and h != ds.get("physics_hash"):
                problems.append(f"{run.record_path}: physics hash {str(h)[:12]} is not its data set's "
                                f"{str(ds.get('physics_hash'))[:12]} ({ds_path})")
            hashes.setdefault(h, str(run.record_path))
            problems += _check_table(run)
    if len(hashes) > 1:
        problems.append("runs of different physics would be mixed: " +
                        "; ".join(f"{str(h)[:12]} in {where}" for h, where in hashes.items()))
    return problems


def load(ledgers) -> tuple[pd.DataFrame, list[dict]]:
    """One avalanche table and the records of one or more ledger folders of the same physics."""
    problems = check(ledgers)
    if problems:
        raise LedgerError("the ledger does not check:\n  " + "\n  ".join(problems))
    runs = [r for ledger in map(Path, ledgers) for r in _runs(ledger)[0]]
    if not runs:
        raise LedgerError(f"no runs in {', '.join(map(str, ledgers))}")
    table = read_tables([r.table_path for r in runs], COLUMNS)
    return table[COLUMNS], [r.record for r in runs]


def load_arches(ledgers) -> tuple[pd.DataFrame, int]:
    """The avalanches with their arch columns (TABLE_COLUMNS; arch_height empty for the tables harvested
    before it) of the runs harvested with them, and how many runs of the folders are older, without them
    (left out)."""
    problems = check(ledgers)
    if problems:
        raise LedgerError("the ledger does not check:\n  " + "\n  ".join(problems))
    runs = [r for ledger in map(Path, ledgers) for r in _runs(ledger)[0]]
    new = [r for r in runs if has_arch_columns(r.table_path)]
    if not new:
        return pd.DataFrame(columns=TABLE_COLUMNS), len(runs)
    tables = [pd.read_csv(r.table_path) for r in new]
    for t in tables:
        if "arch_height" not in t.columns:
            t["arch_height"] = np.nan
    return pd.concat(tables, ignore_index=True)[TABLE_COLUMNS], len(runs) - len(new)


def has_arch_columns(path: Path) -> bool:
    """Was the table harvested with its arches (TABLE_COLUMNS, or those before arch_height)?"""
    return list(pd.read_csv(path, nrows=0).columns) in TABLE_FORMS[1:]


def has_runs(ledger) -> bool:
    """Does the folder hold any run record (a data set declared in config.yaml may have none yet)?"""
    return Path(ledger).is_dir() and any(Path(ledger).glob("R*/seed*.json"))


def used_seeds(ledger: Path) -> dict[str, set[int]]:
    """R text -> the seeds the ledger holds at that R."""
    out: dict[str, set[int]] = {}
    for folder in Path(ledger).glob("R*"):
        m = R_NAME.match(folder.name)
        if m:
            out[m.group(1)] = {int(n.group(1)) for f in folder.iterdir() if (n := RUN_NAME.match(f.name))}
    return out


def totals(ledger: Path) -> dict[str, dict]:
    """R text -> avalanches, runs and core-seconds in the ledger (no checking: the campaign's progress)."""
    if not Path(ledger).is_dir():
        return {}
    return totals_of(run.record for run in _runs(ledger)[0])


def totals_of(records) -> dict[str, dict]:
    """R text -> avalanches, runs and core-seconds of some run records."""
    out: dict[str, dict] = {}
    for rec in records:
        t = out.setdefault(f"{rec['R']:.2f}", {"avalanches": 0, "runs": 0, "core_seconds": 0.0})
        t["avalanches"] += rec["avalanches"]
        t["runs"] += 1
        t["core_seconds"] += rec["core_seconds"]
    return out


# ---------------------------------------------------------------- moving a data set

def moved_record(record: dict, src: str, dst: str, preset: str | None = None) -> dict:
    """A run's record (or a dataset.json) as data set `dst` holds it after a move from folder `src`:
    its `dataset` renamed dst, and the name it had appended to `moved_from`; with `preset`, its preset
    renamed too (the old one appended to `presets_before`); nothing else changes."""
    out = {**record, "dataset": dst, MOVED_FROM: [*record.get(MOVED_FROM, []), record.get("dataset", src)]}
    if preset is not None and record.get("preset") != preset:
        out.update(preset=preset, presets_before=[*record.get("presets_before", []), record.get("preset")])
    return out


def _run_files(ledger: Path) -> dict[tuple[str, int], dict[str, Path]]:
    """(R text, seed) -> {'csv': table, 'json': record} of the run files a folder holds, whole runs or not."""
    out: dict = {}
    for f in sorted(Path(ledger).glob("R*/seed*")):
        mR, m = R_NAME.match(f.parent.name), RUN_NAME.match(f.name)
        if mR and m:
            out.setdefault((mR.group(1), int(m.group(1))), {})[m.group(2)] = f
    return out


def _per_R(records) -> dict[str, tuple[int, int]]:
    """R text -> (avalanches, runs) of some run records (`totals_of` without their cost)."""
    return {r: (t["avalanches"], t["runs"]) for r, t in totals_of(records).items()}


def _counts_lines(columns: dict[str, dict]) -> list[str]:
    """Avalanches (runs) per R of each named column (R text -> (avalanches, runs)), and their totals."""
    Rs = sorted({r for c in columns.values() for r in c}, key=float)
    rows = [["R", *columns]]
    rows += [[r, *(f"{c.get(r, (0, 0))[0]} ({c.get(r, (0, 0))[1]})" for c in columns.values())] for r in Rs]
    rows.append(["all", *(f"{sum(n for n, _ in c.values())} ({sum(k for _, k in c.values())})" for c in columns.values())])
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    return ["  ".join(x.ljust(w) for x, w in zip(row, widths)).rstrip() for row in rows]


def move(src: Path, dst: Path, out=None, preset: str | None = None) -> None:
    """Move every run of the data set folder `src` into `dst`, and remove `src`.

    `dst` is a data set of the same physics, or new: then its dataset.json is src's with `moved_record`.
    With `preset` (a preset that renders this physics: `main` checks it), the records name it as theirs.
    Refused (LedgerError, naming the file) unless src and dst check, src's dataset.json and every record
    have dst's physics hash, src's preset joins dst as `open_dataset` allows, and no run (R, seed) of
    src is in dst already.  Tables are copied byte for byte (their table_sha256 still holds), records
    as `moved_record` gives them.  A crash loses nothing: dst gets every run first (each file written
    atomically, a table before its record), then dst must check and hold its own runs and src's, and
    only then are src's files removed (a run's table before its record, whose table_sha256 identifies
    the copy).  Run again after a crash, it recognises the runs it copied (the same table, the record
    `moved_record` gives), half copied (the table alone) or half removed (the record alone) and
    finishes; anything else it refuses.  No campaign may write into src or dst meanwhile.  Prints
    the avalanches and runs per R of both, before and after."""
    src, dst, out = Path(src), Path(dst), out or sys.stdout
    src_ds, dst_ds = src / DATASET_FILE, dst / DATASET_FILE
    if src.resolve() == dst.resolve():
        raise LedgerError(f"{src}: a data set cannot be moved onto itself")
    if not DATASET_NAME.fullmatch(dst.name):
        raise LedgerError(f"{dst}: {dst.name!r} is no data set name (letters, digits, '.', '_', '-')")
    if not src_ds.is_file():
        raise LedgerError(f"{src_ds}: missing, so {src} is no data set to move (a finished move removes it)")
    ds, new = _read_json(src_ds), not dst_ds.exists()
    have, there = _run_files(src), _run_files(dst)
    if new and there:
        raise LedgerError(f"{dst_ds}: missing, but {dst} holds run files: not a data set to move into")
    recs = {key: _read_json(f["json"]) for key, f in have.items() if "json" in f}

    def copied(key) -> bool:
        table, record = run_paths(dst, *key)
        return (table.is_file() and record.is_file() and _sha256(table) == recs[key].get("table_sha256")
                and _read_json(record) == moved_record(recs[key], src.name, dst.name, preset))

    half_copied, half_removed, done, twice = [], [], [], []
    for key, f in have.items():
        d = there.get(key, {})
        if key not in recs:
            continue  # a table without its record: not a state a move leaves (check names it)
        if "csv" not in f:
            if copied(key):
                half_removed.append(key)
        elif "csv" in d and "json" not in d and d["csv"].read_bytes() == f["csv"].read_bytes():
            half_copied.append(key)
        elif d and copied(key):
            done.append(key)
        elif d:
            twice.append(f"{d.get('json') or d['csv']}: {dst} holds R = {key[0]}, seed = {key[1]} already (also "
                         f"{f['json']}): a run is in one data set only, or its rows would count twice")
    # the one problem each half-copied or half-removed run gives (its file alone) is this move's own
    explained = tuple(f"{p}:" for p in [have[k]["json"] for k in half_removed] + [there[k]["csv"] for k in half_copied])
    problems = [p for p in check([src]) + ([] if new else check([dst])) if not p.startswith(explained)]
    if problems:
        raise LedgerError("nothing is moved, the ledger does not check:\n  " + "\n  ".join(problems))
    target = moved_record(ds, src.name, dst.name, preset) if new else _read_json(dst_ds)
    for path, h in [(src_ds, ds.get("physics_hash"))] + [(have[k]["json"], r.get("physics_hash")) for k, r in recs.items()]:
        if h != target.get("physics_hash"):
            raise LedgerError(f"{path}: physics hash {str(h)[:12]}, {dst_ds} has {str(target.get('physics_hash'))[:12]}: "
                              "a data set is one physics, and a move never mixes two")
    if not new:
        open_dataset(dst, dict(ds, dataset=dst.name))  # another preset's runs join only with the data set's guards
    if twice:
        raise LedgerError("nothing is moved:\n  " + "\n  ".join(twice))

    before = {f"{src} before": _per_R(r.record for r in _runs(src)[0]),
              f"{dst} before": _per_R(r.record for r in _runs(dst)[0])}
    print(f"move {src} -> {dst}: {len(recs)} run(s) of physics {target['physics_hash'][:12]}"
          + (f"; {dst_ds} created as data set {dst.name!r}" if new else "")
          + (f"; resumed: {len(done)} copied, {len(half_copied)} half copied, {len(half_removed)} half removed already"
             if done or half_copied or half_removed else ""), file=out)
    if new:
        write_text_atomic(dst_ds, json.dumps(target, indent=2, sort_keys=True) + "\n")
    for key in [k for k in recs if k not in done + half_removed]:
        table, record = run_paths(dst, *key)
        write_bytes_atomic(table, have[key]["csv"].read_bytes())
        write_text_atomic(record, json.dumps(moved_record(recs[key], src.name, dst.name, preset), indent=2, sort_keys=True) + "\n")

    own = [r.record for r in _runs(dst)[0] if (f"{r.record['R']:.2f}", r.record["seed"]) not in recs]
    problems = check([dst]) + [f"{run_paths(dst, *k)[1]}: not the copy of {have[k]['json']}" for k in recs if not copied(k)]
    if _per_R(r.record for r in _runs(dst)[0]) != _per_R(own + list(recs.values())):
        problems.append(f"{dst}: its avalanches per R are not its own plus those of {src}")
    if problems:
        raise LedgerError(f"{src} is left as it is, the copy in {dst} does not hold:\n  " + "\n  ".join(problems))
    os.sync()  # the copies are on disk before any original goes
    for key, f in have.items():
        if _read_json(f["json"]) != recs[key] or ("csv" in f and _sha256(f["csv"]) != recs[key]["table_sha256"]):
            raise LedgerError(f"{f['json']}: changed during the move (a campaign writing into {src}?): the runs "
                              f"removed so far are in {dst}; stop what writes there and move again")
        if "csv" in f:
            f["csv"].unlink()
        f["json"].unlink()
    for folder in sorted(src.glob("R*")):
        with contextlib.suppress(OSError):
            folder.rmdir()
    src_ds.unlink()
    with contextlib.suppress(OSError):
        src.rmdir()
    after = {f"{src} after": _per_R(r.record for r in _runs(src)[0]),
             f"{dst} after": _per_R(r.record for r in _runs(dst)[0])}
    print("avalanches (runs) per R:", *_counts_lines(before | after), sep="\n", file=out)
    if src.exists():
        left = sorted(str(p) for p in src.rglob("*") if p.is_file())
        print(f"{src}: left, holding no ledger file: {', '.join(left) or 'empty folders'}", file=out)


def _check_preset_renders(preset: str, config: str, dataset_file: Path) -> None:
    """Refuse (LedgerError) a preset that does not render the physics of a dataset.json, hashed with the
    engine version line it records."""
    from decks.provenance import physics_hash
    from settings.config import ConfigError, read_raw, resolve
    ds = _read_json(dataset_file)
    try:
        h = physics_hash(resolve(read_raw(config), preset), ds["liggghts_version"])
    except ConfigError as exc:
        raise LedgerError(f"--preset {preset}: {exc}") from exc
    if h != ds.get("physics_hash"):
        raise LedgerError(f"--preset {preset}: renders physics {h[:12]}, {dataset_file} is {str(ds.get('physics_hash'))[:12]}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("check", help="exit 1 and name the file on any problem")
    c.add_argument("ledgers", nargs="+")
    t = sub.add_parser("table", help="one avalanche table of the runs (refuses mixed physics)")
    t.add_argument("ledgers", nargs="+")
    t.add_argument("--out", required=True)
    k = sub.add_parser("packing", help="φ near the opening for records harvested without it, from their chains")
    k.add_argument("ledger")
    k.add_argument("--runs", nargs="+", required=True, help="folders of chains: R<R>/seed<seed>/seg<k>")
    m = sub.add_parser("move", help="every run of data set SRC into DST, of the same physics (checked, crash-safe)")
    m.add_argument("src", help="the data set folder whose runs move (removed afterwards)")
    m.add_argument("dst", help="the data set folder they join (created from SRC's dataset.json if missing)")
    m.add_argument("--preset", help="name this preset in the moved records; refused unless it renders their physics")
    m.add_argument("--config", default="config.yaml", help="the config that --preset is resolved in")
    r = sub.add_parser("recover", help="finish or undo the harvests that a kill stopped (pending tables)")
    r.add_argument("ledgers", nargs="+")
    a = sub.add_parser("amend-limits", help="remove the physics hash's fixed limits from dataset.json (recorded)")
    a.add_argument("ledgers", nargs="+")
    args = ap.parse_args(argv)
    if args.cmd == "recover":
        for ledger in args.ledgers:
            done = recover(Path(ledger))
            print("\n".join(done) if done else f"{ledger}: no harvest to finish")
        return 0
    if args.cmd == "amend-limits":
        try:
            for ledger in args.ledgers:
                held = amend_limits(Path(ledger))
                print(f"{ledger}: " + (", ".join(f"{k} = {v:g}" for k, v in held.items()) + " removed" if held
                                       else "nothing to amend"))
        except LedgerError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        return 0
    if args.cmd == "move":
        try:
            if args.preset:
                _check_preset_renders(args.preset, args.config, Path(args.src) / DATASET_FILE)
            move(Path(args.src), Path(args.dst), preset=args.preset)
        except LedgerError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        return 0
    if args.cmd == "packing":
        added, skipped = add_packing(Path(args.ledger), [Path(d) for d in args.runs])
        for why in skipped:
            print(f"skipped: {why}", file=sys.stderr)
        print(f"{args.ledger}: {added} record(s) given their packing near the opening, {len(skipped)} not")
        return 0
    if args.cmd == "check":
        problems = check(args.ledgers)
        for p in problems:
            print(f"error: {p}", file=sys.stderr)
        if not problems:
            n = sum(r.record["avalanches"] for lg in args.ledgers for r in _runs(Path(lg))[0])
            print(f"ok: {', '.join(args.ledgers)}: {n} avalanches")
        return 1 if problems else 0
    try:
        table, records = load(args.ledgers)
    except LedgerError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    write_text_atomic(Path(args.out), table.to_csv(index=False))
    print(f"{len(table)} avalanches from {len(records)} runs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
