"""The one block bootstrap of postproc (postproc.base.bootstrap), on tables of known make-up."""

import numpy as np
import pandas as pd

from postproc.base import bootstrap as B
from postproc.stats import models as M


def runs_table(lengths, R=3.6, seed0=100, shuffle=1):
    """Runs of the given lengths; the size of avalanche i of run k is 1000 k + i, so every row says where it came from."""
    rows = [(R, seed0 + k, i, 1000 * k + i) for k, n in enumerate(lengths) for i in range(1, n + 1)]
    t = pd.DataFrame(rows, columns=["R", "seed", "index", "size"])
    return t.sample(frac=1.0, random_state=shuffle).reset_index(drop=True)  # the order on file is not the order of a run


def test_blocks_are_consecutive_avalanches_of_one_run_and_a_runs_last_block_holds_the_rest():
    t = runs_table([25, 12, 21])
    blocks = B.units(t, 10)
    assert [len(b) for b in blocks] == [10, 10, 5, 10, 2, 10, 10, 1]
    assert [b["seed"].unique().tolist() for b in blocks] == [[100]] * 3 + [[101]] * 2 + [[102]] * 3
    assert [b["index"].tolist() for b in blocks[:3]] == [list(range(1, 11)), list(range(11, 21)), list(range(21, 26))]
    whole = B.units(t)
    assert [(r["seed"].iloc[0], r["index"].tolist()) for r in whole] == [(100, list(range(1, 26))), (101, list(range(1, 13))),
                                                                    (102, list(range(1, 22)))]


def test_draws_are_units_with_replacement_each_equally_likely():
    rng = np.random.default_rng(4)
    one, many = B.draw(rng, 7), B.draw(rng, 7, 20000)
    assert one.shape == (7,) and many.shape == (20000, 7)
    counts = np.bincount(many.ravel(), minlength=7) / many.size
    assert counts.min() >= 0 and np.allclose(counts, 1 / 7, atol=0.005)


def test_the_sums_share_one_draw_and_give_the_standard_error_of_a_mean():
    rng = np.random.default_rng(5)
    x = rng.normal(10.0, 2.0, 400)  # 400 independent units: the resampled mean's spread is sd/√n
    y = rng.normal(0.0, 1.0, 400)
    sx, sy, sxy, ones = B.resampled_sums(np.random.default_rng(6), 4000, x, y, x + y, np.ones(400))
    assert sx.shape == (4000,) and np.array_equal(ones, np.full(4000, 400.0))  # as many units as there are
    assert np.allclose(sx + sy, sxy)  # the quantities were summed over the same units
    se = np.std(sx / 400, ddof=1)
    assert abs(se / (np.std(x) / np.sqrt(400)) - 1) < 0.05
    rows, = B.resampled_sums(np.random.default_rng(6), 4000, np.c_[x, y])  # a unit's quantities as one row
    assert np.allclose(rows[:, 0], sx)  # the same draws (the order of the additions may differ)


def test_the_models_resample_whole_runs_only_where_an_R_has_enough_of_them():
    many, few = runs_table([30] * M.MIN_RUNS, R=3.4), runs_table([60, 40], R=3.8)
    rep = M.block_resample(pd.concat([many, few], ignore_index=True), np.random.default_rng(1))
    at34, at38 = rep[rep["R"] == 3.4], rep[rep["R"] == 3.8]
    assert len(at34) == 30 * M.MIN_RUNS
    # a whole run: its 30 avalanches 1..30 in order, each run drawn some whole number of times
    assert all(at34.iloc[i:i + 30]["index"].tolist() == list(range(1, 31)) for i in range(0, len(at34), 30))
    # at 3.8, with two runs, blocks of M.BLOCK (25): runs 60 and 40 long give blocks that start at 1, 26, 51
    # and 1, 26 and end at 25, 50, 60 and 25, 40; a stretch of consecutive rows is one or more whole blocks
    idx, seed = at38["index"].to_numpy(), at38["seed"].to_numpy()
    cut = np.flatnonzero((np.diff(idx) != 1) | (np.diff(seed) != 0)) + 1
    ends = {100: (60, {1, 26, 51}, {25, 50, 60}), 101: (40, {1, 26}, {25, 40})}
    for a, b in zip(np.r_[0, cut], np.r_[cut, len(idx)]):
        _, first, last = ends[seed[a]]
        assert idx[a] in first and idx[b - 1] in last
    assert len(np.r_[0, cut]) >= 2  # more than one stretch: resampled, not the runs as they were
