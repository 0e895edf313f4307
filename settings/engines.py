"""Which engines a command of ./run will need, so that ./run installs LAMMPS only when asked for.

    python -m settings.engines sweep|campaign [ARGS...]      prints the engines, one per line

ARGS are those given to `./run sweep` (Snakemake's: `--config`/`-C` KEY=VALUE pairs such as
engine=lammps or preset=NAME, also as `--config=KEY=VALUE`; `--configfile FILE`; targets, where a
results/<preset>@<engine>/ path names its engine) or to `./run campaign` (`--preset NAME ...` or
`--preset=NAME`, `--config FILE`; what follows `--` is Snakemake's and not read).  Each config is
resolved as the command resolves it (settings.config: the preset's own engine, the top-level one,
or engine=... on the command line).  A name that config.yaml does not define is left to the command
itself to refuse.
"""

from __future__ import annotations

import re
import sys

import yaml

from .config import ENGINE_MARK, ConfigError, deep_merge, read_raw, resolve

TARGET_ENGINE = re.compile(r"results/[^/@]+" + ENGINE_MARK + r"([a-z]+)")


def _values(args: list[str], i: int) -> tuple[list[str], int]:
    """The values after an option, up to the next option."""
    out = []
    while i < len(args) and not args[i].startswith("-"):
        out.append(args[i])
        i += 1
    return out, i


def parse(command: str, args: list[str]) -> dict:
    """The options of ARGS that decide an engine: config pairs, config files, presets, named engines."""
    if command == "campaign" and "--" in args:
        args = args[:args.index("--")]
    pairs, files, presets, engines, i = {}, [], [], set(), 0
    while i < len(args):
        a = args[i]
        opt, eq, inline = a.partition("=") if a.startswith("--") else (a, "", "")
        if opt in ("--config", "-C"):
            vals, i = _values(args, i + 1)
            vals = ([inline] if eq else []) + vals
            for v in vals:
                if command == "campaign" or v.endswith((".yaml", ".yml")):
                    files.append(v)
                elif "=" in v:
                    key, value = v.split("=", 1)
                    pairs[key] = value
            continue
        if opt == "--configfile":
            vals, i = _values(args, i + 1)
            files += ([inline] if eq else []) + vals
            continue
        if opt == "--preset":
            vals, i = _values(args, i + 1)
            presets += ([inline] if eq else []) + vals
            continue
        engines.update(TARGET_ENGINE.findall(a))
        i += 1
    return {"pairs": pairs, "files": files, "presets": presets, "engines": engines}


def requested(command: str, args: list[str]) -> set[str]:
    opts = parse(command, args)
    out = set(opts["engines"])
    try:
        if command == "campaign" and opts["files"]:
            raw = read_raw(opts["files"][0])
        else:
            raw = read_raw()
            for f in opts["files"]:
                with open(f, encoding="utf-8") as fh:
                    raw = deep_merge(raw, yaml.safe_load(fh) or {})
    except (OSError, ConfigError, yaml.YAMLError):
        return out | {opts["pairs"].get("engine", "liggghts")}
    pairs = dict(opts["pairs"])
    presets = list(opts["presets"])
    if "preset" in pairs:
        presets.append(pairs.pop("preset"))
    if "engine" in pairs:
        raw = dict(raw, engine=pairs.pop("engine"))
    if not presets:  # the campaign's own preset, or the sweep's (config.yaml's `preset`)
        presets = [(raw.get("campaign") or {}).get("preset") if command == "campaign" else None]
    for name in presets:
        try:
            out.add(resolve(raw, name)["engine"])
        except ConfigError:
            out.add(raw.get("engine", "liggghts") if isinstance(raw.get("engine"), str) else "liggghts")
    return out


def main(argv=None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] not in ("sweep", "campaign"):
        print("usage: python -m settings.engines sweep|campaign [ARGS...]", file=sys.stderr)
        return 2
    for engine in sorted(requested(args[0], args[1:])):
        print(engine)
    return 0


if __name__ == "__main__":
    sys.exit(main())
