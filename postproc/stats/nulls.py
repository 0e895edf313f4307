"""The null probability of one data set at one R, and its error: the one rule of every page.

A null avalanche (s = 0) is one whose tap found the opening blocked again.  Its probability p = k/n is
given with the larger of two errors: the binomial one (postproc.base.binomial, avalanches taken as
independent) and a block bootstrap's (postproc.base.bootstrap: blocks of BLOCK consecutive avalanches of a
run resampled, N_BOOT times from a generator seeded SEED), since nulls come in clusters within a run
and then the binomial error is too small.

- `null_probability(k, n, err_block)`: the rule, given the block-bootstrap error;
- `block_null_error(sub)`: that error of one data set at one R;
- `null_probability_at(sub)`: both, from the avalanches of one data set at one R;
- `null_cell(nl)`: a table cell of a null probability.
"""

from __future__ import annotations

import numpy as np

from postproc.base.binomial import binomial, binomial_error, cell
from postproc.base.bootstrap import block_sizes, resampled_sums

BLOCK = 10     # avalanches per block
N_BOOT = 4000  # resamples
SEED = 1       # of each data set's own generator: a data set's error is the same whichever page asks


def null_probability(k: int, n: int, err_block: float) -> dict:
    """k nulls in n avalanches, with the larger of the binomial and the block-bootstrap errors."""
    p = k / n
    binomial = binomial_error(p, n)
    return {"p": p, "err": max(binomial, err_block), "err_binomial": binomial, "err_block_bootstrap": err_block,
            "nulls": k, "n": n}


def boot_null(blocks, rng, n_boot: int) -> np.ndarray:
    """The null probability of each of n_boot resamples of `blocks` (arrays of sizes; nulls come in
    clusters, and the blocks keep them)."""
    nulls = np.array([(b == 0).sum() for b in blocks], dtype=float)
    sizes = np.array([len(b) for b in blocks], dtype=float)
    k, n = resampled_sums(rng, n_boot, nulls, sizes)
    return k / n


def null_error_of_blocks(blocks, n_boot: int = N_BOOT, seed: int = SEED) -> float:
    """The block-bootstrap error of the null probability of one data set's blocks (arrays of sizes),
    from a generator of its own."""
    return float(np.std(boot_null(blocks, np.random.default_rng(seed), n_boot), ddof=1))


def block_null_error(sub, block: int = BLOCK, n_boot: int = N_BOOT, seed: int = SEED) -> float:
    """The block-bootstrap error of the null probability of one data set's avalanches at one R."""
    return null_error_of_blocks(block_sizes(sub, block), n_boot, seed)


def null_probability_at(sub, block: int = BLOCK, n_boot: int = N_BOOT, seed: int = SEED) -> dict:
    """`null_probability` of one data set's avalanches at one R (columns seed, index, size)."""
    s = sub["size"].to_numpy()
    return null_probability(int((s == 0).sum()), len(s), block_null_error(sub, block, n_boot, seed))


def null_cell(nl: dict) -> str:
    """A null probability (null_probability's dict) with its error, or its 68 % bound when none or all of
    the avalanches are null."""
    if nl["nulls"] in (0, nl["n"]):
        return cell(binomial(nl["nulls"], nl["n"]))
    return f"{nl['p']:.3f} ± {nl['err']:.3f}"
