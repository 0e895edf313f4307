"""The one binomial of postproc: the error every page gives a count's probability."""
import math

import numpy as np
import pandas as pd

from postproc.base.binomial import binomial, binomial_error


def test_the_binomial_error_is_sqrt_p_q_over_n_for_numbers_and_arrays():
    assert math.isclose(binomial_error(0.2, 400), 0.02)
    assert math.isnan(binomial_error(0.5, 0))
    got = binomial_error(np.array([0.2, 0.5, 0.0]), np.array([400, 100, 0]))
    assert np.allclose(got[:2], [0.02, 0.05]) and np.isnan(got[2])


def test_a_count_of_none_or_all_gives_the_68_percent_bound_instead_of_a_zero_error():
    none, some = binomial(0, 20), binomial(5, 20)
    assert none["err"] == 0.0 and math.isclose((1 - none["upper68"]) ** 20, 0.1587)
    assert some == {"p": 0.25, "err": binomial_error(0.25, 20), "k": 5, "n": 20}


def test_every_page_that_counts_nulls_gives_this_error():
    """postproc.stats.nulls (the null probability of the ledger's summary and of the search's pages) and
    paper.null_target (the paper's 1000 avalanches) give one binomial error for one count."""
    from postproc.base import paper
    from postproc.stats.nulls import null_probability, null_probability_at

    sizes = [0] * 30 + [5] * 170
    table = pd.DataFrame({"R": 3.4, "seed": np.repeat([1, 2], 100), "index": np.tile(np.arange(1, 101), 2), "size": sizes})
    assert null_probability_at(table)["err_binomial"] == binomial_error(0.15, 200)
    assert null_probability(30, 200, 0.0)["err_binomial"] == binomial_error(0.15, 200)
    assert paper.null_target(3.4)["err"] == binomial_error(0.20, paper.MIN_AVALANCHES)
