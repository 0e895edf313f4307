"""The variants of issue 11 (presets built on `fast`, one knob each): what they change, that they are
data sets of their own, and tiny real runs of the knobs that take new deck code."""

import copy
import json
import math
import re

import numpy as np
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


def matrix(deck: str, name: str) -> np.ndarray:
    """The per-type-pair matrix `name` of a deck's `fix ... property/global name peratomtypepair n` command."""
    found = re.findall(rf"^fix +\S+ all property/global {name} peratomtypepair (\d+) &\n(.*?)\n\n", deck, re.M | re.S)
    assert len(found) == 1, f"{len(found)} {name} matrices in the deck"
    n, rows = int(found[0][0]), found[0][1]
    return np.array([float(v) for v in rows.replace("&", " ").split()]).reshape(n, n)


def timestep(deck: str) -> float:
    (dt,) = re.findall(r"^timestep +(\S+)$", deck, re.M)
    return float(dt)


def cfg_wall_type(cfg: dict) -> int:
    """The wall's atom type: one after the disks' size classes (one class when the disks are all alike)."""
    return (cfg["disks"]["size_classes"] if cfg["disks"]["delta_d"] > 0 else 1) + 1


def deck_has(name: str, key: str, want, cfg: dict, files: dict) -> None:
    """The variant's value `want` of `key` where LIGGGHTS (or params.json, for the post-processing) takes it."""
    deck, ct = files["in.silo"], cfg["contact"]
    hyst = ct["normal_model"] == "hysteresis"
    if key == "disks.n":
        assert re.search(rf"^{want} atoms$", files["data.silo"], re.M)
        atoms = files["data.silo"].split("\nAtoms\n\n")[1].split("\n\nVelocities")[0].strip().splitlines()
        assert len(atoms) == want and sorted(int(a.split()[0]) for a in atoms) == list(range(1, want + 1))
    elif key == "contact.kn":
        assert np.allclose(matrix(deck, "kn"), want, rtol=1e-11, atol=0), f"{name}: kn matrix, not κ = {want:g}"
    elif key == "contact.kt_over_kn" and hyst:  # hooke/hysteresis has k_t = k_n built in: no kt matrix to set
        assert want == 1.0 and "pair_style      gran model hooke/hysteresis " in deck and " kt peratomtypepair" not in deck
    elif key == "contact.kt_over_kn":
        assert np.allclose(matrix(deck, "kt"), want * ct["kn"], rtol=1e-11, atol=0), \
            f"{name}: kt matrix {np.unique(matrix(deck, 'kt'))}, not k_t/κ = {want:g} of κ = {ct['kn']:g}"
    elif key == "contact.gammat_over_gamman":
        gn = matrix(deck, "gamman")
        assert (gn > 0).all() and np.allclose(matrix(deck, "gammat"), want * gn, rtol=1e-11, atol=0), \
            f"{name}: gammat matrix is not γ_t/γ_n = {want:g} of the gamman matrix"
    elif key == "contact.wall_friction":
        mu, w = matrix(deck, "coefficientFriction"), cfg_wall_type(cfg) - 1
        disks = np.delete(np.delete(mu, w, 0), w, 1)
        assert (mu[w, :] == want).all() and (mu[:, w] == want).all(), \
            f"{name}: disk-wall coefficientFriction {np.unique(mu[w])}, not contact.wall_friction = {want:g}"
        assert (disks == ct["friction"]).all(), f"{name}: disk-disk friction {np.unique(disks)}, not {ct['friction']:g}"
    elif key == "contact.normal_model":
        assert want == "hysteresis"
        assert "pair_style      gran model hooke/hysteresis tangential history\n" in deck
        walls = re.findall(r"fix +walls all wall/gran model (\S+) ", deck)
        assert len(walls) == 3 and set(walls) == {"hooke/hysteresis"} and "hooke/stiffness" not in deck
        assert " gamman peratomtypepair" not in deck and (matrix(deck, "coefficientPlasticityDepth") > 0).all()
    elif key == "time.dt_over_tcoll":
        m_ave = cfg["disks"]["density"] * math.pi * cfg["disks"]["d_ave"] ** 2 / 4
        assert timestep(deck) == pytest.approx(want * math.pi * math.sqrt(m_ave / ct["kn"]), rel=1e-11)
    elif key in ("protocol.max_overlap", "protocol.max_wall_overlap"):
        assert json.loads(files["params.json"])[key.split(".")[1]] == pytest.approx(want * cfg["disks"]["d_ave"], rel=1e-12)
    else:
        raise AssertionError(f"{name}: no check of {key} in the deck; add one here")


@pytest.mark.parametrize("name", VARIANTS)
def test_every_variant_renders_on_the_tiny_silo(name, tmp_path):
    """The tiny silo's deck of each variant holds the variant's own values (scaled as tiny_with scales them)
    in the LIGGGHTS commands that use them, values that differ from those of the deck of fast."""
    cfg, base = tiny_with(name), tiny_with("fast")
    deck = write_deck(derive(cfg, 3.0, 3), tmp_path / "deck")
    files = {f.name: f.read_text() for f in deck.iterdir()}
    own = leaves({s: v for s, v in RAW["presets"][name].items() if s != "base"})
    assert own
    for key in own:
        want, was = leaves(cfg)[key], leaves(base)[key]
        if key == "contact.wall_friction" and was is None:
            was = base["contact"]["friction"]
        assert want != was, f"{name}: {key} = {want!r} on the tiny silo, as fast's"
        deck_has(name, key, want, cfg, files)


@pytest.mark.parametrize("name", ["fast_hyst", "fast_wmu0", "fast_kt1"])
def test_the_new_knobs_run_in_liggghts_and_jam(name, tmp_path):
    p = derive(tiny_with(name), 3.0, 3)
    deck = write_deck(p, tmp_path / "deck")
    with open(tmp_path / "log.txt", "w") as fh:
        run = run_deck(deck, tmp_path / "run" / "seg000", log=fh, segment=0)
    kinds = list(read_events(run / "events.txt").kind)
    assert kinds.count("jam") >= 3 and kinds[-1] == "end"  # the first discharge's jam and two avalanches
