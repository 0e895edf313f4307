"""Closed forms of LIGGGHTS' `model hooke/hysteresis` without a dashpot (coefficientRestitution 1),
shared by decks/params.py (which sets its coefficients) and the reference DEM (which integrates it).

The law (LIGGGHTS-PUBLIC 3.8, src/normal_model_hooke_hysteresis.h), for one contact of overlap δ,
effective radius r_eff (r_i r_j/(r_i + r_j), r_i against a wall) and effective mass m_eff:

    k_n     = 16/15 sqrt(r_eff) Y_eff (15 m_eff V^2 / (16 sqrt(r_eff) Y_eff))^(1/5)     (hooke's k_n, V the
                                                                                 characteristicVelocity)
    k_t     = k_n                                    (hooke's; the tangential spring is as stiff as the normal one)
    k2_max  = K k_n,   δ_lim = K/(K − 1) φ_F 2 r_eff (K = kn2kcMax, φ_F = phiF)
    δ_max   = the largest overlap of the contact so far
    k2      = k_n + (k2_max − k_n) δ_max/δ_lim            (δ_max < δ_lim; k2_max beyond)
    F       = min(k_n δ, k2 (δ − δ_max) + k_n δ_max)  ≥ −k_c δ   (k_c = kn2kc k_n; the decks set kn2kc 0)

Loading follows k_n; unloading and small reloads follow the stiffer line k2 through (δ_max, k_n δ_max),
elastically: the nearest LIGGGHTS law to Walton & Braun's (J. Rheol. 30, 949 (1986)), which unloads at
κ/ε² for every impact.  Here k2 grows with δ_max, so the restitution falls with the impact speed:

    e(v)^2 = k_n / k2(δ_max(v)),   δ_max(v) = v sqrt(m_eff/k_n)       (δ_max < δ_lim)

`phi_for_restitution` picks φ_F so that e = ε at one speed (v_0 in the decks).  Beyond δ_lim the loading
stiffness is k2_max and the energy lost is fixed, ½ k_n δ_lim² (1 − 1/K).  Units: cgs.
"""

from __future__ import annotations

import math

import numpy as np


def hooke_kn(yeff: float, reff: float, meff: float, vchar: float) -> float:
    """LIGGGHTS hooke's normal stiffness [dyn/cm] of a contact (cgs: nktv2p = 1); arrays work too."""
    s = np.sqrt(reff)
    return 16.0 / 15.0 * s * yeff * (15.0 * meff * vchar * vchar / (16.0 * s * yeff)) ** 0.2


def yeff_for_kn(kn: float, reff: float, meff: float, vchar: float) -> float:
    """The Y_eff [dyn/cm^2] that gives `hooke_kn` = kn for this r_eff and m_eff (its inverse)."""
    # kn = 16/15 r^(2/5) Y^(4/5) (15 m V^2/16)^(1/5)
    return (kn / (16.0 / 15.0 * reff**0.4 * (15.0 * meff * vchar * vchar / 16.0) ** 0.2)) ** 1.25


def youngs_moduli(yeff_pair: float, yeff_wall: float, poisson: float) -> tuple[float, float]:
    """Per-type Young's moduli (disks, wall) that give these Y_eff with LIGGGHTS' combination
    1/Y_eff = (1 − ν_i²)/Y_i + (1 − ν_j²)/Y_j (one ν for all types)."""
    c = 1.0 - poisson * poisson
    y_disk = 2.0 * c * yeff_pair
    inv_wall = 1.0 / (c * yeff_wall) - 1.0 / y_disk
    if inv_wall <= 0:
        raise ValueError("no positive wall modulus gives that wall stiffness (it would need a wall softer than zero)")
    return y_disk, 1.0 / inv_wall


def yeff_of(y_i: float, y_j: float, poisson: float) -> float:
    c = 1.0 - poisson * poisson
    return 1.0 / (c / y_i + c / y_j)


def delta_lim(k2max_over_kn: float, phi_f: float, reff: float) -> float:
    K = k2max_over_kn
    return K / (K - 1.0) * phi_f * 2.0 * reff


def phi_for_restitution(k2max_over_kn: float, restitution: float, kn: float, meff: float, reff: float,
                            speed: float) -> float:
    """φ_F such that a head-on impact at `speed` rebounds with `restitution` (continuous dynamics):
    k2 = k_n/ε² at δ_max = speed sqrt(m_eff/k_n), which needs K > 1/ε² (δ_max below δ_lim)."""
    K, eps = k2max_over_kn, restitution
    if K <= 1.0 / eps**2:
        raise ValueError(f"kn2kcMax = {K:g} must exceed 1/ε² = {1 / eps**2:.4g}: the stiffest unloading line "
                         f"cannot give ε = {eps:g} otherwise")
    dmax = speed * math.sqrt(meff / kn)
    dlim = dmax * (K - 1.0) / (1.0 / eps**2 - 1.0)
    return dlim * (K - 1.0) / (K * 2.0 * reff)


def unloading_stiffness(kn: float, k2max_over_kn: float, dmax: float, dlim: float) -> float:
    return kn * k2max_over_kn if dmax >= dlim else kn + (k2max_over_kn - 1.0) * kn * dmax / dlim


def restitution(speed: float, kn: float, meff: float, k2max_over_kn: float, dlim: float) -> float:
    """Head-on restitution of the continuous law at impact speed `speed` (no dashpot, k_c = 0)."""
    K = k2max_over_kn
    dm = speed * math.sqrt(meff / kn)
    if dm < dlim:
        return math.sqrt(kn / unloading_stiffness(kn, K, dm, dlim))
    # loading: k_n up to δ_lim, then k2_max; energy ½ m v² = ½ k_n δ_lim² + k_n δ_lim x + ½ K k_n x²
    a, b, c = 0.5 * K * kn, kn * dlim, 0.5 * kn * dlim**2 - 0.5 * meff * speed**2
    x = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    f_max = K * kn * x + kn * dlim
    return f_max / math.sqrt(K * kn * meff * speed**2)


def max_overlap(speed: float, kn: float, meff: float, k2max_over_kn: float, dlim: float) -> float:
    dm = speed * math.sqrt(meff / kn)
    if dm < dlim:
        return dm
    K = k2max_over_kn
    a, b, c = 0.5 * K * kn, kn * dlim, 0.5 * kn * dlim**2 - 0.5 * meff * speed**2
    return dlim + (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)


def verlet_omega(omega: float, dt: float | None) -> float:
    """The angular frequency velocity Verlet gives a harmonic oscillator of `omega` at step dt,
    (2/dt) arcsin(ω dt/2) (the continuous ω for dt None): at 0.08 t_coll two disks ring 0.53 % fast."""
    return omega if dt is None else 2.0 / dt * math.asin(0.5 * omega * dt)


def contact_time(speed: float, kn: float, meff: float, k2max_over_kn: float, dlim: float,
                 dt: float | None = None) -> float:
    """Duration of a head-on overlap below δ_lim: a quarter period loading at k_n, the unloading line's
    quarter period at k2 down to zero force at δ_0 = δ_max (1 − k_n/k2), then free flight at e v from
    δ_0 to no overlap (the force stays zero there: k_c = 0).  With dt, each quarter period is that of the
    velocity-Verlet oscillator (`verlet_omega`)."""
    dm = speed * math.sqrt(meff / kn)
    if dm >= dlim:
        raise ValueError("contact_time: the closed form holds below δ_lim only")
    k2 = unloading_stiffness(kn, k2max_over_kn, dm, dlim)
    e = math.sqrt(kn / k2)
    quarters = 0.5 * math.pi * (1.0 / verlet_omega(math.sqrt(kn / meff), dt) + 1.0 / verlet_omega(math.sqrt(k2 / meff), dt))
    return quarters + dm * (1.0 - kn / k2) / (e * speed)


def pressed_cycle(kn: float, k2max_over_kn: float, dlim: float, mass: float, force: float, start: float) -> dict:
    """A disk pressed onto a wall by a constant `force`, released at rest at `start` times its static
    overlap δ_s = force/k_n: it loads along k_n to δ_max = (2 − start) δ_s, then swings elastically on
    the unloading line k2(δ_max) about δ_eq = δ_max − (k_n δ_max − force)/k2, down to 2 δ_eq − δ_max and
    back up to δ_max (a reload that follows k2, not k_n), for ever: nothing dissipates once it unloads."""
    ds = force / kn
    dm = (2.0 - start) * ds
    if dm >= dlim:
        raise ValueError("pressed_cycle: the closed form holds below δ_lim only")
    k2 = unloading_stiffness(kn, k2max_over_kn, dm, dlim)
    deq = dm - (kn * dm - force) / k2
    return {"static_hooke": ds, "max_overlap": dm, "mean_overlap": deq, "min_overlap": 2.0 * deq - dm,
            "period": 2.0 * math.pi * math.sqrt(mass / k2)}
