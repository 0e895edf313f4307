"""The packing fraction near the opening in the jammed configurations (the arch's neighbourhood).

φ_orifice is the area fraction of the half disk of radius `radius_holes` · d_h centred on the
opening (x = 0, y ≥ 0, the floor at y = 0) that disks cover, counted on a square grid of GRID points
per radius.  On a triangular lattice of touching disks (π/(2√3) = 0.9069) it gives 0.908 ± 0.004 for
disks of 0.1 region radius, 0.9138 ± 0.0012 for 0.07; the silo's disks are 0.14 of it (R = 3.6), so
the grid's error is a few 1e-3, far below the spread between jams (±0.1).  Per run: the mean over its
dumped jams and the standard error of that mean.
"""

from __future__ import annotations

import functools
import math
import os

import numpy as np

from runfiles.parsers import iter_dump_frames

GRID = 100  # grid points per region radius


def region_points(radius: float, grid: int = GRID) -> np.ndarray:
    h = radius / grid
    xs = np.arange(-radius + h / 2, radius, h)
    ys = np.arange(h / 2, radius, h)
    X, Y = np.meshgrid(xs, ys)
    inside = X**2 + Y**2 <= radius**2
    return np.c_[X[inside], Y[inside]]


def covered_fraction(x, y, r, points: np.ndarray, radius: float) -> float:
    """Fraction of `points` inside at least one disk (centres x, y, radii r)."""
    near = x**2 + y**2 <= (radius + r) ** 2
    cx, cy, cr = x[near], y[near], r[near]
    if len(cx) == 0:
        return 0.0
    d2 = (points[:, None, 0] - cx[None]) ** 2 + (points[:, None, 1] - cy[None]) ** 2
    return float(np.mean((d2 <= cr[None] ** 2).any(axis=1)))


@functools.lru_cache(maxsize=4096)
def _dump_values(path: str, mtime_ns: int, size: int, radius: float) -> tuple:
    """φ_orifice of every frame of one dump file; cached on the file's identity (path, mtime, size), so
    that a campaign harvesting a run after each segment reads each finished segment's dump once."""
    pts = region_points(radius)
    return tuple(covered_fraction(f["x"], f["y"], f["radius"], pts, radius) for f in iter_dump_frames(path))


def orifice_packing(dumps, hole: float, radius_holes: float = 1.0) -> dict:
    """Mean, s.e. and count of φ_orifice over every frame of the jam dumps given."""
    radius = radius_holes * hole
    values = []
    for path in dumps:
        st = os.stat(path)
        values.extend(_dump_values(str(path), st.st_mtime_ns, st.st_size, radius))
    n = len(values)
    if n == 0:
        return {"mean": float("nan"), "sem": float("nan"), "jams": 0, "radius_holes": radius_holes}
    v = np.asarray(values)
    return {"mean": float(v.mean()), "sem": float(v.std(ddof=1) / math.sqrt(n)) if n > 1 else float("nan"),
            "jams": n, "radius_holes": radius_holes}
