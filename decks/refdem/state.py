"""State of a 2-D disk system (cgs)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

# Moment of inertia factor I = INERTIA_2D m r^2 that LIGGGHTS 3.8 `fix nve/sphere` uses when
# `dimension 2` (a disk); measured in LIGGGHTS by the rolling scene (tests/test_refdem.py).
INERTIA_2D = 0.5


@dataclass(frozen=True)
class State:
    x: np.ndarray       # (n, 2) positions [cm]
    v: np.ndarray       # (n, 2) velocities [cm/s]
    omega: np.ndarray   # (n,) spin about z [1/s]
    radius: np.ndarray  # (n,) [cm]
    mass: np.ndarray    # (n,) [g]
    types: np.ndarray   # (n,) atom types (1-based, as in the decks)

    @property
    def n(self) -> int:
        return len(self.radius)

    @property
    def inertia(self) -> np.ndarray:
        return INERTIA_2D * self.mass * self.radius**2

    def evolve(self, **changes) -> "State":
        return replace(self, **changes)


def make_state(x, v, omega, diameter, density, types) -> State:
    x = np.asarray(x, dtype=float).reshape(-1, 2)
    diameter = np.asarray(diameter, dtype=float)
    return State(
        x=x,
        v=np.asarray(v, dtype=float).reshape(-1, 2),
        omega=np.asarray(omega, dtype=float).reshape(-1),
        radius=diameter / 2.0,
        mass=density * np.pi * diameter**2 / 4.0,
        types=np.asarray(types, dtype=int).reshape(-1),
    )
