"""Every derived quantity of a run, computed once, from the merged config.

All values are cgs.  `derive(cfg, R, seed)` returns a frozen `RunParams`;
`RunParams.to_dict()` is written as `params.json` beside each rendered deck, and
the post-processing reads what it needs from there (never recomputing it).

Contact law (LIGGGHTS `hooke/stiffness`, absolute_damping off):
    F_n = κ δ_n − m_eff γ_n v_n,   F_t = −k_t ξ − m_eff γ_t v_t  (Coulomb-capped).
For a pair of effective mass m_eff the damped oscillator gives
    ω_0 = sqrt(κ/m_eff),  ζ = −ln ε / sqrt(π² + ln² ε),  γ_n = 2 ζ ω_0,
    t_c = π / (ω_0 sqrt(1 − ζ²)),  restitution = exp(−ζ ω_0 t_c) = ε.
γ_n depends on m_eff, so the diameters are binned into `size_classes` atom types
and each type pair (and each type against the wall, m_eff = m_i) gets the γ_n of
its class-centre masses: ε holds exactly at the class centres and within a few
1e-3 inside a class (reported as `restitution_spread`).

Velocity Verlet with a few steps per contact gives another restitution, which depends on where
the contact starts within a step (its phase): at dt = 0.1 t_coll from 0.887 to 0.930 for
ε = 0.9, but 0.9001 averaged over phases.  `restitution_discrete` reports both; with
`time.calibrate_damping` each pair's γ_n is solved so that the phase average is ε at the
configured dt (decks/springdashpot.py), and the continuous values stay as `gamman_analytic`.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .config import ConfigError
from .springdashpot import PHASES, SpringDashpot, calibrated_gamman, discrete_restitution

THERMO_CHECKS = 100     # thermo line every this many checks
GRID_GAP = 1.10          # grid spacing of the initial packing, in d_max
PACKING_FRACTION = 0.80  # guess of the settled 2-D packing fraction, for the wall height only
MESH_SEGMENT_D = 2.0     # wall panels are cut into segments of this many d_ave
BOX_Z_SEGMENTS = 4.0     # half-thickness of the box in z, in mesh segments (see notes: a thin box aborts)
STABLE_FRACTION = 0.35   # dt must stay below this fraction of the velocity-Verlet limit 2/ω_max
R_DECIMALS = 2           # R is written with this many decimals in file names
DECK_DIGITS = 12         # significant digits of the numbers written into decks (decks.render.fmt_number)


def format_R(R: float) -> str:
    """Canonical text of a hole size in paths and tables, e.g. 3.6 -> '3.60'."""
    return f"{R:.{R_DECIMALS}f}"


def disk_mass(d, density):
    """Mass [g] of a disk of diameter d [cm] and area density [g/cm^2]."""
    return density * math.pi * np.asarray(d, dtype=float) ** 2 / 4.0


@dataclass(frozen=True)
class RunParams:
    """Parameters of one (R, seed) run, all cgs."""

    R: float
    seed: int
    preset: str
    # disks
    n: int
    d_ave: float
    delta_d: float
    d_min: float
    d_max: float
    density: float
    m_ave: float
    # contact
    kn: float
    kt: float
    friction: float
    restitution: float
    n_classes: int
    class_edges: list
    class_diameters: list
    wall_type: int
    n_types: int
    gamman: list           # (n_types x n_types) damping rates [1/s] the decks use
    gammat: list
    gamman_analytic: list  # the continuous oscillator's γ_n = 2ζ sqrt(κ/m_eff) of each pair
    damping_calibrated: bool  # gamman calibrated to the discrete collision at dt (time.calibrate_damping)
    restitution_discrete: dict  # the velocity-Verlet head-on restitution with `gamman` at dt (class centres):
                           # range of the phase means over pairs and walls, and over every phase
    restitution_spread: list  # [min, max] restitution over all possible disk pairs and disk-wall
    contact_time_disk: float  # t_c of two average disks [s]
    # time
    t_coll: float
    dt: float
    dt_stable: float       # velocity-Verlet limit 2/ω_max of the stiffest contact
    t0: float
    v0: float
    gravity: float
    # geometry
    width: float
    hole: float
    wall_height: float
    mesh_segment: float
    box: dict
    y_count: float         # height of the exit-counting plane
    y_reinject: float      # disks below this are re-injected
    reinject_gap: float    # re-injection height above the packing surface
    slot_width: float
    n_slots: int
    slot_stride: int
    # protocol
    jam_c: float
    v_jam: float
    jam_quiet_time: float  # c t0
    v_relax: float
    v_slow: float          # disks slower than this belong to the packing (surface detection)
    tap_amplitude: float
    tap_frequency: float   # ν used: 1/tap_period (within one time step of the half period of the config's ν)
    tap_frequency_nominal: float  # ν of the config [Hz]
    tap_period: float      # 2 (tap_steps + 1) dt exactly: the wiggle then returns the silo to its place
    tap_steps: int
    check_steps: int
    max_relax_steps: int
    relax_chunks: int      # relaxation checks before giving up
    skin: float            # neighbour skin [cm]
    thermo_every: int      # thermo output interval [steps]
    surface0: float        # first guess of the packing surface (before any disk is slow)
    ys_max: float          # re-injection above this height means the silo is overfull
    max_time: float
    max_overlap: float     # [cm] largest overlap allowed in a jammed configuration
    v_blowup: float        # [cm/s] a faster disk means the integration blew up: max_speed v0, or less
                           # if a disk that fast could tunnel through a wall (overlap of a radius)
    max_null_taps: int
    avalanches: int
    segment_avalanches: int
    n_segments: int        # ceil(avalanches / segment_avalanches)
    jam_dump_every: int
    grid: dict = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, sort_keys=True)


def _coprime_stride(n: int) -> int:
    """A stride near n/φ coprime to n: stepping slots by it visits all of them, spread out."""
    if n <= 2:
        return 1
    target = int(round(n / 1.6180339887))
    for offset in range(n):
        for s in (target + offset, target - offset):
            if 1 <= s < n and math.gcd(s, n) == 1:
                return s
    return 1


@functools.lru_cache(maxsize=4096)
def _calibrated(kn: float, meff: float, restitution: float, dt: float) -> float:
    try:
        return calibrated_gamman(kn, meff, restitution, dt)
    except ValueError as exc:
        raise ConfigError(f"time.calibrate_damping: {exc}; lower time.dt_over_tcoll") from None


@functools.lru_cache(maxsize=256)
def _discrete_of(kn: float, meff: float, gamman: float, dt: float) -> tuple:
    e = discrete_restitution(kn, meff, gamman, dt)
    return float(e.mean()), float(e.min()), float(e.max())


def _discrete_summary(kn, meffs, gamman, n_classes, dt) -> dict:
    """Head-on restitution of the velocity-Verlet map with the decks' γ_n, for each class against
    itself and against the wall (class-centre masses), averaged over PHASES contact starts."""
    stats = [_discrete_of(kn, float(meffs[a, b]), float(gamman[a, b]), dt)
             for a in range(n_classes) for b in (a, n_classes)]
    means, lows, highs = zip(*stats)
    return {"phases": PHASES, "phase_mean": [min(means), max(means)], "phase_range": [min(lows), max(highs)]}


def segment_plan(sweep: dict) -> tuple[int, int]:
    """(avalanches per segment, number of segments) of a run."""
    per = min(sweep["segment_avalanches"], sweep["avalanches"])
    return per, int(math.ceil(sweep["avalanches"] / per))


def derive(cfg: dict, R: float, seed: int) -> RunParams:
    """All derived quantities of one run; raises ConfigError naming the key at fault."""
    dk, ct, si, tm, pr, sw = (cfg[k] for k in ("disks", "contact", "silo", "time", "protocol", "sweep"))
    n, d_ave, delta_d, sigma = dk["n"], dk["d_ave"], dk["delta_d"], dk["density"]
    if delta_d >= d_ave:
        raise ConfigError(f"disks.delta_d = {delta_d} must be smaller than disks.d_ave = {d_ave} (diameters must stay positive)")
    d_min, d_max = d_ave - delta_d, d_ave + delta_d
    g = si["gravity"]
    width = si["width"]
    hole = R * d_ave
    if R <= 0:
        raise ConfigError(f"sweep.R = {R}: the hole size must be positive")
    if hole >= width - 2.0 * d_max:
        raise ConfigError(
            f"sweep.R = {R}: the hole d_h = R d_ave = {hole:g} cm does not fit in silo.width = {width:g} cm "
            f"(it must leave at least one disk diameter d_max = {d_max:g} cm of bottom on each side)"
        )
    if hole <= d_min:
        raise ConfigError(f"sweep.R = {R}: the hole d_h = {hole:g} cm is narrower than the smallest disk ({d_min:g} cm); nothing can flow")

    # masses, collision time, time step
    m_ave = float(disk_mass(d_ave, sigma))
    kn = ct["kn"]
    kt = ct["kt_over_kn"] * kn
    t_coll = math.pi * math.sqrt(m_ave / kn)
    # dt as the deck writes it (DECK_DIGITS), so that the tap period below closes with LIGGGHTS' own dt
    dt = float(f"{tm['dt_over_tcoll'] * t_coll:.{DECK_DIGITS}g}")
    m_min = float(disk_mass(d_min, sigma))
    meff_min = m_min / 2.0
    # normal: ω² = κ/m_eff; tangential with rolling disks (I = m r²/2): ω² = 3 k_t/m_eff
    omega_max = math.sqrt(max(kn, 3.0 * kt) / meff_min)
    dt_stable = 2.0 / omega_max
    if dt >= dt_stable:
        raise ConfigError(
            f"time.dt_over_tcoll = {tm['dt_over_tcoll']}: dt = {dt:.3e} s is beyond the velocity-Verlet stability "
            f"limit 2/ω_max = {dt_stable:.3e} s of the stiffest contact (two smallest disks, κ = {kn:g}); "
            f"use dt_over_tcoll < {STABLE_FRACTION * dt_stable / t_coll:.4f}"
        )
    if dt >= STABLE_FRACTION * dt_stable:
        raise ConfigError(
            f"time.dt_over_tcoll = {tm['dt_over_tcoll']}: dt = {dt:.3e} s is {dt / dt_stable:.2f} of the velocity-Verlet "
            f"stability limit 2/ω_max = {dt_stable:.3e} s; from about 0.4 of it a collision can gain energy "
            f"(restitution > 1, tests/test_stability.py); use dt_over_tcoll < {STABLE_FRACTION * dt_stable / t_coll:.4f}"
        )

    # size classes and per-pair damping
    n_classes = dk["size_classes"] if delta_d > 0 else 1
    edges = np.linspace(d_min, d_max, n_classes + 1)
    centres = 0.5 * (edges[:-1] + edges[1:])
    m_c = disk_mass(centres, sigma)
    wall_type = n_classes + 1
    n_types = n_classes + 1
    eps = ct["restitution"]
    gamman = np.zeros((n_types, n_types))
    meffs = np.zeros((n_types, n_types))
    for a in range(n_types):
        for b in range(n_types):
            if a < n_classes and b < n_classes:
                meff = m_c[a] * m_c[b] / (m_c[a] + m_c[b])
            elif a < n_classes or b < n_classes:
                meff = m_c[min(a, b)]
            else:
                meff = float(m_c.mean())  # wall-wall: never used
            gamman[a, b] = SpringDashpot.with_restitution(kn, meff, eps).gamman
            meffs[a, b] = meff
    gamman_analytic = gamman.copy()
    if tm["calibrate_damping"]:
        for a in range(n_types):
            for b in range(a, n_types):
                if a < n_classes or b < n_classes:
                    gamman[a, b] = gamman[b, a] = _calibrated(kn, float(meffs[a, b]), eps, dt)
    gammat = ct["gammat_over_gamman"] * gamman
    restitution_discrete = _discrete_summary(kn, meffs, gamman, n_classes, dt)

    def restitution_of(meff, gam):
        return SpringDashpot(kn, meff, gam).restitution

    spread = []
    for a in range(n_classes):
        lo, hi = edges[a], edges[a + 1]
        for dd in (lo, hi):
            m_i = float(disk_mass(dd, sigma))
            spread.append(restitution_of(m_i, gamman[a, wall_type - 1]))
            for b in range(n_classes):
                for dd2 in (edges[b], edges[b + 1]):
                    m_j = float(disk_mass(dd2, sigma))
                    spread.append(restitution_of(m_i * m_j / (m_i + m_j), gamman[a, b]))
    # a head-on wall impact of the smallest disk at v_tunnel would overlap by a whole radius
    # (1 % below: the smallest class's damping is that of its centre)
    v_tunnel = 0.99 * 0.5 * d_min / SpringDashpot.with_restitution(kn, m_min, eps).max_overlap(1.0)  # δ_max is linear in v
    contact_time_disk = SpringDashpot.with_restitution(kn, m_ave / 2.0, eps).contact_time

    # scales and protocol
    t0 = math.sqrt(d_ave / g)
    v0 = g * t0
    c = pr["jam_c"]
    check_steps = max(1, int(round(pr["check_every"] * t0 / dt)))
    # fix move/mesh wiggle moves the mesh by A ω cos(ω i dt) dt at steps i = 1..M, and
    # sum_{i=1..M} cos(i ω dt) = 0 exactly when (M + 1) ω dt = π.  So M = round(1/(2ν dt)) - 1 and the
    # period is set to 2 (M + 1) dt (written to the deck in full precision): the silo comes back to
    # its place to round-off, with ν changed by at most half a time step of the half period.
    tap_steps = max(1, int(round(0.5 / (pr["tap_frequency"] * dt))) - 1)
    tap_period = 2.0 * (tap_steps + 1) * dt
    max_relax_steps = int(math.ceil(pr["max_relax_time"] / dt))
    relax_chunks = int(math.ceil(max_relax_steps / check_steps))

    # initial grid and walls
    spacing = GRID_GAP * d_max
    ncols = int(math.floor(width / spacing))
    if ncols < 1:
        raise ConfigError(f"silo.width = {width:g} cm is narrower than one grid cell ({spacing:g} cm)")
    if n < ncols:
        raise ConfigError(f"disks.n = {n} does not fill one layer of the silo bottom ({ncols} disks); there is nothing to jam")
    nrows = int(math.ceil(n / ncols))
    grid_top = d_max + nrows * spacing
    packed_height = n * math.pi * d_ave**2 / 4.0 / (PACKING_FRACTION * width)
    reinject_gap = pr["reinject_above"] * d_ave
    wall_height = max(grid_top + d_max, packed_height + reinject_gap + 20.0 * d_max)
    mesh_segment = MESH_SEGMENT_D * d_ave
    t_fall = 0.5 * tap_period + 2.0 * check_steps * dt
    fall = 5.0 * v0 * t_fall + 0.5 * g * t_fall**2
    y_reinject = -pr["reinject_below"] * d_ave
    y_count = -min(d_ave, 0.75 * pr["reinject_below"] * d_ave)
    box = {
        # disks shot sideways out of the opening fly below the bottom until re-injected
        "xlo": -0.5 * width - 2.0 * d_max - fall,
        "xhi": 0.5 * width + 2.0 * d_max + fall,
        "ylo": y_reinject - fall - 4.0 * d_max,
        "yhi": wall_height + pr["tap_amplitude"] + 4.0 * d_max,
        "zlo": -BOX_Z_SEGMENTS * mesh_segment,
        "zhi": BOX_Z_SEGMENTS * mesh_segment,
    }
    slot_width = 1.05 * d_max
    n_slots = int(math.floor(width / slot_width))

    return RunParams(
        R=float(R), seed=int(seed), preset=cfg.get("preset", ""),
        n=n, d_ave=d_ave, delta_d=delta_d, d_min=d_min, d_max=d_max, density=sigma, m_ave=m_ave,
        kn=kn, kt=kt, friction=ct["friction"], restitution=ct["restitution"],
        n_classes=n_classes, class_edges=edges.tolist(), class_diameters=centres.tolist(),
        wall_type=wall_type, n_types=n_types, gamman=gamman.tolist(), gammat=gammat.tolist(),
        gamman_analytic=gamman_analytic.tolist(), damping_calibrated=bool(tm["calibrate_damping"]),
        restitution_discrete=restitution_discrete,
        restitution_spread=[min(spread), max(spread)], contact_time_disk=contact_time_disk,
        t_coll=t_coll, dt=dt, dt_stable=dt_stable, t0=t0, v0=v0, gravity=g,
        width=width, hole=hole, wall_height=wall_height, mesh_segment=mesh_segment, box=box,
        y_count=y_count, y_reinject=y_reinject, reinject_gap=reinject_gap,
        slot_width=slot_width, n_slots=n_slots, slot_stride=_coprime_stride(n_slots),
        jam_c=c, v_jam=v0 / c, jam_quiet_time=c * t0, v_relax=pr["relax_speed"] * v0, v_slow=v0,
        tap_amplitude=pr["tap_amplitude"], tap_frequency=1.0 / tap_period,
        tap_frequency_nominal=pr["tap_frequency"], tap_period=tap_period,
        tap_steps=tap_steps, check_steps=check_steps, max_relax_steps=max_relax_steps,
        relax_chunks=relax_chunks, skin=tm["neighbor_skin"] * d_ave, thermo_every=THERMO_CHECKS * check_steps,
        surface0=packed_height, ys_max=wall_height - d_max,
        max_time=pr["max_time"], max_overlap=pr["max_overlap"] * d_ave, v_blowup=min(pr["max_speed"] * v0, v_tunnel),
        max_null_taps=pr["max_null_taps"], avalanches=sw["avalanches"],
        segment_avalanches=segment_plan(sw)[0], n_segments=segment_plan(sw)[1],
        jam_dump_every=cfg["output"]["jam_dump_every"],
        grid={"spacing": spacing, "ncols": ncols, "nrows": nrows, "top": grid_top,
              "initial_speed": pr["initial_speed"] * v0},
    )
