"""Closed-form results of the linear spring-dashpot (normal direction only).

m_eff δ'' + m_eff γ_n δ' + κ δ = 0 from δ = 0, δ' = v:
    ω_0 = sqrt(κ/m_eff), ζ = γ_n/(2ω_0), ω_d = ω_0 sqrt(1 − ζ²)
    contact time  t_c = π/ω_d,   restitution  e = exp(−ζ ω_0 t_c)
    maximum overlap δ_max = (v/ω_0) exp(−ζ/sqrt(1−ζ²) · atan(sqrt(1−ζ²)/ζ))
(the contact ends when δ returns to 0, the force being slightly attractive there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class SpringDashpot:
    kn: float
    meff: float
    gamman: float  # damping rate [1/s] (LIGGGHTS' gamman, multiplied by m_eff in the force)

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
