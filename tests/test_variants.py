"""The variants of issue 11 (presets built on `fast`, one knob each): what they change, that they are
data sets of their own, and tiny real runs of the knobs that take new deck code."""

import copy

import pytest

from settings.config import deep_merge, load_config, read_raw, resolve
from decks.params import derive
from decks.provenance import physics_hash
from decks.render import write_deck
from decks.run import run_deck
from runfiles.parsers import read_events

from conftest import REPO, TINY_CONFIG

RAW = read_raw(REPO / "config.yaml")
VARIANTS = sorted(n for n, body in RAW["presets"].items() if (body or {}).get("base") == "fast")


def leaves(d, where=""):
    out = {}
    for k, v in d.items():
        out.update(leaves(v, f"{where}{k}.") if isinstance(v, dict) else {f"{where}{k}": v})
    return out


def test_there_are_variants_of_every_knob_of_the_issue():
    values: dict = {}
    for n in VARIANTS:
        own = leaves({s: v for s, v in RAW["presets"][n].items() if s not in ("base", "time")})
        knob = "contact.normal_model" if "contact.normal_model" in own else next(iter(own))
        values.setdefault(knob, set()).add(own[knob])
    assert values == {"disks.n": {1000, 3000}, "contact.gammat_over_gamman": {0.0, 1.0},
                      "contact.kt_over_kn": {0.285714, 1.0}, "contact.kn": {4e5, 1.264911e6, 1.264911e7, 4e7},
                      "contact.wall_friction": {0.25, 0.0}, "contact.normal_model": {"hysteresis"}}


@pytest.mark.parametrize("name", VARIANTS)
def test_a_variant_is_fast_but_for_its_own_keys(name):
    fast, var = leaves(resolve(RAW, "fast")), leaves(resolve(RAW, name))
    own = set(leaves({s: v for s, v in RAW["presets"][name].items() if s != "base"}))
    changed = {k for k in fast if fast[k] != var[k]} - {"preset"}
    assert changed == own, f"{name} changes {sorted(changed)}, declares {sorted(own)}"


def test_every_variant_is_a_data_set_of_its_own():
    hashes = {name: physics_hash(resolve(RAW, name), "LIGGGHTS 3.8.0") for name in VARIANTS + ["fast", "paper"]}
    assert len(set(hashes.values())) == len(hashes)


def tiny_with(name: str) -> dict:
    """The tests' tiny silo with the variant's own change, scaled to it: N in proportion to its 150
    disks, κ and dt relative to the paper's κ and fast's dt."""
    tiny = load_config(TINY_CONFIG)
    own = copy.deepcopy({s: v for s, v in RAW["presets"][name].items() if s != "base"})
    if "n" in own.get("disks", {}):
        own["disks"]["n"] = round(tiny["disks"]["n"] * own["disks"]["n"] / RAW["disks"]["n"])
    if "kn" in own.get("contact", {}):
        own["contact"]["kn"] *= tiny["contact"]["kn"] / RAW["contact"]["kn"]
    if "dt_over_tcoll" in own.get("time", {}):
        own["time"]["dt_over_tcoll"] *= tiny["time"]["dt_over_tcoll"] / RAW["presets"]["fast"]["time"]["dt_over_tcoll"]
    cfg = deep_merge(tiny, own)
    cfg["sweep"].update(avalanches=2, segment_avalanches=2)
    return cfg


@pytest.mark.parametrize("name", VARIANTS)
def test_every_variant_renders_on_the_tiny_silo(name, tmp_path):
    write_deck(derive(tiny_with(name), 3.0, 3), tmp_path / "deck")
    assert (tmp_path / "deck" / "in.silo").stat().st_size > 0


@pytest.mark.parametrize("name", ["fast_hyst", "fast_wmu0", "fast_kt1"])
def test_the_new_knobs_run_in_liggghts_and_jam(name, tmp_path):
    p = derive(tiny_with(name), 3.0, 3)
    deck = write_deck(p, tmp_path / "deck")
    with open(tmp_path / "log.txt", "w") as fh:
        run = run_deck(deck, tmp_path / "run" / "seg000", log=fh, segment=0)
    kinds = list(read_events(run / "events.txt").kind)
    assert kinds.count("jam") >= 3 and kinds[-1] == "end"  # the first discharge's jam and two avalanches
