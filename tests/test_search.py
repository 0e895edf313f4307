"""postproc.stats.search on avalanche tables of known truth: a point's nulls, means and growth from its table
(point_of), their deviations from the paper (targets_of), and the κ scan over points whose growth and nulls
are set as functions of κ (kappa_scan, kappa_chi2)."""

import math

import numpy as np
import pandas as pd
import pytest

from postproc.base import paper
from postproc.stats import search as S
from settings.config import read_raw, resolve

RUNS, PER_RUN = 10, 100  # 1000 avalanches at each R, in 10 runs of 100
KN_PAPER = resolve(read_raw(), "paper")["contact"]["kn"]  # the paper preset's κ, as the results page scans against
GROWTH = paper.growth_target()["value"]  # ⟨s⟩(4.4)/⟨s⟩(3.4) on the paper's power law, about 19


def sizes_of_mean(mean: float, n: int, seed: int) -> np.ndarray:
    """n geometric sizes of the given mean, to one disk in their total: scaled, rounded, and the rounding's
    remainder taken from (or given to) the largest sizes one disk each."""
    s = np.random.default_rng(seed).geometric(1.0 / 40.0, n)
    s = np.maximum(1, np.round(s * mean / s.mean())).astype(int)
    short = int(round(mean * n)) - int(s.sum())
    s[np.argsort(s)[::-1][:abs(short)]] += np.sign(short)
    return s


def null_positions(k: int, clustered: bool = False) -> np.ndarray:
    """Where k nulls fall among RUNS × PER_RUN avalanches: spread evenly, or in clusters of 10 consecutive
    avalanches that start on multiples of 10 (k a multiple of 10)."""
    n = RUNS * PER_RUN
    if not clustered:
        return np.round(np.arange(k) * n / k).astype(int)
    starts = np.round(np.arange(k // 10) * n / (k // 10) / 10).astype(int) * 10
    return (starts[:, None] + np.arange(10)).ravel()


def at_R(R: float, mean: float, nulls: np.ndarray, seed0: int) -> pd.DataFrame:
    """RUNS runs of PER_RUN avalanches at R: nulls where given, the others of the given mean size."""
    n = RUNS * PER_RUN
    s = np.zeros(n, dtype=int)
    s[np.setdiff1d(np.arange(n), nulls)] = sizes_of_mean(mean, n - len(nulls), seed0)
    i = np.arange(n)
    return pd.DataFrame({"R": R, "seed": seed0 + i // PER_RUN, "index": 1 + i % PER_RUN, "size": s})


def table(growth: float, nulls_34: int, nulls_44: int, clustered: bool = False) -> pd.DataFrame:
    """R = 3.4 and 4.4 with the given counts of nulls, ⟨s⟩ = 40 at 3.4 and `growth` times that at 4.4."""
    return pd.concat([at_R(3.4, 40.0, null_positions(nulls_34, clustered), seed0=1),
                      at_R(4.4, 40.0 * growth, null_positions(nulls_44), seed0=101)], ignore_index=True)


RECORDS = [{"core_seconds": 1800.0}, {"core_seconds": 5400.0}]


def test_a_table_at_the_papers_nulls_and_growth_meets_them_and_one_off_them_misses_by_the_right_sign():
    raw = read_raw()
    cfg = resolve(raw, "fast14")
    p = S.point_of("exact", table(GROWTH, 200, 19), RECORDS, cfg)
    assert (p["n"], p["runs"], p["core_hours"], p["R"]) == (2000, 2, 2.0, [3.4, 4.4])
    assert p["kn"] == cfg["contact"]["kn"]
    assert (p["nulls"][3.4]["nulls"], p["nulls"][3.4]["p"]) == (200, 0.2)
    assert (p["nulls"][4.4]["nulls"], p["nulls"][4.4]["p"]) == (19, 0.019)
    t = table(GROWTH, 200, 19)
    nonnull = t[(t["R"] == 3.4) & (t["size"] > 0)]["size"]
    assert p["means"][3.4][0] == pytest.approx(nonnull.mean(), rel=1e-12)
    assert p["growth"]["value"] == pytest.approx(GROWTH, rel=1e-5)  # the truth, to one disk in the totals
    tg = S.targets_of(p)
    assert tg["null_3.4"]["z"] == 0.0 and tg["null_4.4"]["z"] == 0.0 and abs(tg["growth"]["z"]) < 1e-3
    assert tg["null_3.4"]["count"] == "200 of 1000"
    assert S.misses(p) == {}

    off = S.targets_of(S.point_of("off", table(GROWTH / 2, 400, 5), RECORDS, cfg))
    assert off["null_3.4"]["value"] == 0.4 and off["null_3.4"]["z"] > 5  # twice the paper's nulls: above
    assert off["null_4.4"]["value"] == 0.005 and off["null_4.4"]["z"] < -2  # a quarter of them: below
    err = math.hypot(off["growth"]["err"] / off["growth"]["value"], paper.growth_target()["err_ln"])
    assert off["growth"]["value"] == pytest.approx(GROWTH / 2, rel=1e-5)
    assert off["growth"]["z"] == pytest.approx(-math.log(2.0) / err, rel=1e-4)  # half the growth, in σ of ln


def test_clustered_nulls_get_the_block_bootstraps_error_and_spread_ones_the_binomial():
    """200 nulls of 1000 at R = 3.4 either way: spread evenly their error is the binomial one; in 20 clusters
    of 10, which the bootstrap's blocks of 10 keep whole, the count varies as 20 blocks of 100 do: √10 times
    the binomial error, and a null follows a null 9 times in 10."""
    cfg = resolve(read_raw(), "fast14")
    spread = S.point_of("spread", table(GROWTH, 200, 19), RECORDS, cfg)
    lumped = S.point_of("lumped", table(GROWTH, 200, 19, clustered=True), RECORDS, cfg)
    a, b = spread["nulls"][3.4], lumped["nulls"][3.4]
    assert a["p"] == b["p"] == 0.2 and a["err_binomial"] == b["err_binomial"] == pytest.approx(math.sqrt(0.16 / 1000))
    assert a["err"] == a["err_binomial"]
    assert b["err"] / b["err_binomial"] == pytest.approx(math.sqrt(10.0), rel=0.05)
    assert S.clustered_null_deviation(spread)[0] == 1.0
    factor, z = S.clustered_null_deviation(lumped)
    assert factor == pytest.approx(math.sqrt(10.0), rel=0.05) and z == 0.0
    assert spread["clustering"]["repeats"] == 0  # every fifth avalanche: never two in a row
    assert lumped["clustering"]["p"] == pytest.approx(0.9, abs=0.01) and lumped["clustering"]["p_other"] < 0.02


# κ-only presets of config.yaml, and their κ over the paper's
KAPPA = {"fast14_kn4e5": 0.1, "fast14_kn1e6": 0.25, "fast14_kn2e6": 0.5, "fast14": 1.0}
X_CROSS, SLOPE = 0.5, -0.6  # the growth is the paper's at half its κ, and falls as κ^-0.6


def kappa_points(nulls: dict[str, tuple[int, int]]) -> list[dict]:
    raw = read_raw()
    points = []
    for name, x in KAPPA.items():
        cfg = resolve(raw, name)
        assert cfg["contact"]["kn"] == pytest.approx(x * KN_PAPER)
        growth = GROWTH * (x / X_CROSS) ** SLOPE
        points.append(S.point_of(name, table(growth, *nulls[name]), RECORDS, cfg))
    return S.kappa_points(points[::-1], raw)


def test_the_kappa_scan_finds_the_factor_where_a_power_law_growth_crosses_the_papers():
    kp = kappa_points({name: (200, 19) for name in KAPPA})
    assert [p["name"] for p in kp] == list(KAPPA)  # ascending in κ
    k = S.kappa_scan(kp, KN_PAPER)
    assert k["names"] == list(KAPPA)
    assert k["x"] == pytest.approx(X_CROSS, rel=1e-5)
    assert k["slope"] == pytest.approx(SLOPE, abs=1e-5) and k["chi2_dof"] < 1e-6


def test_kappa_chi2_finds_the_point_at_the_papers_numbers_and_its_neighbours():
    """The nulls are the paper's at ×0.5 alone (where the growth crosses too); the others miss them by
    more the further they are: its χ² is about 0, the least, between ×0.25 and ×1."""
    nulls = {"fast14_kn4e5": (500, 80), "fast14_kn1e6": (300, 40), "fast14_kn2e6": (200, 19), "fast14": (100, 5)}
    c = S.kappa_chi2(kappa_points(nulls), KN_PAPER)
    assert [r["factor"] for r in c["points"]] == pytest.approx(list(KAPPA.values()))
    assert c["best"]["name"] == "fast14_kn2e6" and c["best"]["chi2"] < 0.01 and c["best"]["p"] > 0.99
    assert (c["below"], c["above"]) == pytest.approx((0.25, 1.0)) and c["dof"] == 3
    chi2 = {r["name"]: r["chi2"] for r in c["points"]}
    assert chi2["fast14_kn4e5"] > chi2["fast14_kn1e6"] > 9 and chi2["fast14"] > 9
