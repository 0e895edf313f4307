"""The contact law: LIGGGHTS `hooke/stiffness` (absolute_damping off, tangential_damping on,
limitForce off) with `tangential history`, in 2-D.

For a contact of unit normal e_n (from j to i), overlap δ_n, effective mass m_eff
(m_i m_j/(m_i+m_j), or m_i against a wall) and relative velocity v_r = v_i − v_j:

    v_n  = v_r · e_n,   v_t = v_r − v_n e_n,
    v_tr = v_t + (c_i ω_i + c_j ω_j) (e_y, −e_x),   c = r − δ_n/2   (contact radii)
    F_n  = k_n δ_n − m_eff γ_n v_n                      (may be attractive at the end)
    ξ   ← ξ + v_tr dt, then ξ ← ξ − (ξ·e_n) e_n         (spring kept in the tangent plane)
    if k_t |ξ| > μ |F_n|:  F_t = −k_t ξ μ|F_n|/(k_t|ξ|),  ξ ← −F_t/k_t   (sliding, no damping)
    else:                 F_t = −k_t ξ − m_eff γ_t v_tr                 (sticking)
    force on i  = F_n e_n + F_t (opposite on j);  torque_z on i = −c_i (e_x F_ty − e_y F_tx)

Cundall & Strack, Géotechnique 29, 47 (1979) for the spring-dashpot with a Coulomb-capped
tangential spring; the truncation and projection follow LIGGGHTS 3.8
(normal_model_hooke_stiffness.h, tangential_model_history.h, surface_model_default.h).
Note that in the sticking branch F_t may exceed μ|F_n| (the damping is not capped).

With `law = "hysteresis"` (LIGGGHTS `hooke/hysteresis`, coefficientRestitution 1, so no dashpot) the
normal force is the elastic-plastic F(δ, δ_max) of decks/hysteresis.py instead of κ δ_n, each contact
keeps its largest overlap δ_max, k_n comes from the pair's Y_eff, r_eff and m_eff, and k_t = k_n.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..hysteresis import delta_lim, hooke_kn, yeff_of


@dataclass(frozen=True)
class ContactParams:
    """Per atom-type-pair coefficients (types are 1-based), as given to LIGGGHTS."""

    kn: np.ndarray
    kt: np.ndarray
    gamman: np.ndarray
    gammat: np.ndarray
    friction: np.ndarray
    law: str = "dashpot"
    yeff: np.ndarray | None = None   # hysteresis: Y_eff of each type pair, from the per-type Y and ν
    vchar: float = 0.0               # hysteresis: characteristicVelocity
    kmax: np.ndarray | None = None   # hysteresis: kn2kcMax
    kc: np.ndarray | None = None     # hysteresis: kn2kc
    phi: np.ndarray | None = None    # hysteresis: phiF

    @classmethod
    def from_tables(cls, ct: dict) -> "ContactParams":
        """From decks.render.contact_tables: the very matrices the LIGGGHTS deck is given."""
        base = {k: np.asarray(ct[k], dtype=float) for k in ("kn", "kt", "gamman", "gammat", "friction")}
        if ct.get("law", "dashpot") != "hysteresis":
            return cls(**base)
        y = ct["youngs"]
        yeff = np.array([[yeff_of(a, b, ct["poisson"]) for b in y] for a in y])
        return cls(**base, law="hysteresis", yeff=yeff, vchar=float(ct["vchar"]), kmax=np.asarray(ct["kmax"], float),
                   kc=np.asarray(ct["kc"], float), phi=np.asarray(ct["phiF"], float))


@dataclass(frozen=True)
class ContactResult:
    force: np.ndarray   # (k, 2) on i
    tor: np.ndarray     # (k,) e_x F_ty - e_y F_tx; torque_i = -c_i tor, torque_j = -c_j tor
    shear: np.ndarray   # (k, 2) updated tangential spring
    fn: np.ndarray      # (k,) normal force magnitude (signed)
    dmax: np.ndarray | None = None  # (k,) hysteresis: each contact's largest overlap, updated


def hysteresis_normal(overlap, vn, meff, reff, it, jt, dmax, params: ContactParams, update_history: bool):
    """(F_n, k_n, δ_max after) of hooke/hysteresis, branch by branch as LIGGGHTS 3.8 computes it."""
    kn = hooke_kn(params.yeff[it, jt], reff, meff, params.vchar)
    k2max, kc = kn * params.kmax[it, jt], kn * params.kc[it, jt]
    dmax = np.maximum(dmax, overlap)  # always, also in the setup call
    dlim = delta_lim(params.kmax[it, jt], params.phi[it, jt], reff)
    big = dmax >= dlim
    k2 = np.where(big, k2max, kn + (k2max - kn) * dmax / dlim)
    ftmp = np.where(big, k2 * (overlap - dlim) + kn * dlim, k2 * (overlap - dmax) + kn * dmax)
    loading = ~big & (ftmp >= kn * overlap)
    cohesion = np.where(big, ftmp < -kc * overlap, ~loading & ~(ftmp > -kc * overlap))
    f = np.where(loading, kn * overlap, np.where(cohesion, -kc * overlap, ftmp))
    if update_history:
        new = 0.5 * (overlap + np.sqrt(overlap**2 + 4.0 * ((kn + kc) * overlap * dlim / (k2max - kn))))
        dmax = np.where(cohesion, new, dmax)
    return f, kn, dmax


def hooke_history(en, overlap, v_rel, spin, meff, itype, jtype, shear, params: ContactParams, dt,
                  update_history: bool = True, reff=None, dmax=None) -> ContactResult:
    """Forces of k contacts at once; `spin` = c_i ω_i + c_j ω_j (c_i ω_i for walls); the hysteresis law
    also needs each contact's r_eff and largest overlap so far `dmax`."""
    it, jt = itype - 1, jtype - 1
    mu = params.friction[it, jt]

    vn = np.einsum("ij,ij->i", v_rel, en)
    vt = v_rel - vn[:, None] * en
    vtr = vt + spin[:, None] * np.c_[en[:, 1], -en[:, 0]]
    if params.law == "hysteresis":
        fn, kn, dmax = hysteresis_normal(overlap, vn, meff, reff, it, jt, dmax, params, update_history)
        kt, gt = kn, 0.0  # hooke's k_t = k_n; γ_t = γ_n = 0 without a dashpot
    else:
        kn, kt = params.kn[it, jt], params.kt[it, jt]
        gn, gt = meff * params.gamman[it, jt], meff * params.gammat[it, jt]
        fn = kn * overlap - gn * vn

    shear = shear.copy()
    if update_history:
        shear += vtr * dt
        shear -= np.einsum("ij,ij->i", shear, en)[:, None] * en
    shrmag = np.linalg.norm(shear, axis=1)
    ft = -kt[:, None] * shear if np.ndim(kt) else -kt * shear
    ft_shear = kt * shrmag
    ft_friction = mu * np.abs(fn)
    slide = ft_shear > ft_friction
    ratio = np.where(slide & (shrmag > 0), ft_friction / np.where(ft_shear > 0, ft_shear, 1.0), 1.0)
    ft = np.where(slide[:, None], ft * ratio[:, None], ft - gt[:, None] * vtr if np.ndim(gt) else ft - gt * vtr)
    ft = np.where((slide & (shrmag == 0))[:, None], 0.0, ft)
    if update_history:
        kt_col = kt[:, None] if np.ndim(kt) else kt
        shear = np.where(slide[:, None] & (shrmag > 0)[:, None], -ft / kt_col, shear)
    tor = en[:, 0] * ft[:, 1] - en[:, 1] * ft[:, 0]
    return ContactResult(force=fn[:, None] * en + ft, tor=tor, shear=shear, fn=fn, dmax=dmax)
