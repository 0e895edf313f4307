"""The linear spring-dashpot (normal direction only): closed forms, and the discrete map.

Shared by the parameters of the decks (decks/params.py) and the reference DEM (decks/refdem),
which both import it from here.

m_eff δ'' + m_eff γ_n δ' + κ δ = 0 from δ = 0, δ' = v:
    ω_0 = sqrt(κ/m_eff), ζ = γ_n/(2ω_0), ω_d = ω_0 sqrt(1 − ζ²)
    contact time  t_c = π/ω_d,   restitution  e = exp(−ζ ω_0 t_c)
    maximum overlap δ_max = (v/ω_0) exp(−ζ/sqrt(1−ζ²) · atan(sqrt(1−ζ²)/ζ))
(the contact ends when δ returns to 0, the force being slightly attractive there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def damping_ratio(restitution: float) -> float:
    """ζ of a linear spring-dashpot whose normal restitution is `restitution`."""
    ln_e = math.log(restitution)
    return -ln_e / math.sqrt(math.pi**2 + ln_e**2)


@dataclass(frozen=True)
class SpringDashpot:
    kn: float
    meff: float
    gamman: float  # damping rate [1/s] (LIGGGHTS' gamman, multiplied by m_eff in the force)

    @classmethod
    def with_restitution(cls, kn: float, meff: float, restitution: float) -> "SpringDashpot":
        """The spring-dashpot of this stiffness and mass whose restitution is `restitution`:
        γ_n = 2ζ sqrt(κ/m_eff)."""
        return cls(kn, meff, 2.0 * damping_ratio(restitution) * math.sqrt(kn / meff))

    @property
    def omega0(self) -> float:
        return math.sqrt(self.kn / self.meff)

    @property
    def zeta(self) -> float:
        return self.gamman / (2.0 * self.omega0)

    @property
    def contact_time(self) -> float:
        return math.pi / (self.omega0 * math.sqrt(1.0 - self.zeta**2))

    @property
    def restitution(self) -> float:
        return math.exp(-self.zeta * self.omega0 * self.contact_time)

    def max_overlap(self, v: float) -> float:
        z = self.zeta
        s = math.sqrt(1.0 - z * z)
        return v / self.omega0 * math.exp(-z / s * math.atan(s / z))


# ---------------------------------------------------------------- the discrete map

PHASES = 16  # contact starts averaged over: the first touch falls at (k + 1/2)/PHASES of a step


def discrete_restitution(kn: float, meff: float, gamman: float, dt: float, phases: int = PHASES) -> np.ndarray:
    """Normal restitution of a head-on collision as velocity Verlet integrates it, one per phase.

    The map of LIGGGHTS' `fix nve/sphere` with `hooke/stiffness` (absolute_damping off) on the
    overlap δ and its rate u = dδ/dt of two bodies (or a body and a wall, m_eff = m):
        u += dt/2 a;  δ += dt u;  a = −(κ/m_eff) δ − γ_n u if δ > 0 else 0;  u += dt/2 a,
    the damping seeing the half-step velocity as in LIGGGHTS.  Linear, so independent of the
    impact speed.  Phase k starts the approach (k + 1/2)/phases of a step before the touch."""
    w2 = kn / meff
    u = np.ones(phases)
    d = -(np.arange(phases) + 0.5) / phases * dt  # gaps: touch within the first step
    a = np.zeros(phases)
    touched = np.zeros(phases, dtype=bool)
    left = np.zeros(phases, dtype=bool)
    out = np.full(phases, np.nan)
    t_c = math.pi / math.sqrt(w2)
    for _ in range(int(20 * t_c / dt) + 10):
        u = u + 0.5 * dt * a
        d = d + dt * u
        inside = d > 0
        a = np.where(inside, -w2 * d - gamman * u, 0.0)
        u = u + 0.5 * dt * a
        touched |= inside
        done = touched & ~inside & ~left
        out[done] = -u[done]
        left |= done
        if left.all():
            return out
    raise ValueError(f"a head-on collision did not end within 20 contact times (dt = {dt:.3g} s, γ_n = {gamman:.3g}/s)")


def calibrated_gamman(kn: float, meff: float, restitution: float, dt: float, phases: int = PHASES) -> float:
    """γ_n whose discrete head-on restitution, averaged over the phases, is `restitution` at `dt`.

    Raises ValueError when no damping reaches it (near the stability edge the map itself gains
    energy, or loses more than asked)."""
    from scipy.optimize import brentq

    w0 = math.sqrt(kn / meff)

    def excess(g):
        return float(discrete_restitution(kn, meff, g, dt, phases).mean()) - restitution

    lo, hi = 0.0, 1.2 * w0  # from no damping to ζ = 0.6 (continuous restitution 0.095)
    if excess(lo) < 0:
        raise ValueError(f"no damping reaches restitution {restitution:g} at dt = {dt:.3g} s "
                         f"(ω_0 dt = {w0 * dt:.3g}): the undamped velocity-Verlet collision already has "
                         f"{excess(lo) + restitution:.4f}")
    zetas = np.linspace(0.0, 0.6, 61)
    try:
        if excess(hi) < 0:
            g = brentq(excess, lo, hi, xtol=1e-12 * w0, rtol=1e-12)
            # the bracket's root is the least one unless a grid point below it already reaches ε
            if not any(excess(2.0 * z * w0) < 0 for z in zetas[1:] if 2.0 * z * w0 < g):
                return g
    except ValueError:
        pass  # at ζ = 0.6 the collision does not end: the step is large for this damping
    # Near the stability edge the discrete restitution is not monotonic in γ_n (it rises again towards
    # ζ = 0.6): the least damping that reaches it, found on a grid of ζ
    for z0, z1 in zip(zetas[:-1], zetas[1:]):
        try:
            if excess(2.0 * z1 * w0) < 0:
                return brentq(excess, 2.0 * z0 * w0, 2.0 * z1 * w0, xtol=1e-12 * w0, rtol=1e-12)
        except ValueError:
            break
    raise ValueError(f"no damping up to ζ = 0.6 brings the velocity-Verlet restitution down to {restitution:g} "
                     f"at dt = {dt:.3g} s (ω_0 dt = {w0 * dt:.3g}; the map is unstable from 2)")
