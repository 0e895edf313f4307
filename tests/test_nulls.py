"""The null probability's one error (postproc.stats.nulls), on runs of known make-up."""
import math

import numpy as np
import pandas as pd

from postproc.stats import nulls as N
from postproc.base.binomial import binomial_error
from postproc.stats.summary import markdown
from postproc.stats.statistics import per_R


def runs(p, n_runs, per_run, cluster, R=3.4, seed=0):
    """Runs whose nulls come in streaks of `cluster` (1: independent), a fraction p of the avalanches."""
    rng = np.random.default_rng(seed)
    rows = []
    for k in range(n_runs):
        null = np.repeat(rng.random(-(-per_run // cluster)) < p, cluster)[:per_run]
        sizes = np.where(null, 0, rng.geometric(1 / 40, per_run))
        rows += [(R, 500 + k, i + 1, int(s)) for i, s in enumerate(sizes)]
    return pd.DataFrame(rows, columns=["R", "seed", "index", "size"])


def test_the_rule_is_the_larger_of_the_binomial_and_the_block_bootstrap_error():
    above, below = N.null_probability(90, 600, 0.02), N.null_probability(90, 600, 0.001)
    assert above["err"] == 0.02 and below["err"] == binomial_error(0.15, 600) == below["err_binomial"]
    assert (above["p"], above["nulls"], above["n"], above["err_block_bootstrap"]) == (0.15, 90, 600, 0.02)


def test_independent_nulls_keep_the_binomial_error_and_streaks_of_ten_widen_it_about_threefold():
    """Streaks of L nulls make the count's variance about L times the binomial one."""
    free = N.null_probability_at(runs(0.2, 8, 500, 1, seed=1))
    assert abs(free["err_block_bootstrap"] / free["err_binomial"] - 1) < 0.2
    assert free["err"] == max(free["err_binomial"], free["err_block_bootstrap"])
    streaks = N.null_probability_at(runs(0.2, 8, 500, 10, seed=2))
    assert 2.0 < streaks["err"] / streaks["err_binomial"] < 4.5 and streaks["err"] == streaks["err_block_bootstrap"]


def test_the_ledgers_summary_gives_the_null_error_the_pages_give():
    """statistics.per_R (the ledger's summary.md) and null_probability of the R's avalanches with their
    block-bootstrap error (the search's pages) give one number for one R."""
    table = pd.concat([runs(0.15, 3, 300, 8, R=3.4, seed=3), runs(0.05, 2, 200, 1, R=4.0, seed=4)], ignore_index=True)
    st = per_R(table)
    for r in st.itertuples():
        sub = table[np.isclose(table["R"], r.R)]
        k, n = int((sub["size"] == 0).sum()), len(sub)
        page = N.null_probability(k, n, N.block_null_error(sub))
        assert r.null_prob == page["p"] and r.null_prob_err == page["err"]
    clustered = st.iloc[0]
    assert clustered.null_prob_err > 1.5 * binomial_error(clustered.null_prob, clustered.n)
    summ = st.assign(core_hours=1.0, core_s_per_avalanche=2.0)
    assert f"| {st.iloc[0].null_prob:.3f} ± {clustered.null_prob_err:.3f} |" in markdown(summ)
    assert not math.isclose(clustered.null_prob_err, binomial_error(clustered.null_prob, clustered.n), rel_tol=0.2)
