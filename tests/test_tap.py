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


@pytest.mark.parametrize("preset", ["paper", "fast", "quick"])
def test_every_preset_closes_its_tap_and_keeps_the_papers_frequency(preset):
    p = derive(load_config(REPO / "config.yaml", preset), 3.4, 1)
    assert p.tap_period == 2 * (p.tap_steps + 1) * p.dt
    # the half period is within one time step of the paper's 1/(2ν)
    assert abs(0.5 * p.tap_period - 0.5 / p.tap_frequency_nominal) <= p.dt
    assert p.tap_frequency == pytest.approx(1.0 / p.tap_period)
    per_tap = wiggle_displacement(p.tap_amplitude, float(f"{p.tap_period:.17g}"), p.dt, p.tap_steps)
    assert abs(1000 * per_tap) < 1e-9
