"""Avalanche tables of known flow rate, for the tests of postproc.stats.beverloo and of the results page."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from postproc.stats import beverloo as B
from runfiles.avalanches import COLUMNS

REPO = Path(__file__).resolve().parent.parent
PHYSICS = json.loads((REPO / "data" / "fast14" / "dataset.json").read_text(encoding="utf-8"))["physics"]
PROTO = B.Protocol.from_physics(PHYSICS, 3.6)

C_TRUE, K_TRUE = 60.0, 1.8
R_VALUES = (3.4, 3.6, 3.8, 4.0, 4.2, 4.4)


def synthetic(R_values=R_VALUES, seeds=(11, 12), n=200, C=C_TRUE, k=K_TRUE, null_p=0.05, settle=0.0, rng_seed=5,
              proto=PROTO) -> pd.DataFrame:
    """An avalanche table of known truth: at R the disks leave as a Poisson process of rate C (R − k)^{3/2}
    while the silo flows, so an avalanche of s disks flows for a Gamma(s, 1/W) time; before it comes the tap,
    after it the quiet time c t0 in whole checks (and `settle` more), as the deck runs them."""
    rng = np.random.default_rng(rng_seed)
    rows = []
    for R in R_values:
        W = C * (R - k) ** 1.5
        mean_s = 10.0 * math.exp(1.5 * (R - 3.4))
        for seed in seeds:
            t = 1.0
            for i in range(1, n + 1):
                s = 0 if rng.random() < null_p else int(rng.geometric(1.0 / mean_s))
                flow = rng.gamma(s, 1.0 / W) if s else 0.0
                dur = proto.tap_time + flow + proto.quiet_window + settle
                rows.append((R, seed, i, s, t, t + dur, s == 0))
                t += dur
    return pd.DataFrame(rows, columns=COLUMNS)
