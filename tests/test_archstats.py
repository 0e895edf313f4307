"""postproc.stats.archstats on synthetic arch columns of known truth, and on the committed (older) ledger."""

import numpy as np
import pandas as pd
import pytest

from postproc.stats import archstats as A
from postproc.storage.ledger import TABLE_COLUMNS

REPO = __import__("pathlib").Path(__file__).resolve().parent.parent


def synthetic(n=6000, seed=3) -> pd.DataFrame:
    """Arches whose tap fails with P = 0.30 when convex, 0.10 at 180-200°, 0.02 beyond 200°; sizes 4-10."""
    rng = np.random.default_rng(seed)
    R = rng.choice([3.4, 3.9], n)
    size = rng.integers(4, 11, n)
    angle = rng.uniform(120, 260, n)
    p_fail = np.where(angle <= 180, 0.30, np.where(angle <= 200, 0.10, 0.02))
    failed = rng.random(n) < p_fail
    rows = pd.DataFrame({"R": R, "seed": 1, "index": np.arange(1, n + 1), "size": 10, "start": 0.0, "end": 1.0,
                         "null": False, "arch_n": size, "arch_max_angle": angle, "arch_convex": angle <= 180,
                         "arch_span": 1.8, "tap_broke": ~failed, "arch_height": 1.2})
    return rows[TABLE_COLUMNS]


def test_the_tap_failure_against_the_largest_angle_is_recovered():
    res = A.analyse(synthetic(), older_runs=0)
    bins = {(b["low"], b["high"]): b for b in res["tap_failed_vs_max_angle"]}
    for (lo, hi), truth in (((0.0, 180.0), 0.30), ((180.0, 200.0), 0.10), ((200.0, 220.0), 0.02), ((220.0, 360.0), 0.02)):
        b = bins[(lo, hi)]
        assert abs(b["p"] - truth) < 3 * b["err"], (lo, hi, b)
    conv = [r["not_convex"]["p"] for r in res["per_R"]]
    assert all(abs(c - 80 / 140) < 0.03 for c in conv)  # angles uniform in 120-260°: 80/140 above 180°
    assert all(abs(r["mean_n"] - 7.0) < 4 * r["mean_n_err"] for r in res["per_R"])


def test_unmeasured_arches_and_the_last_tap_are_left_out():
    t = synthetic(n=100)
    t.loc[:9, "arch_n"] = np.nan
    t["tap_broke"] = t["tap_broke"].astype(object)
    t.loc[99, "tap_broke"] = np.nan
    assert A.analyse(t, older_runs=2)["avalanches"] == 89


def test_a_ledger_without_arch_columns_is_refused_by_name(capsys):
    assert A.main([str(REPO / "data" / "fast")]) == 1
    assert "harvested with its arches" in capsys.readouterr().err


def test_a_count_of_none_or_all_gets_its_68_percent_bound_not_a_zero_error():
    from postproc.base.binomial import cell
    from postproc.base.binomial import binomial
    none, all_, some = binomial(0, 11), binomial(11, 11), binomial(3, 12)
    assert none["err"] == 0 and none["upper68"] == pytest.approx(1 - 0.1587 ** (1 / 11)) and cell(none) == "< 0.154"
    assert all_["lower68"] == pytest.approx(0.1587 ** (1 / 11)) and cell(all_) == "> 0.846"
    assert "upper68" not in some and cell(some) == "0.250 ± 0.125"


def test_the_aspect_ratio_is_the_height_over_half_the_span_where_the_height_was_harvested():
    t = synthetic(n=400)
    rng = np.random.default_rng(5)
    t["arch_span"] = rng.uniform(1.5, 2.5, len(t))
    t["arch_height"] = 0.5 * t["arch_span"] * rng.normal(1.3, 0.1, len(t))  # aspect 1.3 ± 0.1 per arch
    t.loc[t.index[:50], "arch_height"] = np.nan  # harvested before arch_height
    for r in A.analyse(t, older_runs=0)["per_R"]:
        assert abs(r["aspect"] - 1.3) < 4 * r["aspect_err"] and 0 < r["aspect_err"] < 0.02
        assert r["aspect_n"] == int(((t.R == r["R"]) & t.arch_height.notna()).sum())


def test_the_trend_recovers_a_known_slope_and_is_not_fooled_by_a_trend_of_the_strata():
    rng = np.random.default_rng(11)
    n = 20000
    R = rng.choice([3.4, 4.4], n)
    x = rng.uniform(160, 240, n) + np.where(R > 4, 20.0, 0.0)  # larger R, larger angles
    base = np.where(R > 4, 0.15, 0.25)
    p = base - 0.002 * (x - x.mean())  # -0.02 per 10° within each R, inside (0, 1) everywhere
    assert 0 < p.min() and p.max() < 1
    y = rng.random(n) < p
    tr = A.trend(y, x, R)
    assert abs(tr["slope"] + 0.002) < 2 * tr["err"] and tr["z"] < -5, tr
    flat = rng.random(n) < base  # no dependence on the angle within R; pooled, larger angles fail less
    assert abs(A.trend(flat, x, R)["z"]) < 3 and A.trend(flat, x)["z"] < -5
    # without a trend, z is standard normal: about 5 % beyond 2
    zs = [A.trend(rng.random(400) < 0.2, rng.uniform(0, 1, 400))["z"] for _ in range(400)]
    assert 0.02 < np.mean(np.abs(zs) > 2) < 0.09 and abs(np.std(zs) - 1) < 0.12


def test_the_experiments_are_set_beside_ours_by_their_quotes():
    res = A.analyse(synthetic(), older_runs=0)
    text = A.markdown(res)
    assert "close to 1" in text and "PRE 82, 031306" in text and "the larger the maximum angle" in text
    # the synthetic tap fails less often at larger angles within each R
    assert res["trend_max_angle"]["z"] < -10 and res["trend_R"]["n"] == len(A.usable(synthetic()))
    assert res["aspect_all"]["aspect"] == pytest.approx(1.2 / 0.9)


def clustered_runs(rng, runs=8, per_run=60) -> pd.DataFrame:
    """Jams of several runs in which the tap's failure does not depend on the angle, but a failed tap
    leaves the same arch (the same angle) to the next jam, a null avalanche, which then fails again with
    P = 0.7, in the ledger's columns."""
    rows = []
    for run in range(runs):
        R = 3.4 if run % 2 else 4.4
        x, failed = rng.uniform(160, 240), False
        for i in range(per_run):
            size = 0 if failed else int(rng.integers(1, 100))
            if not failed:
                x = rng.uniform(160, 240)
            failed = rng.random() < (0.7 if failed else 0.12)
            rows.append({"R": R, "seed": run, "index": i + 1, "size": size, "start": 0.0, "end": 1.0, "null": size == 0,
                         "arch_n": 7, "arch_max_angle": x, "arch_convex": x <= 180, "arch_span": 1.8,
                         "tap_broke": not failed, "arch_height": 1.0})
    return pd.DataFrame(rows)[TABLE_COLUMNS]


def test_each_arch_enters_the_trend_once_by_its_first_tap():
    rng = np.random.default_rng(5)
    z_first, z_all = [], []
    for _ in range(300):
        t = A.usable(clustered_runs(rng))
        z_first.append(A.analyse(t, older_runs=0)["trend_max_angle"]["z"])
        z_all.append(A.trend(t["tap_failed"], t["arch_max_angle"], t["R"])["z"])
    beyond = lambda zs: np.mean(np.abs(zs) > 2)  # noqa: E731
    # every tap counted: a surviving arch's repeats claim a trend at 2σ in about a third of the data sets
    assert beyond(z_all) > 0.2 and beyond(z_first) < 0.09, (beyond(z_all), beyond(z_first))
    r = A.analyse(clustered_runs(np.random.default_rng(1), runs=40, per_run=200), older_runs=0)["per_R"][0]
    assert abs(r["first_failed"]["p"] - 0.12) < 3 * r["first_failed"]["err"]
    assert abs(r["repeat_failed"]["p"] - 0.7) < 3 * r["repeat_failed"]["err"]


def test_the_size_distribution_gives_each_rs_fractions_of_arches():
    res = A.analyse(synthetic(), older_runs=0)  # sizes uniform over 4-10 at both R
    rows = A.size_distribution(res["per_R"])
    assert rows[0] == "| disks in the arch | R = 3.40 | R = 3.90 |" and rows[-1].startswith("| arches | ")
    fractions = np.array([[float(c) for c in r.strip("|").split("|")[1:]] for r in rows[2:-1]])
    assert fractions.shape == (7, 2) and np.allclose(fractions.sum(axis=0), 1.0, atol=0.002)
    assert np.all(np.abs(fractions - 1 / 7) < 0.03)
