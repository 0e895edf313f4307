"""A knob scanned (postproc.stats.scan) on synthetic data sets of known truth: an exact power law is
recovered and not rejected; a ⟨s⟩ that levels off is told from it; only one-knob variants join."""

import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from settings.config import with_defaults
from postproc.stats import scan as S
from postproc.storage.ledger import LedgerError

from conftest import REPO

BASE = {"contact.kn": 4.0e6, "contact.friction": 0.5, "disks.n": 2000, "protocol.max_overlap": 0.1}


def sizes_table(mean, n, seed, runs=4, R=3.6):
    rng = np.random.default_rng(seed)
    s = rng.geometric(1.0 / mean, n)
    s[rng.random(n) < 0.03] = 0
    return pd.DataFrame({"R": R, "seed": np.repeat(np.arange(runs), n // runs), "index": np.tile(np.arange(n // runs), runs),
                         "size": s})


def data_set(name, kn, mean, n=2000, seed=0, **other):
    return {"name": name, "physics": {**BASE, "contact.kn": kn, **other}, "table": sizes_table(mean, n, seed)}


def test_an_exact_power_law_is_recovered_and_not_rejected():
    kns = [1.26e6, 4e6, 1.26e7, 4e7]
    sets = [data_set(f"k{i}", k, 48.0 * (k / 4e6) ** -0.5, seed=i) for i, k in enumerate(kns)]
    sets.insert(0, sets.pop(1))  # the base (4e6) first
    res = S.scan_sets("contact.kn", sets, 3.6)
    assert [p["value"] for p in res["points"]] == kns  # sorted by value
    f = res["power_law"]
    assert abs(f["alpha"] + 0.5) < 3 * f["alpha_err"] and f["alpha_err"] < 0.03 and f["dof"] == 2
    assert f["p"] > 1e-3
    g = res["plateau"]  # no plateau where there is none: s_∞ consistent with 0, β the exponent
    assert g["s_inf"] < 3 * g["s_inf_err"] and abs(g["beta"] - 0.5) < 3 * g["beta_err"]
    for e in res["local_exponents"]:
        assert abs(e["exponent"] + 0.5) < 4 * e["err"]
    assert res["base"] == "k1" and not res["last_and_first_share_a_point"]


def test_a_mean_that_levels_off_is_told_from_one_power_law(tmp_path):
    kns = [1.26e6, 4e6, 1.26e7, 4e7]
    sets = [data_set(f"k{i}", k, 30.0 + 60.0 * 1.26e6 / k, seed=10 + i) for i, k in enumerate(kns)]
    res = S.scan_sets("contact.kn", sets, 3.6)
    le = res["local_exponents"]
    assert le[0]["exponent"] < le[1]["exponent"] < le[2]["exponent"] < 0  # flatter and flatter
    assert res["last_vs_first_sigmas"] > 5
    assert res["power_law"]["p"] < 1e-4  # one exponent does not describe it
    f = res["plateau"]  # ... and the levelling off does, with its truth s_∞ = 30, β = 1
    assert abs(f["s_inf"] - 30.0) < 3 * f["s_inf_err"] and abs(f["beta"] - 1.0) < 3 * f["beta_err"] and f["p"] > 1e-3
    text = S.markdown(res)
    assert "local exponents" in text and "p = " in text
    S.figure(res, tmp_path / "scan.png")
    assert (tmp_path / "scan.png").stat().st_size > 10_000


def test_only_the_variants_that_change_the_knob_alone_join_the_scan():
    sets = [data_set("fast", 4e6, 48.0), data_set("stiff", 4e7, 30.0, seed=1),
            data_set("soft_guarded", 4e5, 90.0, seed=2, **{"protocol.max_overlap": 0.25}),  # a guard is not physics
            data_set("both", 4e7, 30.0, seed=3, **{"contact.friction": 0.25}),
            data_set("same", 4e6, 48.0, seed=4),
            {"name": "empty", "physics": {}, "table": None}]
    res = S.scan_sets("contact.kn", sets, 3.6)
    assert [p["data_set"] for p in res["points"]] == ["soft_guarded", "fast", "stiff"]
    why = {o["data_set"]: o["why"] for o in res["left_out"]}
    assert why == {"both": "differs in contact.friction", "same": "contact.kn is the base's", "empty": "no runs yet"}
    with pytest.raises(LedgerError, match="no contact.kt"):
        S.scan_sets("contact.kt", sets, 3.6)
    none = S.scan_sets("contact.kn", sets, 4.0)  # no avalanches at that R: said, nothing fitted
    assert none["points"] == [] and none["power_law"] is None and "a scan needs 2" in S.markdown(none)


def test_a_record_older_than_a_key_holds_its_default():
    old = {"contact": {"kn": 4e6}, "time": {"dt_over_tcoll": 0.1}}
    new = {"contact": {"kn": 4e6, "normal_model": "dashpot"}, "time": {"dt_over_tcoll": 0.1, "calibrate_damping": False}}
    a, b = S.flatten(with_defaults(old)), S.flatten(with_defaults(new))
    assert S.differing(a, b) == []
    assert S.differing(a, S.flatten(with_defaults({**new, "contact": {"kn": 4e6, "normal_model": "hysteresis"}}))) \
        == ["contact.normal_model"]


def test_the_command_scans_the_committed_ledgers_and_names_what_it_left_out():
    """The committed stiffness variants against `fast` (R = 3.6): κ rises along the scan, and the
    variants that change another knob too are left out by name."""
    out = subprocess.run([sys.executable, "-m", "postproc.stats.scan", "--knob", "contact.kn", "--R", "3.6", "--base",
                          "data/fast", "data/fast_kn1.3e6", "data/fast_kn1.3e7", "data/fast_kt1", "--json"],
                         cwd=REPO, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    import json

    res = json.loads(out.stdout)
    values = [p["value"] for p in res["points"]]
    assert values == sorted(values) and 4e6 in values and len(values) == 3
    assert {o["data_set"]: o["why"] for o in res["left_out"]} == {
        "fast_kt1": "differs in contact.kt_over_kn, time.dt_over_tcoll"}
    assert all(math.isfinite(p["sem"]) and p["avalanches"] >= 300 for p in res["points"])
    bad = subprocess.run([sys.executable, "-m", "postproc.stats.scan", "--knob", "contact.kn", "--R", "3.6", "--base",
                          "data/no_such_set", "data/fast"], cwd=REPO, capture_output=True, text=True)
    assert bad.returncode == 1 and "no_such_set" in bad.stderr
