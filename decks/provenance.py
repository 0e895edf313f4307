"""Where a run came from: the physics hash of its decks, LIGGGHTS' version, the commit, the machine.

The **physics hash** of a config is the same for two runs exactly when their decks integrate the
same physics.  It is the SHA-256 of

- the deck files (in.silo, inject.in, data.silo and the STL walls; not params.json) rendered for a
  fixed reference hole and seed (REFERENCE_R, REFERENCE_SEED), with the keys that only count or
  bound the run (BOOKKEEPING: how many avalanches, how they are cut into segments, how often jams
  are dumped, the time limits) set to fixed values, since they do not change what is integrated;
- each file normalised: comments (``#`` outside quotes) and blank lines dropped, runs of blanks
  collapsed, so that rewording a comment or re-indenting a template leaves the hash alone, while
  any rendered command or number changes it;
- LIGGGHTS' version line (the banner it prints: release and build).

The deck cuts that config.yaml keeps (overhead.cuts; decks/overhead.py) are set to none as well: each
changes only what the engine spends besides the physics, and gives the same events for the same seed.

The hole size R and the seed are not in the hash: they are what a data set varies.
"""

from __future__ import annotations

import ast
import copy
import functools
import hashlib
import os
import platform
import re
import subprocess
import tempfile
from pathlib import Path

from settings.config import PHYSICS_SECTIONS, REPO, deep_merge
from .params import derive
from .proc import engine_exe
from .render import render_files

REFERENCE_R = 3.6
REFERENCE_SEED = 1
BOOKKEEPING = {
    "sweep": {"avalanches": 1, "segment_avalanches": 1},
    "output": {"jam_dump_every": 1},
    "protocol": {"max_time": 1.0e4, "max_null_taps": 100, "max_relax_time": 20.0},
    # the deck cuts kept (decks/overhead.py): each keeps the events of a seed, so the hash renders without them
    "overhead": {"cuts": {"liggghts": [], "lammps": []}},
}
# The limits that end a run (protocol.max_time [s], max_null_taps, max_relax_time [s]): bookkeeping, fixed
# for the hash and free to differ between the runs of one data set, so each run's record holds its own.
LIMITS = tuple(f"protocol.{key}" for key in BOOKKEEPING["protocol"])
# The guards: every key that checks or ends a run without changing what is integrated.  Besides the
# limits, the overlap bounds [d_ave] that a jammed configuration is checked against in Python (not in the
# deck, so not in the hash: a data set holds one value of each, postproc.storage.ledger.open_dataset) and the speed
# [v_0] past which the integration blew up (rendered into the deck, so in the hash).
GUARDS = frozenset({"protocol.max_overlap", "protocol.max_wall_overlap", "protocol.max_speed", *LIMITS})


def is_guard(key: str) -> bool:
    """Is a dotted config key ('protocol.max_overlap') a guard, a bound that checks a run (GUARDS)?"""
    return key in GUARDS


HASHED_FILES = ("in.silo", "inject.in", "data.silo", "silo.stl", "lid.stl", "count.stl")


def normalise(text: str) -> str:
    """Deck text without comments (outside double or single quotes), blank lines or repeated blanks."""
    out = []
    for line in text.splitlines():
        kept, quote = [], None
        for ch in line:
            if quote:
                if ch == quote:
                    quote = None
            elif ch in "\"'":
                quote = ch
            elif ch == "#":
                break
            kept.append(ch)
        line = " ".join("".join(kept).split())
        if line:
            out.append(line)
    return "\n".join(out) + "\n"


def _banner(exe: str, what: str, prefix: str) -> str:
    """The line of `exe -h` that starts with `prefix` (run in a scratch folder: the engines write logs where they run)."""
    try:
        with tempfile.TemporaryDirectory() as scratch:
            out = subprocess.run([exe, "-h"], capture_output=True, text=True, timeout=60, cwd=scratch)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise RuntimeError(f"cannot run {what} ({exe}) to read its version: {exc}") from exc
    for line in out.stdout.splitlines():
        if line.startswith(prefix):
            return line.strip()
    raise RuntimeError(f"{exe} -h printed no '{prefix}...' line")


@functools.lru_cache(maxsize=None)
def liggghts_version(exe: str | None = None) -> str:
    """The banner line LIGGGHTS prints, e.g. 'LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled ...)'."""
    return _banner(exe or engine_exe("liggghts"), "LIGGGHTS", "LIGGGHTS (Version")


LAMMPS_BANNER = "Large-scale Atomic/Molecular Massively Parallel Simulator - "


@functools.lru_cache(maxsize=None)
def lammps_version(exe: str | None = None) -> str:
    """LAMMPS' version as its help prints it, e.g. 'LAMMPS (29 Sep 2021 - Update 2)'."""
    return f"LAMMPS ({_banner(exe or engine_exe('lammps'), 'LAMMPS', LAMMPS_BANNER)[len(LAMMPS_BANNER):]})"


def engine_version(engine: str) -> str:
    """The version line of the config's engine, which the physics hash and the ledger record."""
    return liggghts_version() if engine == "liggghts" else lammps_version()


def hash_config(cfg: dict) -> dict:
    """The config whose reference deck is hashed: `cfg` with the bookkeeping keys fixed."""
    out = deep_merge(copy.deepcopy(cfg), BOOKKEEPING)
    out["preset"] = ""
    return out


def physics_record(cfg: dict) -> dict:
    """The physics a data set records in its dataset.json: the config's physics sections with the values its
    runs use, the overlap guards included, and without the LIMITS, which each run's record holds instead."""
    return without_limits({k: v for k, v in cfg.items() if k in PHYSICS_SECTIONS})


def without_limits(physics: dict) -> dict:
    """A copy of a physics record without the LIMITS (a dataset.json written before runs recorded their own
    limits holds the hash's fixed values of them, not the runs')."""
    out = copy.deepcopy(physics)
    for dotted in LIMITS:
        section, key = dotted.split(".")
        out.get(section, {}).pop(key, None)
    return out


def physics_hash(cfg: dict, version: str | None = None) -> str:
    """SHA-256 (hex) of the normalised reference deck of a resolved config, plus its engine and the engine's
    version line (`version`, or the installed engine's)."""
    files = render_files(derive(hash_config(cfg), REFERENCE_R, REFERENCE_SEED))
    h = hashlib.sha256()
    for name in HASHED_FILES:
        h.update(f"== {name}\n".encode())
        h.update(normalise(files[name]).encode())
    engine = cfg.get("engine", "liggghts")
    h.update(f"== {engine}\n{version or engine_version(engine)}\n".encode())
    return h.hexdigest()


RENDERER = "decks/render.py"  # the command that writes a deck (python -m decks.render)


def _module_file(repo: Path, module: str) -> Path | None:
    """The file of a dotted module name inside the repository, or None (a library's module)."""
    base = repo.joinpath(*module.split("."))
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def _imported_modules(path: Path, package: str) -> set[str]:
    """The dotted names a Python file imports (relative imports resolved against `package`)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            names.add(base)
            names.update(f"{base}.{a.name}" for a in node.names)  # `from . import geometry` is a module
    return names


def _imported_files(repo: Path, start: Path) -> set[Path]:
    """`start` and the repository's Python files it imports, directly or not."""
    seen, todo = set(), [start]
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        package = ".".join(path.relative_to(repo).parts[:-1])  # the package a relative import starts from
        for name in _imported_modules(path, package):
            found = _module_file(repo, name)
            if found is not None and found not in seen:
                todo.append(found)
    return seen


def deck_code(repo: Path = REPO) -> tuple[str, ...]:
    """The repository's Python files that the renderer imports, directly or not (repository-relative,
    sorted): every file whose edit can change a rendered deck."""
    return tuple(sorted(str(p.relative_to(repo)) for p in _imported_files(repo, repo / RENDERER)))


def module_code(module: str, repo: Path = REPO) -> tuple[str, ...]:
    """The repository's Python files that `python -m <module>` runs (repository-relative, sorted): the
    module's file, those of the project modules it imports, directly or not, and the __init__.py of each
    one's packages, which Python runs first.  What a rule that runs the module depends on."""
    start = _module_file(repo, module)
    if start is None:
        raise ValueError(f"{module} is not a module of the repository {repo}")
    files = _imported_files(repo, start)
    for path in list(files):
        for package in path.relative_to(repo).parents:
            if package != Path(".") and (repo / package / "__init__.py").is_file():
                files.add(repo / package / "__init__.py")
    return tuple(sorted(str(p.relative_to(repo)) for p in files))


def deck_code_version(repo: Path = REPO) -> str:
    """SHA-256 of the templates and of the code that derives and renders the decks (`deck_code`): the
    render rule's parameter, so that editing any of them re-renders (and reruns) the decks of a sweep."""
    h = hashlib.sha256()
    for path in sorted((repo / "templates").glob("*.j2")) + [repo / f for f in deck_code(repo)]:
        h.update(f"== {path.relative_to(repo)}\n".encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def project_commit(repo: Path = REPO) -> str:
    """The project's git commit, with '+dirty' when tracked files differ from it ('unknown' outside git)."""
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=repo,
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def cpu_model() -> str:
    try:
        text = Path("/proc/cpuinfo").read_text(encoding="utf-8", errors="replace")
    except OSError:
        return platform.processor() or platform.machine()
    m = re.search(r"^model name\s*:\s*(.+)$", text, flags=re.M)
    return m.group(1).strip() if m else platform.machine()


def machine() -> dict:
    return {"cpu_model": cpu_model(), "cores": os.cpu_count() or 1, "arch": platform.machine()}
