"""Which engines a command of ./run will need, so that ./run installs LAMMPS only when asked for.

    python -m settings.engines sweep|campaign [ARGS...]      prints the engines, one per line

ARGS are those given to `./run sweep` (Snakemake's, where `--config` takes KEY=VALUE pairs such as
engine=lammps or preset=NAME) or to `./run campaign` (`--preset NAME ...`, `--config FILE`).  The
engine is the resolved preset's: config.yaml's `engine`, a preset's own, or engine=... on the command
line.  A name that config.yaml does not define is left to the command itself to refuse.
"""

from __future__ import annotations

import sys

from .config import ConfigError, read_raw, resolve


def requested(command: str, args: list[str]) -> set[str]:
    pairs, presets, config_file, i = {}, [], None, 0
    while i < len(args):
        a = args[i]
        if a == "--config":
            i += 1
            while i < len(args) and not args[i].startswith("-"):
                if args[i].endswith((".yaml", ".yml")):
                    config_file = args[i]
                elif "=" in args[i]:
                    key, value = args[i].split("=", 1)
                    pairs[key] = value
                i += 1
            continue
        if a == "--preset":
            i += 1
            while i < len(args) and not args[i].startswith("-"):
                presets.append(args[i])
                i += 1
            continue
        i += 1
    try:
        raw = read_raw(config_file) if config_file else read_raw()
    except (OSError, ConfigError):
        return {pairs.get("engine", "liggghts")}
    if "engine" in pairs:
        return {pairs["engine"]}
    if "preset" in pairs:
        presets.append(pairs["preset"])
    if not presets:  # the campaign's own preset, or the sweep's (config.yaml's `preset`)
        presets = [(raw.get("campaign") or {}).get("preset") if command == "campaign" else None]
    out = set()
    for name in presets:
        try:
            out.add(resolve(raw, name)["engine"])
        except ConfigError:
            out.add("liggghts")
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
