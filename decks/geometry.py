"""Generated geometry: the silo's wall panels and the initial packing.

Walls are 2-D segments in the x-y plane (y up, the bottom at y = 0), extruded
over z in ±0.8 d_ave ([-0.4, 0.4] cm) into two triangles per segment for `fix mesh/surface`.
Long panels are cut into segments of `RunParams.mesh_segment`: LIGGGHTS' mesh
neighbour binning aborts when a triangle is long compared with the box's
thickness in z.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from runfiles.silo import silo_panels

from .params import RunParams

WALL_Z_HALF_D = 0.8  # half-thickness of the wall triangles in z, in d_ave (0.4 cm for the paper's disks); disks sit at z = 0


@dataclass(frozen=True)
class Packing:
    """The initial state: disks on a regular grid with random velocities (cgs)."""

    ids: np.ndarray
    types: np.ndarray
    diameters: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray


def segments_to_triangles(segments, d_ave: float):
    """[(x0, y0, x1, y1), ...] -> list of triangles ((x, y, z) * 3), two per segment, z in ±WALL_Z_HALF_D d_ave."""
    z_half = WALL_Z_HALF_D * d_ave
    tris = []
    for x0, y0, x1, y1 in segments:
        a, b = (x0, y0, -z_half), (x1, y1, -z_half)
        c, d = (x1, y1, z_half), (x0, y0, z_half)
        tris.append((a, b, c))
        tris.append((a, c, d))
    return tris


def split_panel(x0, y0, x1, y1, max_len):
    n = max(1, int(math.ceil(math.hypot(x1 - x0, y1 - y0) / max_len - 1e-9)))
    return [
        (x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n, x0 + (x1 - x0) * (k + 1) / n, y0 + (y1 - y0) * (k + 1) / n)
        for k in range(n)
    ]


def silo_segments(p: RunParams):
    """The silo's panels cut into mesh segments."""
    return [s for panel in silo_panels(p.width, p.hole, p.wall_height) for s in split_panel(*panel, p.mesh_segment)]


def wall_overlaps(xy: np.ndarray, radius: np.ndarray, panels) -> np.ndarray:
    """Per disk, its largest overlap r - distance with any of the segments `panels` (negative: no contact).

    The distance is to the nearest point of each segment, so a disk resting on an end of a panel
    (an edge of the opening) overlaps the edge, not the panel's infinite line."""
    worst = np.full(len(xy), -np.inf)
    for x0, y0, x1, y1 in panels:
        a = np.array([x0, y0])
        ab = np.array([x1 - x0, y1 - y0])
        t = np.clip(((xy - a) @ ab) / (ab @ ab), 0.0, 1.0)
        d = np.linalg.norm(xy - (a + t[:, None] * ab), axis=1)
        worst = np.maximum(worst, radius - d)
    return worst


def lid_segments(p: RunParams):
    """The panel that closes the opening until the packing has relaxed."""
    return split_panel(-0.5 * p.hole, 0.0, 0.5 * p.hole, 0.0, p.mesh_segment)


def count_plane_segments(p: RunParams):
    """A horizontal plane below the opening: crossing it downwards is an exit."""
    return split_panel(-0.5 * p.width, p.y_count, 0.5 * p.width, p.y_count, p.mesh_segment)


WALL_BLOCK_D = 2.0   # thickness of LAMMPS' side-wall blocks, in d_max: more than any overlap a guard allows
WALL_PLATE_D = 1e-3  # thickness of the bottom and lid plates, in d_ave: as thin as LIGGGHTS' panels, nearly


def wall_blocks(p: RunParams) -> dict[str, tuple[float, float, float, float]]:
    """The silo as LAMMPS region blocks (xlo, xhi, ylo, yhi) [cm] whose outer faces are the panels: the
    bottom on either side of the opening (its inner corners are the opening's edges), the side walls, and
    the lid over the opening.

    The bottom and the lid are plates WALL_PLATE_D d_ave thin, so the opening has no side faces: a disk
    passing an edge touches its corner, as it touches the end of LIGGGHTS' panel, except while its
    centre is within the plate's thickness of y = 0 (there its overlap differs from the corner's by at
    most thickness²/(2 r), 2e-7 d_ave).  A disk on a plate has its centre above it (its overlap is below
    its radius), as on LIGGGHTS' panel.  The side walls are thick blocks from the plates' underside up:
    their faces meet the plates inside the walls, and no disk reaches their lower ends."""
    t, plate = WALL_BLOCK_D * p.d_max, WALL_PLATE_D * p.d_ave
    half, h = 0.5 * p.width, 0.5 * p.hole
    return {"bottom_left": (-half - t, -h, -plate, 0.0), "bottom_right": (h, half + t, -plate, 0.0),
            "side_left": (-half - t, -half, -plate, p.wall_height), "side_right": (half, half + t, -plate, p.wall_height),
            "lid": (-h, h, -plate, 0.0)}


def sample_diameters(p: RunParams, rng, n: int) -> np.ndarray:
    """n diameters d = d_ave + x Δd, x uniform in [-1, 1] (the paper's polydispersity) [cm]."""
    return p.d_ave + p.delta_d * rng.uniform(-1.0, 1.0, n)


def size_class(p: RunParams, diameters) -> np.ndarray:
    """The atom type (1 .. n_classes) of each diameter: its bin among p.class_edges."""
    return np.clip(np.searchsorted(p.class_edges, diameters, side="right"), 1, p.n_classes).astype(int)


def initial_packing(p: RunParams) -> Packing:
    """N disks d_i = d_ave + x Δd (x ~ U[-1, 1]) on a grid, velocities ~ N(0, initial_speed)."""
    rng = np.random.default_rng(p.seed)
    n = p.n
    diam = sample_diameters(p, rng, n)
    types = size_class(p, diam)
    ncols = p.grid["ncols"]
    spacing = p.grid["spacing"]
    col = np.arange(n) % ncols
    row = np.arange(n) // ncols
    cell = p.width / ncols
    x = -0.5 * p.width + (col + 0.5) * cell
    y = 0.5 * p.d_max + 0.5 * spacing + row * spacing
    vx = rng.normal(0.0, p.grid["initial_speed"], n)
    vy = rng.normal(0.0, p.grid["initial_speed"], n)
    return Packing(ids=np.arange(1, n + 1), types=types, diameters=diam, x=x, y=y, vx=vx, vy=vy)
