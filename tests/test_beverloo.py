"""postproc.stats.beverloo: the discharge rate during flow per R and its fit by W = C (R − k)^{3/2}."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from postproc.stats import beverloo as B
from flow_tables import C_TRUE, K_TRUE, PHYSICS, PROTO, R_VALUES, synthetic
from postproc.storage.ledger import load
from settings.config import deep_merge, load_config, with_defaults

REPO = Path(__file__).resolve().parent.parent
FAST14 = REPO / "data" / "fast14"


# ------------------------------------------------------------------ the protocol's times

def _derived(physics: dict):
    from decks.params import derive

    cfg = deep_merge(load_config(REPO / "config.yaml", "fast14"), with_defaults(physics))
    return derive(cfg, 3.6, 1)


def _deck_times(physics: dict) -> dict:
    """The times written into the LIGGGHTS deck rendered for a data set's physics, read back from its text."""
    import re

    from decks.render import render_files

    text = render_files(_derived(physics))["in.silo"]

    def one(pattern):
        found = set(re.findall(pattern, text, re.M))
        assert len(found) == 1, (pattern, found)
        return found.pop()

    return {"dt": float(one(r"^timestep\s+(\S+)\s*$")),
            "tap_steps": int(one(r"^variable\s+tap_left equal (\d+)\s*$")),
            "check_steps": int(one(r"^run\s+(\d+)\b")),
            "quiet": float(one(r'\$\{quiet\} > ([0-9.eE+-]+)"')),
            "period": float(one(r"wiggle amplitude .* period (\S+)\s*$"))}


@pytest.mark.parametrize("dataset", ["fast14", "fast_hyst", "fast_kn4e7", "fast_kn4e5"])
def test_protocol_times_are_those_the_deck_runs(dataset):
    """The protocol's times, from the data set's physics alone, are those written into the deck LIGGGHTS runs:
    its timestep, the tap's step count (half the wiggle's period less a step), the check interval and the
    quiet time c t0, rounded up to whole checks."""
    physics = json.loads((REPO / "data" / dataset / "dataset.json").read_text(encoding="utf-8"))["physics"]
    proto, deck = B.Protocol.from_physics(physics, 3.6), _deck_times(physics)
    assert proto.dt == deck["dt"]  # the deck's timestep as written, to the last digit
    assert proto.tap_steps == deck["tap_steps"]
    assert proto.tap_time == pytest.approx(deck["period"] / 2 - deck["dt"], rel=1e-11)  # half a period minus one step
    assert proto.check_time == pytest.approx(deck["check_steps"] * deck["dt"], rel=1e-12)
    assert proto.quiet_time == pytest.approx(deck["quiet"], rel=1e-11)
    d, g = physics["disks"]["d_ave"], physics["silo"]["gravity"]
    assert proto.quiet_time == pytest.approx(physics["protocol"]["jam_c"] * math.sqrt(d / g), rel=1e-12)
    # the strict test tnow − t_quiet0 > c t0 at checks Δ apart first passes floor(c t0 / Δ) + 1 checks on
    assert proto.quiet_checks * proto.check_time > deck["quiet"]
    assert (proto.quiet_checks - 1) * proto.check_time <= deck["quiet"]
    assert proto.quiet_time < proto.quiet_window <= proto.quiet_time + proto.check_time


def test_fast14_times():
    """c t0 = 8 sqrt(0.5/981) s; the tap lasts 1/(2ν) within a step and a half (ν = 8 Hz)."""
    assert PROTO.quiet_time == pytest.approx(8 * math.sqrt(0.5 / 981.0), rel=1e-12)
    assert abs(PROTO.tap_time - 1 / 16) < 1.5 * PROTO.dt
    assert PROTO.quiet_checks == 80 and PROTO.quiet_window - PROTO.quiet_time == pytest.approx(6.8e-4, abs=1e-5)
    assert PROTO.overhead == pytest.approx(PROTO.tap_time + PROTO.quiet_window)


# ------------------------------------------------------------------ the flow time and the rate

def test_flow_time_subtracts_the_tap_and_the_quiet_time():
    t = pd.DataFrame({"start": [2.0], "end": [2.0 + PROTO.tap_time + PROTO.quiet_window + 0.5]})
    assert B.flow_times(t, PROTO).iloc[0] == pytest.approx(0.5, abs=1e-12)


def test_rate_excludes_the_tap_and_the_quiet_time_exactly():
    """Deterministic flow (s/W seconds per avalanche, nothing left after the quiet time): W comes out
    exactly; with the tap or the quiet time left in, it would be 20-60 % lower."""
    W_true = 150.0
    s = np.array([5, 40, 0, 12, 90, 3])
    flow = s / W_true
    start = np.arange(len(s)) * 10.0
    end = start + PROTO.tap_time + flow + PROTO.quiet_window
    sub = pd.DataFrame({"R": 3.6, "seed": [1, 1, 1, 2, 2, 2], "index": [1, 2, 3, 1, 2, 3], "size": s,
                        "start": start, "end": end, "null": s == 0})
    r = B.rate_at(sub, PROTO)
    assert r["W"] == pytest.approx(W_true, rel=1e-9)
    assert r["W_slope"] == pytest.approx(W_true, rel=1e-9)           # no scatter: the line is exact
    assert r["overhead_intercept_s"] == pytest.approx(PROTO.overhead, rel=1e-9)
    assert r["W_with_tap_and_quiet"] < 0.8 * W_true
    assert r["disks"] == s.sum() and r["non_null"] == 5 and r["avalanches"] == 6
    assert r["nulls"] == 1 and r["null_excess_s"] == pytest.approx(0.0, abs=1e-12)


def test_synthetic_truth_is_recovered_within_errors():
    table = synthetic()
    res = B.analyse(table, [], PHYSICS)
    for r in res["per_R"]:
        W_true = C_TRUE * (r["R"] - K_TRUE) ** 1.5
        assert abs(r["W"] - W_true) < 4 * r["fit_err"], r
        assert r["err_kind"] == "runs" and r["runs"] == 2
    f = res["fit"]
    assert abs(f["C"] - C_TRUE) < 3 * f["C_err"], f
    assert abs(f["k"] - K_TRUE) < 3 * f["k_err"], f
    assert f["dof"] == len(R_VALUES) - 2 and f["chi2_dof"] < 4
    # the constant-overhead-free estimate agrees too (the synthetic overhead is constant)
    fs = res["fit_slope"]
    assert abs(fs["C"] - C_TRUE) < 3 * fs["C_err"] and abs(fs["k"] - K_TRUE) < 3 * fs["k_err"], fs
    # the conventions: C' = C / sqrt(g/d), C_B φ = π C'/4
    assert f["C_prime"] == pytest.approx(f["C"] / math.sqrt(981.0 / 0.5))
    assert f["CB_phi"] == pytest.approx(math.pi / 4 * f["C_prime"])
    assert math.isnan(f["CB"])  # no φ: no records, none given


def test_a_fixed_settling_time_left_in_biases_W_but_not_W_slope():
    """What the subtraction leaves (time the packing takes to settle after the quiet time) is a constant
    per avalanche: Σs/Στ falls below the truth, the slope estimate does not."""
    table = synthetic(settle=0.06)
    res = B.analyse(table, [], PHYSICS)
    low = res["per_R"][0]
    W_true = C_TRUE * (low["R"] - K_TRUE) ** 1.5
    assert low["W"] < W_true - 5 * low["fit_err"]
    assert abs(low["W_slope"] - W_true) < 4 * low["W_slope_err"]
    assert low["overhead_intercept_s"] == pytest.approx(PROTO.overhead + 0.06, abs=0.02)
    assert low["null_excess_s"] == pytest.approx(0.06, abs=1e-9)


def test_one_run_uses_blocks():
    r = B.rate_at(synthetic(R_values=(3.6,), seeds=(3,)), PROTO)
    assert r["err_kind"] == "blocks of 10" and math.isnan(r["err_runs"]) and r["err"] == r["err_blocks"] > 0


def test_fit_of_exact_points():
    R = np.array([3.4, 3.7, 4.0, 4.5])
    f = B.fit(R, B.beverloo(R, 50.0, 2.2), np.full(4, 0.5))
    assert f["C"] == pytest.approx(50.0, rel=1e-6) and f["k"] == pytest.approx(2.2, abs=1e-6) and f["chi2"] < 1e-10


# ------------------------------------------------------------------ clear errors

def test_an_R_without_non_null_avalanches_is_an_error():
    table = synthetic()
    table.loc[np.isclose(table["R"], 3.8), "size"] = 0
    with pytest.raises(B.BeverlooError, match=r"R = 3\.80: no non-null avalanche"):
        B.analyse(table, [], PHYSICS)


def test_fewer_than_three_R_is_an_error():
    with pytest.raises(B.BeverlooError, match="at least 3"):
        B.analyse(synthetic(R_values=(3.6, 4.0)), [], PHYSICS)
    with pytest.raises(B.BeverlooError, match="at least 3"):
        B.fit([3.6, 4.0], [100.0, 150.0], [1.0, 1.0])


def test_a_table_shorter_than_the_tap_and_quiet_time_is_refused():
    table = synthetic()
    table.loc[table.index[3], "end"] = table.loc[table.index[3], "start"] + 0.1
    table.loc[table.index[3], "size"] = 7
    with pytest.raises(B.BeverlooError, match="not of this physics"):
        B.analyse(table, [], PHYSICS)


# ------------------------------------------------------------------ the committed ledger

def test_committed_fast14_ledger(tmp_path, capsys):
    """Finite C and k, with 0 < k < 3: k is the width (in d_ave) lost at the edges of the opening, positive and
    of order 1-3.5 d for grains (Cheng et al., Soft Matter 2022: k ≤ ~3.5 for hard particles); it must also
    stay below the smallest R flowing (3.4)."""
    table, records = load([FAST14])
    res = B.analyse(table, records, B.read_physics([FAST14]))
    for f in (res["fit"], res["fit_slope"]):
        assert all(math.isfinite(f[x]) for x in ("C", "C_err", "k", "k_err", "chi2_dof"))
        assert 0 < f["k"] < 3 and f["C"] > 0
    assert len(res["per_R"]) == table["R"].round(6).nunique()
    assert all(r["W"] > 0 and r["err"] > 0 for r in res["per_R"])
    W = [r["W"] for r in res["per_R"]]
    assert W == sorted(W)  # the rate grows with the opening
    fig = tmp_path / "w.png"
    assert B.main([str(FAST14), "--json", "--figure", str(fig)]) == 0
    out = json.loads(capsys.readouterr().out, parse_constant=lambda c: pytest.fail(f"{c} in the JSON"))
    assert out["fit"]["k"] == pytest.approx(res["fit"]["k"]) and fig.stat().st_size > 0
    assert B.main([str(FAST14)]) == 0
    text = capsys.readouterr().out
    assert "| 3.40 |" in text and "C_B φ" in text and "Cheng" in text


def test_command_reports_a_missing_ledger(tmp_path, capsys):
    assert B.main([str(tmp_path / "none")]) == 1
    assert "error:" in capsys.readouterr().err
