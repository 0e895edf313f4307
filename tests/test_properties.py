"""Property tests: fast paths against brute force, round trips."""

import numpy as np
from hypothesis import given, settings, strategies as st

from decks.run import pair_overlaps
from postproc.stats.statistics import cumulative


@settings(max_examples=60, deadline=None)
@given(n=st.integers(2, 80), seed=st.integers(0, 10_000), spread=st.floats(0.5, 6.0))
def test_cell_list_overlaps_equal_all_pairs(n, seed, spread):
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-spread, spread, (n, 2))
    r = rng.uniform(0.2, 0.3, n)
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    ov = (r[:, None] + r[None] - d)[np.triu_indices(n, 1)]
    assert np.allclose(np.sort(pair_overlaps(xy, r)), np.sort(ov[ov > 0]))


@settings(deadline=None)  # a stall of the loaded machine is not a failure
@given(st.lists(st.integers(0, 300), min_size=1, max_size=200))
def test_cumulative_is_the_survival_function_of_the_non_null_sizes(sizes):
    s, w = cumulative(sizes)
    nz = np.array([x for x in sizes if x > 0])
    if len(nz) == 0:
        assert len(s) == 0
        return
    assert w[0] == 1.0 and (np.diff(w) < 0).all()
    for value, frac in zip(s, w):
        assert np.isclose(frac, np.mean(nz >= value), rtol=1e-12, atol=0)
