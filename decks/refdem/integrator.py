"""Velocity Verlet as LIGGGHTS `fix nve/sphere` (2-D: I = INERTIA_2D m r^2).

Each step: v += dt/2 f/m, x += dt v, ω += dt/2 τ/I; forces at the new positions with the
half-step velocities (the contact history is advanced there); v += dt/2 f/m, ω += dt/2 τ/I.
"""

from __future__ import annotations

from typing import Callable, Iterator


from .state import State


def run(state: State, forces: Callable, dt: float, nsteps: int, every: int = 1) -> Iterator[tuple[int, State]]:
    """Yield (step, state) at step 0 and every `every` steps up to nsteps."""
    f, tq = forces(state, update_history=False)
    yield 0, state
    dtf = 0.5 * dt
    x, v, w = state.x.copy(), state.v.copy(), state.omega.copy()
    inv_m = 1.0 / state.mass
    inv_i = 1.0 / state.inertia
    for step in range(1, nsteps + 1):
        v += dtf * f * inv_m[:, None]
        x += dt * v
        w += dtf * tq * inv_i
        s = state.evolve(x=x, v=v, omega=w)
        f, tq = forces(s)
        v += dtf * f * inv_m[:, None]
        w += dtf * tq * inv_i
        if step % every == 0 or step == nsteps:
            yield step, state.evolve(x=x.copy(), v=v.copy(), omega=w.copy())
