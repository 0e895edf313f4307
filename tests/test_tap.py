"""The tap returns the silo to its place: measured by LIGGGHTS (a wall-force probe, decks.tapprobe)."""

import dataclasses
import math

import numpy as np
import pytest

from settings.config import load_config
from decks.params import derive
from decks.tapprobe import drift

from conftest import REPO, TINY_CONFIG


def wiggle_displacement(A, period, dt, steps):
    """Net displacement of LIGGGHTS' wiggle after `steps` steps: sum of A ω cos(ω i dt) dt, i = 1..steps."""
    w = 2.0 * math.pi / period
    i = np.arange(1, steps + 1)
    return float(np.sum(A * w * np.cos(w * i * dt) * dt))


@pytest.fixture(scope="module")
def tiny():
    cfg = load_config(TINY_CONFIG)
    cfg["time"]["dt_over_tcoll"] = 0.05  # fewer steps per tap: 1000 taps in a few seconds
    return derive(cfg, 2.8, 1)


def test_1000_taps_bring_the_mesh_back_within_1e9_cm(tiny):
    assert abs(drift(tiny, 1000)) < 1e-9


def test_the_probe_sees_the_drift_of_a_tap_that_does_not_close(tiny):
    """With the config's nominal period 1/ν (the old deck) the mesh drifts by the wiggle's sum each tap:
    the probe measures it, so the test above could fail."""
    old = dataclasses.replace(tiny, tap_period=1.0 / tiny.tap_frequency_nominal)
    expected = wiggle_displacement(old.tap_amplitude, old.tap_period, old.dt, old.tap_steps)
    assert abs(expected) > 1e-5
    assert drift(old, 10) == pytest.approx(10 * expected, rel=1e-6)


def deck_tap(p) -> dict:
    """The tap as the LIGGGHTS deck rendered for `p` runs it, read back from its text: the timestep,
    the steps of the tap and the wiggle's period."""
    import re

    from decks.render import render_files

    text = render_files(p)["in.silo"]
    (dt,) = re.findall(r"^timestep\s+(\S+)\s*$", text, re.M)
    (steps,) = re.findall(r"^variable\s+tap_left equal (\d+)\s*$", text, re.M)
    (period,) = re.findall(r"^fix\s+tap all move/mesh mesh silo wiggle amplitude 0\.0 (\S+) 0\.0 period (\S+)\s*$", text, re.M)
    return {"dt": float(dt), "steps": int(steps), "amplitude": float(period[0]), "period": float(period[1])}


@pytest.mark.parametrize("preset", ["paper", "fast", "fast14", "quick"])
def test_every_preset_closes_its_tap_and_keeps_the_papers_frequency(preset):
    """What the deck gives LIGGGHTS: a wiggle whose period is the one recorded (to the last bit, so the
    frequency recorded is the one run), within one step of the paper's half period, and whose tap of
    tap_steps steps brings the silo back to its place."""
    p = derive(load_config(REPO / "config.yaml", preset), 3.4, 1)
    deck = deck_tap(p)
    assert (deck["dt"], deck["steps"], deck["amplitude"]) == (p.dt, p.tap_steps, p.tap_amplitude)
    assert deck["period"] == p.tap_period  # the deck carries it in full precision
    assert 1.0 / deck["period"] == p.tap_frequency
    assert deck["period"] == 2 * (deck["steps"] + 1) * deck["dt"]
    # the half period is within one time step of the paper's 1/(2ν)
    assert abs(0.5 * deck["period"] - 0.5 / p.tap_frequency_nominal) <= deck["dt"]
    per_tap = wiggle_displacement(deck["amplitude"], deck["period"], deck["dt"], deck["steps"])
    assert abs(1000 * per_tap) < 1e-9
