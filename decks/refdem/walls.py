"""Flat walls as segments, and the geometry of disk-segment contacts.

LIGGGHTS resolves a sphere against each mesh triangle and takes the closest point on the
triangle; for a disk at z = 0 against a vertical quad this is the closest point on the
segment.  Collinear panels act as one flat wall (LIGGGHTS deactivates the shared edges of
coplanar triangles), so scenes pass whole panels here, not the mesh's cut segments.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Contacts:
    """Contact geometry of one kind (pairs or disk-wall), one entry per touching contact.

    i, j      : disk indices (j = wall index for wall contacts)
    en        : (k, 2) unit normal pointing from j (or the wall point) to i
    r         : (k,) centre distance (to the wall point for walls)
    overlap   : (k,) δ_n = r_i + r_j - r  (r_i - r for walls)
    """

    i: np.ndarray
    j: np.ndarray
    en: np.ndarray
    r: np.ndarray
    overlap: np.ndarray


def pair_contacts(x, radius) -> Contacts:
    """All touching pairs i < j (brute force: the scenes have tens of disks). Touch: r < r_i + r_j."""
    n = len(radius)
    iu, ju = np.triu_indices(n, k=1)
    d = x[iu] - x[ju]
    rsq = np.einsum("ij,ij->i", d, d)
    radsum = radius[iu] + radius[ju]
    touch = rsq < radsum**2
    i, j, d, rsq, radsum = iu[touch], ju[touch], d[touch], rsq[touch], radsum[touch]
    r = np.sqrt(rsq)
    return Contacts(i=i, j=j, en=d / r[:, None], r=r, overlap=radsum - r)


def closest_points(x, segments):
    """(n, m, 2) closest point of each segment (m, 4: x0 y0 x1 y1) to each position."""
    seg = np.asarray(segments, dtype=float).reshape(-1, 4)
    a, b = seg[:, :2], seg[:, 2:]
    ab = b - a
    t = np.einsum("nmk,mk->nm", x[:, None, :] - a[None], ab) / np.einsum("mk,mk->m", ab, ab)
    t = np.clip(t, 0.0, 1.0)
    return a[None] + t[..., None] * ab[None]


def wall_contacts(x, radius, segments) -> Contacts:
    """Disk-segment contacts; touch: distance <= radius (as LIGGGHTS' mesh walls)."""
    if len(segments) == 0:
        empty = np.zeros(0, dtype=int)
        return Contacts(empty, empty, np.zeros((0, 2)), np.zeros(0), np.zeros(0))
    cp = closest_points(x, segments)
    d = x[:, None, :] - cp
    dist = np.linalg.norm(d, axis=-1)
    i, j = np.nonzero(dist <= radius[:, None])
    r = dist[i, j]
    return Contacts(i=i, j=j, en=d[i, j] / r[:, None], r=r, overlap=radius[i] - r)
