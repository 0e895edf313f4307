"""The fast-against-paper comparison on synthetic data of known truth."""

import numpy as np
import pandas as pd
import pytest

from postproc.stats.compare import compare, null_clustering


def table(mean, n_runs, per_run, R=3.6, null=0.1, seed=0):
    """Runs of geometric sizes (mean `mean` over non-null), a fraction `null` of them zero."""
    rng = np.random.default_rng(seed)
    rows = []
    for run in range(n_runs):
        s = rng.geometric(1.0 / mean, per_run)
        s[rng.random(per_run) < null] = 0
        rows += [(R, 1000 + run, k + 1, int(v), 0.0, 0.0, v == 0) for k, v in enumerate(s)]
    return pd.DataFrame(rows, columns=["R", "seed", "index", "size", "start", "end", "null"])


def test_the_power_is_stated_with_the_counts():
    res = compare(table(50, 4, 250, seed=1), table(50, 3, 100, seed=2), 3.6)
    assert (res["n_a"], res["n_b"], res["runs_a"], res["runs_b"]) == (1000, 300, 4, 3)
    # ⟨s⟩/√n of each: about 3.2 % and 5.8 %, so 80 % power only for changes of ~18 %
    assert 0.12 < res["detectable_ratio_change_80pct"] < 0.25


def test_samples_of_one_distribution_mostly_agree():
    """Three tests at 5 % each: a false 'differ' in roughly 10 % of replicas, not more."""
    verdicts = [compare(table(50, 2, 150, seed=2 * k), table(50, 2, 75, seed=2 * k + 1), 3.6, n_boot=500)["agree"]
                for k in range(30)]
    assert sum(verdicts) >= 24


def test_a_thirty_percent_larger_mean_is_found():
    res = compare(table(65, 4, 250, seed=3), table(50, 3, 100, seed=4), 3.6)
    assert not res["agree"] and res["ratio"] > 1.15 and res["permutation_mean_p"] < 0.05


def test_a_different_null_probability_is_found_by_fishers_test():
    res = compare(table(50, 4, 250, null=0.3, seed=5), table(50, 4, 250, null=0.1, seed=6), 3.6)
    assert res["null_fisher_p"] < 1e-6


def test_no_nulls_of_a_few_against_a_few_percent_is_no_difference_but_none_of_many_is():
    """0 of 25 against 4 % of 1000: about one null was expected, and Fisher's test does not reject, so the
    difference is within 2σ; 0 of 1000 against the same 4 % is far outside."""
    few, many = table(50, 1, 25, null=0.0, seed=7), table(50, 4, 250, null=0.04, seed=8)
    res = compare(few, many, 3.6, n_boot=500)
    assert res["null_a"]["nulls"] == 0 and res["null_b"]["nulls"] > 20
    assert res["null_fisher_p"] > 0.05 and abs(res["null_diff_sigmas"]) < 2
    res = compare(table(50, 4, 250, null=0.0, seed=9), many, 3.6, n_boot=500)
    assert res["null_fisher_p"] < 1e-6 and res["null_diff_sigmas"] < -4


def test_the_block_bootstrap_sees_correlated_avalanches():
    """Runs whose means differ (as correlated avalanches make them) have a larger ratio error than
    independent avalanches would: the block bootstrap reports it, and the larger error is used."""
    a = pd.concat([table(m, 1, 200, seed=10 + i).assign(seed=i) for i, m in enumerate((30, 70, 30, 70))])
    res = compare(a, table(50, 4, 200, seed=20), 3.6, block=50)
    assert res["ratio_err_block_bootstrap"] > 1.3 * res["ratio_err_iid"]
    assert res["ratio_err"] == pytest.approx(res["ratio_err_block_bootstrap"])


def test_clustered_nulls_widen_the_null_probabilitys_error():
    """Nulls in runs of ten (as taps that fail in a row): the block bootstrap sees the clusters and its
    error, larger than the binomial one, is the one reported."""
    t = table(50, 4, 250, null=0.0, seed=7)
    t.loc[t["index"].between(1, 30) | t["index"].between(101, 120), "size"] = 0
    t["null"] = t["size"] == 0
    res = compare(t, table(50, 4, 250, null=0.2, seed=8), 3.6)
    na = res["null_a"]
    assert na["p"] == pytest.approx(0.2) and na["err_block_bootstrap"] > 1.5 * na["err_binomial"]
    assert na["err"] == na["err_block_bootstrap"] and abs(res["null_diff_sigmas"]) < 2


def markov_nulls(n_runs, per_run, after_null, after_other, seed):
    """Runs whose nulls follow a two-state Markov chain: P(null | null before) = after_null,
    P(null | non-null before) = after_other."""
    rng = np.random.default_rng(seed)
    rows = []
    for run in range(n_runs):
        null = False
        for k in range(per_run):
            null = rng.random() < (after_null if null else after_other)
            rows.append((3.4, 500 + run, k + 1, 0 if null else int(rng.geometric(0.05)), 0.0, 0.0, null))
    return pd.DataFrame(rows, columns=["R", "seed", "index", "size", "start", "end", "null"])


@pytest.mark.parametrize("after_null", [0.1, 0.6])
def test_null_clustering_recovers_the_chains_conditional_probability(after_null):
    c = null_clustering(markov_nulls(4, 500, after_null, 0.1, seed=3))
    assert c["firsts"] > 100 and len(c["longest"]) == 4
    assert abs(c["p"] - after_null) < 3 * c["err"] and c["err"] < 0.08


def test_null_clustering_sees_bursts_that_the_binomial_error_does_not():
    """Bursts of nulls whose persistence is their own (each burst goes on with probability 0.3 or 0.95 per
    avalanche, as an arch that a tap can or cannot break): the pairs within a burst share it, so the block
    bootstrap's error (blocks of twice the longest burst) must exceed the binomial one, which takes the
    pairs as independent; after a non-null the nulls are the bursts' starts."""
    rng = np.random.default_rng(13)
    rows = []
    for run in range(4):
        sizes = rng.geometric(0.05, 800)
        k = 0
        while k < 800:
            if rng.random() < 0.02:
                stay = rng.choice([0.3, 0.95])
                n = 1
                while rng.random() < stay and n < 40:
                    n += 1
                sizes[k:k + n] = 0
                k += n + 1
            else:
                k += 1
        rows += [(3.4, 900 + run, i + 1, int(s), 0.0, 0.0, s == 0) for i, s in enumerate(sizes)]
    c = null_clustering(pd.DataFrame(rows, columns=["R", "seed", "index", "size", "start", "end", "null"]))
    assert c["block"] >= 2 * 10 and c["err_block_bootstrap"] > 1.3 * c["err_binomial"]
    assert c["err"] == c["err_block_bootstrap"]
    assert c["p_other"] < 0.05 and c["diff"] > 4 * c["diff_err"]


def test_null_clustering_counts_pairs_within_runs_and_the_longest_streaks():
    sizes = {1: [0, 0, 0, 5, 0], 2: [0, 7, 0, 0]}  # pairs after a null: run 1 (0,0) (0,0) (0,5); run 2 (0,7) (0,0)
    rows = [(3.4, seed, k + 1, s, 0.0, 0.0, s == 0) for seed, ss in sizes.items() for k, s in enumerate(ss)]
    c = null_clustering(pd.DataFrame(rows, columns=["R", "seed", "index", "size", "start", "end", "null"]))
    assert (c["firsts"], c["repeats"], c["longest"]) == (5, 3, [3, 2])  # the run-1 tail and run-2 head do not pair
    assert (c["others"], c["others_then_null"]) == (2, 2)  # (5, 0) in run 1, (7, 0) in run 2
    assert c["p"] == pytest.approx(0.6) and c["p_other"] == pytest.approx(1.0)
