"""Load and validate `config.yaml`.

The file holds the paper's parameters (cgs units) plus named presets that
override any subset of them.  `load_config` returns the merged parameters of
one preset as a plain nested dict, after checking it against
`schemas/config.schema.yaml`.  Physical consistency (geometry, time step) is
checked by :func:`decks.params.derive`, which is where every derived quantity
is computed.
"""

from __future__ import annotations

import copy
import functools
from pathlib import Path
from typing import Any

import jsonschema
import yaml

REPO = Path(__file__).resolve().parent.parent
SCHEMA_PATH = REPO / "schemas" / "config.schema.yaml"
SECTIONS = ("engine", "disks", "contact", "silo", "time", "protocol", "sweep", "output", "overhead", "analysis")


class ConfigError(ValueError):
    """A configuration value is missing, misspelt, of the wrong type or impossible."""


@functools.cache
def _parsed_schema(mtime_ns: int) -> dict:
    with open(SCHEMA_PATH, encoding="utf-8") as fh:
        return yaml.safe_load(fh)


def load_schema() -> dict:
    """The config schema, parsed once per version of the file (a copy: callers may change it).  Every
    resolved preset validates against it, and a ledger's results page resolves hundreds."""
    return copy.deepcopy(_parsed_schema(SCHEMA_PATH.stat().st_mtime_ns))


def _path(prefix: str, error: jsonschema.ValidationError) -> str:
    parts = [prefix] if prefix else []
    parts += [str(p) for p in error.absolute_path]
    return ".".join(parts) or "<top level>"


def _describe(error: jsonschema.ValidationError, prefix: str) -> str:
    where = _path(prefix, error)
    if error.validator == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        extra = sorted(set(error.instance) - set(allowed))
        return f"unknown key(s) {', '.join(repr(e) for e in extra)} in {where} (allowed: {', '.join(allowed)})"
    if error.validator == "required":
        return f"{where}: {error.message}"
    return f"{where} = {error.instance!r}: {error.message}"


def _validate(instance: Any, schema: dict, prefix: str = "") -> None:
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(instance), key=lambda e: list(e.absolute_path))
    if errors:
        raise ConfigError("invalid configuration: " + "; ".join(_describe(e, prefix) for e in errors))


def _fill_defaults(instance: dict, schema: dict) -> dict:
    """Missing keys of each section take the schema's `default`."""
    out = copy.deepcopy(instance)
    for name, sub in schema.get("properties", {}).items():
        if name not in out and "default" in sub:
            out[name] = copy.deepcopy(sub["default"])
        if sub.get("type") == "object" and "properties" in sub:
            out[name] = _fill_defaults(out.get(name, {}), sub)
    return out


_TRUE, _FALSE = {"true", "yes", "on"}, {"false", "no", "off"}


def _coerce_leaf(value, schema: dict, where: str):
    kinds = schema.get("type")
    kinds = [kinds] if isinstance(kinds, str) else list(kinds or [])
    if not isinstance(value, str) or not kinds or "string" in kinds:
        return value
    text = value.strip()
    for kind in kinds:
        try:
            if kind == "integer":
                return int(text)
            if kind == "number":
                return float(text)
        except ValueError:
            continue
        if kind == "boolean" and text.lower() in _TRUE | _FALSE:
            return text.lower() in _TRUE
        if kind == "null" and text.lower() in ("null", "none", "~"):
            return None
    raise ConfigError(f"invalid configuration: {where} = {value!r} is not {' or '.join(kinds)}")


def coerce(value, schema: dict, where: str = ""):
    """`value` with the string leaves turned into the types the schema asks for.

    Snakemake reads nested `--config` values (`"sweep={R: [3.6], seeds: [1]}"`) with YAML's base
    loader, so every leaf arrives as a string; this makes them the numbers, integers and booleans
    the schema expects, and names the key of a leaf that does not convert."""
    if isinstance(value, dict):
        props = schema.get("properties", {})
        extra = schema.get("additionalProperties")
        out = {}
        for k, v in value.items():
            sub = props.get(k, extra if isinstance(extra, dict) else {})
            out[k] = coerce(v, sub, f"{where}.{k}" if where else str(k))
        return out
    if isinstance(value, list):
        items = schema.get("items", {})
        return [coerce(v, items, f"{where}[{i}]") for i, v in enumerate(value)]
    if "oneOf" in schema and isinstance(value, str):
        for option in schema["oneOf"]:
            try:
                return coerce(value, option, where)
            except ConfigError:
                continue
    return _coerce_leaf(value, schema, where)


def coerce_config(raw: dict) -> dict:
    """Coerce a whole raw config, the presets' sections by the sections' own schemas."""
    schema = load_schema()
    out = coerce({k: v for k, v in raw.items() if k != "presets"}, schema)
    if isinstance(raw.get("presets"), dict):
        out["presets"] = {name: ({sec: (coerce(val, schema["properties"].get(sec, {}), f"presets.{name}.{sec}")
                                        if sec != "base" else val)
                                  for sec, val in body.items()} if isinstance(body, dict) else body)
                          for name, body in raw["presets"].items()}
    elif "presets" in raw:
        out["presets"] = raw["presets"]
    return out


def preset_body(presets: dict, name: str) -> dict:
    """The overrides of preset `name`, with those of its `base` chain merged under them: a variant is
    its base preset plus what it changes (`fast_n1000: {base: fast, disks: {n: 1000}}`)."""
    chain, at = [], name
    while at is not None:
        if at in chain:
            raise ConfigError(f"invalid configuration: presets.{name}: the base chain "
                              f"{' -> '.join(chain + [at])} is a cycle")
        if at not in presets:
            where = f"presets.{chain[-1]}.base" if chain else "preset"
            raise ConfigError(f"invalid configuration: {where} = {at!r} is not an entry of presets "
                              f"(have: {', '.join(sorted(presets))})")
        chain.append(at)
        at = (presets[at] or {}).get("base")
    body: dict = {}
    for link in reversed(chain):
        body = deep_merge(body, {k: v for k, v in (presets[link] or {}).items() if k != "base"})
    return body


def shadowed(raw: dict, preset: str) -> list[str]:
    """One line per top-level value that the preset replaces with a different one: an edit of the
    top-level value does nothing while this preset is chosen, which the user should hear."""
    presets = raw.get("presets") or {}
    body = preset_body(presets, preset) if preset in presets else {}
    notes = []

    def walk(top, over, where):
        for k, v in over.items():
            here = f"{where}.{k}"
            if isinstance(v, dict) and isinstance(top.get(k), dict):
                walk(top[k], v, here)
            elif k in top and top[k] != v:
                notes.append(f"note: preset {preset!r} sets {here} = {v!r}; the top-level {top[k]!r} is not used "
                             f"(edit presets.{preset}.{here}, or choose another preset)")
    for section, over in body.items():
        if isinstance(over, dict) and isinstance(raw.get(section), dict):
            walk(raw[section], over, section)
    return notes


def deep_merge(base: dict, override: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def resolve(raw: dict, preset: str | None = None) -> dict:
    """Validate a raw config mapping and return the merged parameters of `preset`.

    The result has the sections of SECTIONS plus `preset` (its name)."""
    if not isinstance(raw, dict):
        raise ConfigError("invalid configuration: the top level must be a mapping")
    schema = load_schema()
    top = {k: v for k, v in raw.items()}
    if preset is not None:
        top["preset"] = preset
    # Snakemake's --config may deliver the preset name as a non-string.
    if "preset" in top and not isinstance(top["preset"], str):
        top["preset"] = str(top["preset"])
    _validate(top, schema)
    filled = _fill_defaults(top, schema)
    name = filled["preset"]
    presets = filled["presets"]
    body = preset_body(presets, name)
    base = {k: filled[k] for k in SECTIONS}
    merged = deep_merge(base, body)
    merged_full = dict(merged, preset=name, presets={})
    _validate(merged_full, schema, prefix=f"presets.{name}" if body else "")
    merged["preset"] = name
    return merged


def with_defaults(sections: dict) -> dict:
    """Run-parameter sections (e.g. a ledger's recorded `physics`) with the schema's defaults filled
    in: a record written before a key existed holds that key's default (a record without `engine` is
    LIGGGHTS', the default engine)."""
    schema = load_schema()
    keys = set(sections) | {"engine"}
    sub = {"properties": {k: schema["properties"][k] for k in keys if k in schema["properties"]}}
    return _fill_defaults(sections, sub)


PHYSICS_SECTIONS = ("engine", "disks", "contact", "silo", "time", "protocol")  # what a run's physics is
ENGINE_MARK = "@"  # results/<preset>@<engine>/: a preset run by another engine than LIGGGHTS


def target_name(cfg: dict) -> str:
    """The folder name under results/ of a resolved config: its preset, and @<engine> for an engine other
    than LIGGGHTS, so that two engines' runs of one preset never share a folder."""
    engine = cfg.get("engine", "liggghts")
    return cfg["preset"] if engine == "liggghts" else f"{cfg['preset']}{ENGINE_MARK}{engine}"


def overhead_cuts(cfg: dict) -> list[str]:
    """The deck cuts a resolved config's overhead.cuts names for its engine (decks.overhead checks them)."""
    return list(cfg.get("overhead", {}).get("cuts", {}).get(cfg.get("engine", "liggghts"), []))


def deck_parameters(cfg: dict) -> dict:
    """The parameters a deck of a resolved config depends on (rules/common.smk renders from them): the
    physics sections and `output`, the run and segment length, the folder name as the preset, and the
    deck cuts the config keeps for its engine, only where it keeps any (a config that keeps none has no
    `overhead` key here, so the cuts' code leaves its decks' parameters alone)."""
    out = {k: cfg[k] for k in (*PHYSICS_SECTIONS, "output")}
    out["sweep"] = {k: cfg["sweep"][k] for k in ("avalanches", "segment_avalanches")}
    out["preset"] = target_name(cfg)  # the folder results/<preset>/ (P@ENGINE): the campaign renders it so too
    if cuts := overhead_cuts(cfg):
        out["overhead"] = {"cuts": {cfg.get("engine", "liggghts"): cuts}}
    return out


def target_config(raw: dict, target: str) -> dict:
    """The parameters of results/<target>/: target is a preset P or P@ENGINE.  P@ENGINE is P run by that
    engine; plain P is P as config.yaml (and --config) resolve it, and must then be LIGGGHTS': a config
    that runs P in another engine names its folder P@ENGINE, which this refusal says."""
    name, mark, engine = target.partition(ENGINE_MARK)
    cfg = resolve(raw, name)
    if mark:
        allowed = load_schema()["properties"]["engine"]["enum"]
        if engine not in allowed:
            raise ConfigError(f"{target!r}: unknown engine {engine!r} after {ENGINE_MARK} (have: {', '.join(allowed)})")
        cfg = dict(cfg, engine=engine)
    if target_name(cfg) != target:
        raise ConfigError(f"results/{target}/ is the folder of {target_name(dict(cfg, engine='liggghts'))} run by LIGGGHTS, and "
                          f"this config runs {name} in {cfg['engine']}: its folder is results/{target_name(cfg)}/")
    return cfg


def section(raw: dict, name: str) -> dict:
    """A top-level section that is not part of a run's parameters (e.g. `campaign`), validated and with
    the schema's defaults filled in."""
    schema = load_schema()
    _validate(raw, schema)
    sub = {"properties": {name: schema["properties"][name]}}
    return _fill_defaults({name: raw.get(name, {})}, sub)[name]




def plan_dataset(raw: dict, preset: str) -> str:
    """The ledger folder under data/ that a preset's campaign plan fills: its `dataset`, else the preset."""
    return (section(raw, "campaign")["plans"].get(preset) or {}).get("dataset", preset)


def read_raw(path: str | Path = REPO / "config.yaml") -> dict:
    """The YAML mapping of a config file, with a clear error when it is missing or not YAML."""
    path = Path(path)
    try:
        with open(path, encoding="utf-8") as fh:
            return yaml.safe_load(fh)
    except FileNotFoundError as exc:
        raise ConfigError(f"config file {path} does not exist") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"config file {path} is not valid YAML: {exc}") from exc


def load_config(path: str | Path = REPO / "config.yaml", preset: str | None = None) -> dict:
    """Read a YAML config file and return the merged parameters of one preset."""
    return resolve(read_raw(path), preset)


def roles(raw: dict | None = None) -> dict:
    """config.yaml's `roles` (or `raw`'s), with the schema's defaults: the presets of the stated physics,
    its validation, the variants' base and the best point.  Only this section is validated here, so that
    a config broken elsewhere is refused by name where it is used, not when this module is imported."""
    raw = read_raw() if raw is None else raw
    sub = {"type": "object", "properties": {"roles": load_schema()["properties"]["roles"]}}
    part = {"roles": (raw or {}).get("roles") or {}}
    _validate(part, sub)
    return _fill_defaults(part, sub)["roles"]


ROLES = roles()                    # of the repository's config.yaml
BEST = ROLES["best"]               # the preset of the search's best point (its data sets: those of its physics)
STATED = ROLES["stated"]           # the paper's stated physics at the campaign's time step
VALIDATION = ROLES["validation"]   # the paper's own time step, against which STATED is validated
VARIANTS_BASE = ROLES["variants_base"]  # the base of the modelling-choice variants
