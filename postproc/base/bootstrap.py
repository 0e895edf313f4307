"""The block bootstrap of avalanche tables: the units it resamples, and its draws.

Avalanches of one run are correlated (nulls cluster, a long flow follows a long flow), so a single
avalanche is never the unit: the units are whole runs, or blocks of consecutive avalanches of one run.

- `units(sub, block)`: the runs of a table (one seed each, avalanches in index order), whole, or cut into
  blocks of `block` consecutive avalanches; a run's last block holds what is left;
  `block_sizes(sub, block)`: the sizes (disks) of each block.
- `draw(rng, n_units, n_boot)`: the units of resamples drawn with replacement, as many as there are.
- `resampled_sums(rng, n_boot, *per_unit)`: each per-unit quantity summed over each of n_boot resamples,
  all from the same draws, so that what the quantities share is kept.

Every block bootstrap of postproc (compare, models, beverloo, variants) draws through `draw`, and the
callers' generators fix the draws: one seed, one set of replicates.
"""

from __future__ import annotations

import numpy as np
import pandas as pd


def units(sub: pd.DataFrame, block: int | None = None) -> list[pd.DataFrame]:
    """The runs of `sub` (a seed each, sorted by seed, avalanches in index order) when block is None,
    else each run cut into blocks of `block` consecutive avalanches."""
    runs = [run for _, run in sub.sort_values(["seed", "index"]).groupby("seed")]
    if block is None:
        return runs
    return [run.iloc[i:i + block] for run in runs for i in range(0, len(run), block)]


def block_sizes(sub: pd.DataFrame, block: int) -> list[np.ndarray]:
    """The avalanche sizes [disks] of each block of `units(sub, block)`."""
    return [b["size"].to_numpy() for b in units(sub, block)]


def draw(rng: np.random.Generator, n_units: int, n_boot: int | None = None) -> np.ndarray:
    """Indices of n_units units drawn with replacement: one resample, shape (n_units,), when n_boot is
    None, else n_boot of them, shape (n_boot, n_units)."""
    return rng.integers(0, n_units, size=n_units if n_boot is None else (n_boot, n_units))


def resampled_sums(rng: np.random.Generator, n_boot: int, *per_unit) -> tuple[np.ndarray, ...]:
    """Each of `per_unit` (arrays whose first axis is the unit, all of one length) summed over the
    units of each of n_boot resamples: shape (n_boot, ...) each, all from the same draws."""
    idx = draw(rng, len(per_unit[0]), n_boot)
    return tuple(np.asarray(q)[idx].sum(axis=1) for q in per_unit)
