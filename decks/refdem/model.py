"""The force function: disk-disk and disk-wall contacts plus gravity, with contact history."""

from __future__ import annotations

import numpy as np

from .contact import ContactParams, hooke_history
from .state import State
from .walls import pair_contacts, wall_contacts


class ForceModel:
    """Callable state -> (force (n, 2), torque (n,)); keeps the tangential springs between calls.

    A spring (and, for the hysteresis law, the largest overlap) starts at zero when a contact forms and
    is forgotten when it ends, as in LIGGGHTS.
    `update_history=False` is LIGGGHTS' setup call (forces without advancing the springs)."""

    def __init__(self, params: ContactParams, wall_type: int, dt: float, segments=(), gravity=(0.0, 0.0)):
        self.params, self.wall_type, self.dt = params, wall_type, dt
        self.segments = np.asarray(segments, dtype=float).reshape(-1, 4)
        self.gravity = np.asarray(gravity, dtype=float)
        self.pair_shear: dict = {}
        self.wall_shear: dict = {}
        self.pair_dmax: dict = {}
        self.wall_dmax: dict = {}

    def __call__(self, s: State, update_history: bool = True):
        f = s.mass[:, None] * self.gravity[None, :]
        f = np.array(f, dtype=float)
        torque = np.zeros(s.n)

        pc = pair_contacts(s.x, s.radius)
        if len(pc.i):
            i, j = pc.i, pc.j
            old = np.array([self.pair_shear.get((a, b), (0.0, 0.0)) for a, b in zip(i, j)]).reshape(-1, 2)
            ci, cj = s.radius[i] - 0.5 * pc.overlap, s.radius[j] - 0.5 * pc.overlap
            meff = s.mass[i] * s.mass[j] / (s.mass[i] + s.mass[j])
            reff = s.radius[i] * s.radius[j] / (s.radius[i] + s.radius[j])
            dmax = np.array([self.pair_dmax.get((a, b), 0.0) for a, b in zip(i, j)])
            res = hooke_history(pc.en, pc.overlap, s.v[i] - s.v[j], ci * s.omega[i] + cj * s.omega[j], meff,
                                s.types[i], s.types[j], old, self.params, self.dt, update_history, reff, dmax)
            np.add.at(f, i, res.force)
            np.add.at(f, j, -res.force)
            np.add.at(torque, i, -ci * res.tor)
            np.add.at(torque, j, -cj * res.tor)
            self.pair_shear = {(a, b): sh for a, b, sh in zip(i, j, res.shear)}
            self.pair_dmax = {} if res.dmax is None else {(a, b): dm for a, b, dm in zip(i, j, res.dmax)}
        else:
            self.pair_shear, self.pair_dmax = {}, {}

        wc = wall_contacts(s.x, s.radius, self.segments)
        if len(wc.i):
            i, w = wc.i, wc.j
            old = np.array([self.wall_shear.get((a, b), (0.0, 0.0)) for a, b in zip(i, w)]).reshape(-1, 2)
            ci = s.radius[i] - 0.5 * wc.overlap
            dmax = np.array([self.wall_dmax.get((a, b), 0.0) for a, b in zip(i, w)])
            res = hooke_history(wc.en, wc.overlap, s.v[i], ci * s.omega[i], s.mass[i], s.types[i],
                                np.full(len(i), self.wall_type), old, self.params, self.dt, update_history,
                                s.radius[i], dmax)
            np.add.at(f, i, res.force)
            np.add.at(torque, i, -ci * res.tor)
            self.wall_shear = {(a, b): sh for a, b, sh in zip(i, w, res.shear)}
            self.wall_dmax = {} if res.dmax is None else {(a, b): dm for a, b, dm in zip(i, w, res.dmax)}
        else:
            self.wall_shear, self.wall_dmax = {}, {}
        return f, torque
