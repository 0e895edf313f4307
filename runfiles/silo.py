"""The silo's walls in the coordinates of a run's files (cm; y up, the bottom at y = 0, the opening
centred on x = 0): what decks builds the mesh from and what an analysis of the dumps measures against."""

from __future__ import annotations


def silo_panels(width: float, hole: float, wall_height: float):
    """The silo's four flat panels (x0, y0, x1, y1) [cm]: the bottom on either side of the central
    opening of width d_h (its inner ends are the opening's edges), and the two side walls."""
    half, h = 0.5 * width, 0.5 * hole
    return [(-half, 0.0, -h, 0.0), (h, 0.0, half, 0.0), (-half, 0.0, -half, wall_height), (half, 0.0, half, wall_height)]
