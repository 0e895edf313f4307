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

With `contact.normal_model: hysteresis` (LIGGGHTS `hooke/hysteresis`, no dashpot) the damping is zero,
k_t = k_n, and `hysteresis` holds the Young's moduli (the mean pair and the mean disk on the wall load
at κ), the plasticity depth φ_F per type pair (ε for a head-on impact at v_0), the range of k_n and of
the restitution at v_0 over all pairs of diameters, and the restitution at 0.1-10 v_0
(decks/hysteresis.py).  Its time step bound uses the stiffest of the unloading line (kn2kcMax k_n) and
the tangential oscillator (3 k_n) of the two smallest disks.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from settings.config import ConfigError
from . import hysteresis as H
from .overhead import kept_cuts
from .springdashpot import PHASES, SpringDashpot, calibrated_gamman, discrete_restitution

THERMO_CHECKS = 100     # thermo line every this many checks
GRID_GAP = 1.10          # grid spacing of the initial packing, in d_max
PACKING_FRACTION = 0.80  # guess of the settled 2-D packing fraction, for the wall height only
MESH_SEGMENT_D = 2.0     # wall panels are cut into segments of this many d_ave
BOX_Z_SEGMENTS = 4.0     # half-thickness of the box in z, in mesh segments (see notes: a thin box aborts)
STABLE_FRACTION = 0.35   # dt must stay below this fraction of the velocity-Verlet limit 2/ω_max
WALL_HEADROOM_D = 20.0   # walls reach this many d_max above the packed height plus the re-injection gap
FLING_SPEED_V0 = 5.0     # sideways speed, in v_0, of a disk flung out of the opening (sizes the box)
BOX_MARGIN_D = 4.0       # box margin beyond the lowest and highest points, in d_max
SLOT_GAP = 1.05          # re-injection slot width, in d_max
COUNT_PLANE_FRACTION = 0.75  # the counting plane lies this fraction of the re-injection depth below the bottom
TUNNEL_MARGIN = 0.99     # the speed bound stays 1 % below the speed that overlaps a wall by a radius
POISSON = 0.25           # hooke/hysteresis: Poisson's ratio of every type; it only enters Y_eff, which is
                         # set through the Young's moduli, so its value does not matter
HYSTERESIS_SPEEDS = (0.1, 0.3, 1.0, 3.0, 10.0)  # impact speeds [v_0] of the restitution curve in params.json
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

    engine: str            # "liggghts" or "lammps": the program the deck is written for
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
    wall_friction: float   # disk-wall μ (contact.wall_friction, or the disks' μ)
    normal_model: str      # "dashpot" (hooke/stiffness) or "hysteresis" (hooke/hysteresis, no dashpot)
    lammps_pair: str       # LAMMPS' pair style: "granular" or "hooke_history" (gran/hooke/history, one damping)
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
    contact_time_disk: float  # t_c of two average disks [s] (hysteresis: head-on at v_0)
    hysteresis: dict       # hooke/hysteresis coefficients and closed forms (empty for the dashpot)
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
    slot_x0: float         # left end of the first slot [cm]
    slot_pitch: float      # distance between slot centres [cm]
    surface_min_slow: int  # the surface is taken from the slow disks only when more than this many are slow
    # protocol
    jam_c: float
    v_jam: float
    jam_quiet_time: float  # c t0
    v_relax: float
    v_slow: float          # disks slower than this belong to the packing (surface detection)
    tap_amplitude: float
    tap_frequency: float   # ν used: 1/tap_period (its half period within 1.5 dt of the config's; the engines differ by 1/tap_steps)
    tap_frequency_nominal: float  # ν of the config [Hz]
    tap_period: float      # the wiggle's period: after tap_steps steps it returns what it moved to its place
    tap_steps: int
    tap_moves: str         # "silo" (the walls wiggle), "disks" (fix move on every disk), "velocity" (a kick to all)
    tap_speed: float       # [cm/s] 2π A / tap_period: the tap's initial velocity (what tap_moves velocity gives)
    unjam: str             # "tap" or "local" (an upward kick to the disks over the opening)
    local_speed: float     # [cm/s] local: the kick's speed, added to each kicked disk's velocity
    local_region: tuple    # local: (xlo, xhi, ylo, yhi) [cm] of the block whose disks are kicked
    local_spread: float    # [rad] local: each disk's kick is turned from the vertical by a uniform angle in ±this
    kick_hash: dict        # local: the constants of the kick angles' hash (kick_angles)
    check_steps: int
    max_relax_steps: int
    relax_chunks: int      # relaxation checks before giving up
    relax_time_limit: float  # [s] simulated: relax_chunks checks
    tap_first_chunk: int   # steps of the tap's first chunk (a check, or the whole tap if shorter)
    skin: float            # neighbour skin [cm]
    thermo_every: int      # thermo output interval [steps]
    surface0: float        # first guess of the packing surface (before any disk is slow)
    ys_max: float          # re-injection above this height means the silo is overfull
    max_time: float
    max_overlap: float     # [cm] largest disk-disk overlap allowed in a jammed configuration
    max_wall_overlap: float  # [cm] largest disk-wall overlap allowed in a jammed configuration
    v_blowup: float        # [cm/s] a faster disk means the integration blew up: max_speed v0, or less
                           # if a disk that fast could tunnel through a wall (overlap of a radius)
    max_null_taps: int
    avalanches: int
    segment_avalanches: int
    n_segments: int        # ceil(avalanches / segment_avalanches)
    last_jam: int          # the jam that ends the run: the first discharge's, then one per avalanche
    segment_jams: int      # jam index at which segment 0 ends (later segments: + k segment_avalanches)
    jam_dump_every: int
    grid: dict = field(default_factory=dict)
    cuts: tuple = ()       # the deck cuts the run renders (config overhead.cuts.<engine>; decks/overhead.py)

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


def worst_phase_restitution(p: "RunParams") -> dict:
    """Over every pair the decks damp (each two classes and each class on the wall, class-centre masses,
    the decks' γ_n): the largest head-on restitution of the velocity-Verlet map over PHASES contact
    starts, its pair, and the smallest.  Above 1, a collision of that pair can gain energy."""
    m = disk_mass(p.class_diameters, p.density)
    pairs = [(f"classes {a + 1}-{b + 1}", float(m[a] * m[b] / (m[a] + m[b])), a, b)
             for a in range(p.n_classes) for b in range(a, p.n_classes)]
    pairs += [(f"class {a + 1} on the wall", float(m[a]), a, p.wall_type - 1) for a in range(p.n_classes)]
    worst = {"max": -math.inf, "min": math.inf, "pair": None}
    for name, meff, a, b in pairs:
        _, lo, hi = _discrete_of(p.kn, meff, float(p.gamman[a][b]), p.dt)
        if hi > worst["max"]:
            worst.update(max=hi, pair=name)
        worst["min"] = min(worst["min"], lo)
    return worst


def restitution_over_pairs(p: "RunParams") -> tuple[float, float]:
    """(smallest, largest) phase-mean head-on restitution of the velocity-Verlet map at the deck's dt, over
    every disk pair the diameters allow (each class's edge diameters, with their classes' γ_n) and every
    disk on the wall: the range of ε that a deck's dampings give.  With hysteresis (no dashpot), its
    restitution_spread."""
    if p.normal_model == "hysteresis":
        return tuple(p.restitution_spread)
    ends = [(a, float(disk_mass(d, p.density))) for a in range(p.n_classes)
            for d in (p.class_edges[a], p.class_edges[a + 1])]
    values = []
    for i, (a, m_i) in enumerate(ends):
        values.append(_discrete_of(p.kn, m_i, float(p.gamman[a][p.wall_type - 1]), p.dt)[0])
        values += [_discrete_of(p.kn, m_i * m_j / (m_i + m_j), float(p.gamman[a][b]), p.dt)[0] for b, m_j in ends[i:]]
    return min(values), max(values)


def wall_friction(contact: dict) -> float:
    """The disk-wall Coulomb μ of a config's `contact` section: contact.wall_friction, or the disks' μ."""
    return contact["friction"] if contact["wall_friction"] is None else contact["wall_friction"]


def segment_plan(sweep: dict) -> tuple[int, int]:
    """(avalanches per segment, number of segments) of a run."""
    per = min(sweep["segment_avalanches"], sweep["avalanches"])
    return per, int(math.ceil(sweep["avalanches"] / per))


def _check_hole(R: float, d_ave: float, d_min: float, d_max: float, width: float) -> float:
    """The hole d_h = R d_ave [cm], refused when it cannot flow or does not fit in the bottom."""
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
    return hole


def _time_step(tm: dict, kn: float, k_stiff: float, m_ave: float, m_min: float, guard: bool = True) -> dict:
    """t_coll, dt (as the deck writes it, DECK_DIGITS, so that the tap closes with LIGGGHTS' own dt)
    and the velocity-Verlet limit; refuses a dt at or beyond that limit, and with `guard` at or beyond
    STABLE_FRACTION of it.
    `k_stiff` is the stiffest ω² m_eff of a contact of the two smallest disks: max(κ, 3 k_t) for the
    dashpot (normal ω² = κ/m_eff; tangential with rolling disks, I = m r²/2: ω² = 3 k_t/m_eff)."""
    t_coll = math.pi * math.sqrt(m_ave / kn)
    dt = float(f"{tm['dt_over_tcoll'] * t_coll:.{DECK_DIGITS}g}")
    omega_max = math.sqrt(k_stiff / (m_min / 2.0))
    dt_stable = 2.0 / omega_max
    if dt >= dt_stable:
        raise ConfigError(
            f"time.dt_over_tcoll = {tm['dt_over_tcoll']}: dt = {dt:.3e} s is beyond the velocity-Verlet stability "
            f"limit 2/ω_max = {dt_stable:.3e} s of the stiffest contact (two smallest disks, κ = {kn:g}); "
            f"use dt_over_tcoll < {STABLE_FRACTION * dt_stable / t_coll:.4f}"
        )
    if guard and dt >= STABLE_FRACTION * dt_stable:
        raise ConfigError(
            f"time.dt_over_tcoll = {tm['dt_over_tcoll']}: dt = {dt:.3e} s is {dt / dt_stable:.2f} of the velocity-Verlet "
            f"stability limit 2/ω_max = {dt_stable:.3e} s; from about 0.4 of it a collision can gain energy "
            f"(restitution > 1, tests/test_stability.py); use dt_over_tcoll < {STABLE_FRACTION * dt_stable / t_coll:.4f}"
        )
    return {"t_coll": t_coll, "dt": dt, "dt_stable": dt_stable}


def _classes(dk: dict, d_min: float, d_max: float) -> tuple[int, np.ndarray, np.ndarray]:
    """(number of size classes, class edges, class-centre diameters) [cm]."""
    n_classes = dk["size_classes"] if dk["delta_d"] > 0 else 1
    edges = np.linspace(d_min, d_max, n_classes + 1)
    return n_classes, edges, 0.5 * (edges[:-1] + edges[1:])


def _pair(d_i: float, d_j: float | None, sigma: float) -> tuple[float, float]:
    """(r_eff, m_eff) of two disks, or of a disk against the wall (d_j None)."""
    m_i = float(disk_mass(d_i, sigma))
    if d_j is None:
        return 0.5 * d_i, m_i
    m_j = float(disk_mass(d_j, sigma))
    return 0.25 * d_i * d_j / (0.5 * (d_i + d_j)), m_i * m_j / (m_i + m_j)


def _hysteresis(dk: dict, ct: dict, d_min: float, d_max: float, v0: float) -> dict:
    """hooke/hysteresis without a dashpot: Young's moduli such that two mean disks, and a mean disk on the
    wall, load at κ (hooke's k_n grows as r_eff^(2/5) m_eff^(1/5), so other pairs differ a little), and
    per type pair the plasticity depth φ_F that gives ε for a head-on impact at v_0 (class centres)."""
    kn, eps, K, sigma, d_ave = ct["kn"], ct["restitution"], ct["hysteresis_kmax"], dk["density"], dk["d_ave"]
    if ct["kt_over_kn"] != 1.0:
        raise ConfigError(f"contact.kt_over_kn = {ct['kt_over_kn']:g}: LIGGGHTS' hooke/hysteresis sets k_t = k_n, "
                          "so with contact.normal_model = hysteresis it must be 1.0")
    if K <= 1.0 / eps**2:
        raise ConfigError(f"contact.hysteresis_kmax = {K:g} must exceed 1/ε² = {1 / eps**2:.4f} "
                          f"(contact.restitution = {eps:g}): no unloading line below it rebounds with ε")
    yeff_pair = H.yeff_for_kn(kn, *_pair(d_ave, d_ave, sigma), v0)
    yeff_wall = H.yeff_for_kn(kn, *_pair(d_ave, None, sigma), v0)
    y_disk, y_wall = H.youngs_moduli(yeff_pair, yeff_wall, POISSON)
    n_classes, edges, centres = _classes(dk, d_min, d_max)
    n_types = n_classes + 1
    yeff = lambda wall: yeff_wall if wall else yeff_pair  # noqa: E731
    kn_c, phi = np.zeros((n_types, n_types)), np.zeros((n_types, n_types))
    for a in range(n_types):
        for b in range(n_types):
            if a == b == n_classes:
                continue  # wall-wall: never used (φ_F must still be positive)
            wall = n_classes in (a, b)
            reff, meff = _pair(centres[min(a, b)], None if wall else centres[max(a, b)], sigma)
            kn_c[a, b] = H.hooke_kn(yeff(wall), reff, meff, v0)
            phi[a, b] = H.phi_for_restitution(K, eps, kn_c[a, b], meff, reff, v0)
    phi[n_classes, n_classes] = phi[0, n_classes]
    # over every possible pair of diameters (class edges) with its class's φ_F: k_n, ε at v_0, the curve
    kns, e_v0, curve = [], [], {u: [] for u in HYSTERESIS_SPEEDS}
    for a in range(n_classes):
        for b in list(range(n_classes)) + [None]:
            for di in (edges[a], edges[a + 1]):
                for dj in ((edges[b], edges[b + 1]) if b is not None else (None,)):
                    reff, meff = _pair(di, dj, sigma)
                    k = float(H.hooke_kn(yeff(b is None), float(reff), meff, v0))
                    dlim = float(H.delta_lim(K, phi[a, n_classes if b is None else b], float(reff)))
                    kns.append(k)
                    e_v0.append(float(H.restitution(v0, k, meff, K, dlim)))
                    for u in HYSTERESIS_SPEEDS:
                        curve[u].append(float(H.restitution(u * v0, k, meff, K, dlim)))
    # the mean pair's head-on contact at v_0, and the stiffest oscillator: the two smallest disks, k_t = k_n,
    # the unloading line K k_n (the time step's bound)
    reff_ave, meff_ave = _pair(d_ave, d_ave, sigma)
    phi_mean = H.phi_for_restitution(K, eps, kn, meff_ave, reff_ave, v0)
    k_stiff = max(K, 3.0) * H.hooke_kn(yeff_pair, *_pair(d_min, d_min, sigma), v0)
    return {"poisson": POISSON, "youngs_disk": y_disk, "youngs_wall": y_wall, "vchar": v0, "kmax": K,
            "k_stiff": float(k_stiff),
            "contact_time": float(H.contact_time(v0, kn, meff_ave, K, H.delta_lim(K, phi_mean, reff_ave))),
            "kn": kn_c.tolist(), "phiF": phi.tolist(), "kn_range": [min(kns), max(kns)],
            "restitution_v0_range": [min(e_v0), max(e_v0)],
            "restitution_vs_speed": {f"{u:g}": [min(curve[u]), max(curve[u])] for u in HYSTERESIS_SPEEDS}}


def _contact(dk: dict, ct: dict, tm: dict, d_min: float, d_max: float, dt: float) -> dict:
    """Size classes and the per-type-pair damping (class-centre masses; the wall is the last type),
    calibrated to the discrete collision if asked, with the restitution spread over all pairs."""
    kn, sigma, eps = ct["kn"], dk["density"], ct["restitution"]
    n_classes, edges, centres = _classes(dk, d_min, d_max)
    m_c = disk_mass(centres, sigma)
    n_types = n_classes + 1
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
    spread = []
    for a in range(n_classes):
        for dd in (edges[a], edges[a + 1]):
            m_i = float(disk_mass(dd, sigma))
            spread.append(SpringDashpot(kn, m_i, gamman[a, n_types - 1]).restitution)
            for b in range(n_classes):
                for dd2 in (edges[b], edges[b + 1]):
                    m_j = float(disk_mass(dd2, sigma))
                    spread.append(SpringDashpot(kn, m_i * m_j / (m_i + m_j), gamman[a, b]).restitution)
    return {"n_classes": n_classes, "class_edges": edges.tolist(), "class_diameters": centres.tolist(),
            "wall_type": n_types, "n_types": n_types, "gamman": gamman.tolist(),
            "gammat": (ct["gammat_over_gamman"] * gamman).tolist(), "gamman_analytic": gamman_analytic.tolist(),
            "damping_calibrated": bool(tm["calibrate_damping"]),
            "restitution_discrete": _discrete_summary(kn, meffs, gamman, n_classes, dt),
            "restitution_spread": [min(spread), max(spread)]}


def _scales(d_ave: float, g: float) -> tuple[float, float]:
    """(t_0, v_0) = (sqrt(d_ave/g), g t_0): the protocol's time and speed units."""
    t0 = math.sqrt(d_ave / g)
    return t0, g * t0


def _no_dashpot(dk: dict, d_min: float, d_max: float, restitution_range: list) -> dict:
    """The size classes, and zero damping for every pair (hooke/hysteresis dissipates by its unloading line)."""
    n_classes, edges, centres = _classes(dk, d_min, d_max)
    n_types = n_classes + 1
    zero = np.zeros((n_types, n_types)).tolist()
    return {"n_classes": n_classes, "class_edges": edges.tolist(), "class_diameters": centres.tolist(),
            "wall_type": n_types, "n_types": n_types, "gamman": zero, "gammat": zero, "gamman_analytic": zero,
            "damping_calibrated": False, "restitution_discrete": {}, "restitution_spread": list(restitution_range)}


def _protocol(pr: dict, d_ave: float, g: float, dt: float, engine: str) -> dict:
    """Scales t_0, v_0 and the protocol's step counts: checks, the tap, the relaxation's limit."""
    t0, v0 = _scales(d_ave, g)
    check_steps = max(1, int(round(pr["check_every"] * t0 / dt)))
    # fix move/mesh wiggle moves the mesh by A ω cos(ω i dt) dt at steps i = 1..M, and
    # sum_{i=1..M} cos(i ω dt) = 0 exactly when (M + 1) ω dt = π.  So M = round(1/(2ν dt)) - 1 and the
    # period is set to 2 (M + 1) dt (written to the deck in full precision): the silo comes back to
    # its place to round-off, with ν changed by at most half a time step of the half period.
    # fix move wiggle on the disks sets y = y_0 + A sin(ω i dt) itself, which is y_0 again after
    # M steps when M ω dt = π: the period is 2 M dt.
    # LAMMPS moves the silo's regions by y = A sin(ω i dt) itself too (region move with a variable).
    tap_steps = max(1, int(round(0.5 / (pr["tap_frequency"] * dt))) - 1)
    mesh_wiggle = pr["tap_moves"] == "silo" and engine == "liggghts"
    tap_period = 2.0 * (tap_steps + (1 if mesh_wiggle else 0)) * dt
    max_relax_steps = int(math.ceil(pr["max_relax_time"] / dt))
    relax_chunks = int(math.ceil(max_relax_steps / check_steps))
    return {"t0": t0, "v0": v0, "check_steps": check_steps, "tap_steps": tap_steps, "tap_period": tap_period,
            "max_relax_steps": max_relax_steps, "relax_chunks": relax_chunks,
            "relax_time_limit": relax_chunks * check_steps * dt, "tap_first_chunk": min(check_steps, tap_steps)}


# unjam local with local_spread > 0: disk `id` at jam `njam` of run `seed` is kicked at the angle θ from the
# vertical (θ > 0 towards +x) spread·(2 frac(h) − 1), h = SCALE sin(PER_ID id + PER_JAM njam + phase), with
# phase = PER_RUN seed reduced mod 2π (campaign seeds reach 1e9: unreduced, one ulp of the argument would
# move frac(h) by 0.3).  A hash, not the engines' random(): it does not depend on the domain decomposition
# or on restarts, and LIGGGHTS 3.8's random() fails in atom-style variables.  tests/test_unjam.py checks
# that its angles are uniform and uncorrelated, and that both engines kick at them.
KICK_HASH_SCALE = 43758.5453
KICK_HASH_PER_ID = 12.9898
KICK_HASH_PER_JAM = 78.233
KICK_HASH_PER_RUN = 37.719


def kick_angles(p: "RunParams", ids, njam: int):
    """The angles from the vertical [rad, > 0 towards +x] at which the deck's local kick at jam `njam`
    turns disks `ids` (templates/tap.j2: kick)."""
    h = p.kick_hash
    x = h["scale"] * np.sin(h["per_id"] * np.asarray(ids, dtype=float) + h["per_jam"] * njam + h["phase"])
    return p.local_spread * (2.0 * (x - np.floor(x)) - 1.0)


def _unjam(pr: dict, hole: float, d_ave: float, v0: float, tap_period: float, seed: int) -> dict:
    """How a jam is broken: the tap (what it moves), or the local kick and its region over the opening."""
    if pr["unjam"] == "local" and pr["tap_moves"] != "silo":
        raise ConfigError(f"protocol.tap_moves = {pr['tap_moves']} has no effect with protocol.unjam = local "
                          "(the local kick does not tap): leave tap_moves at silo or set unjam: tap")
    if pr["local_spread"] > 0 and pr["unjam"] != "local":
        raise ConfigError(f"protocol.local_spread = {pr['local_spread']:g} has no effect with protocol.unjam = "
                          f"{pr['unjam']} (it turns the local kick): set unjam: local or local_spread: 0")
    half = 0.5 * hole + pr["local_margin"] * d_ave
    # the bottom is y = 0; the block reaches d_ave/2 below it for the disks that sag into the opening
    return {"tap_moves": pr["tap_moves"], "tap_speed": 2.0 * math.pi * pr["tap_amplitude"] / tap_period,
            "unjam": pr["unjam"], "local_speed": pr["local_speed"] * v0,
            "local_spread": math.radians(pr["local_spread"]),
            "kick_hash": {"scale": KICK_HASH_SCALE, "per_id": KICK_HASH_PER_ID, "per_jam": KICK_HASH_PER_JAM,
                          "phase": math.fmod(KICK_HASH_PER_RUN * seed, 2.0 * math.pi)},
            "local_region": (-half, half, -0.5 * d_ave, pr["local_height"] * d_ave)}


def _walls_and_grid(dk: dict, pr: dict, width: float, d_max: float, g: float, v0: float, t_fall: float) -> dict:
    """The initial grid, the walls' height, the counting and re-injection planes, the box and the slots."""
    n, d_ave = dk["n"], dk["d_ave"]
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
    wall_height = max(grid_top + d_max, packed_height + reinject_gap + WALL_HEADROOM_D * d_max)
    mesh_segment = MESH_SEGMENT_D * d_ave
    fall = FLING_SPEED_V0 * v0 * t_fall + 0.5 * g * t_fall**2
    y_reinject = -pr["reinject_below"] * d_ave
    box = {
        # disks shot sideways out of the opening fly below the bottom until re-injected
        "xlo": -0.5 * width - 2.0 * d_max - fall,
        "xhi": 0.5 * width + 2.0 * d_max + fall,
        "ylo": y_reinject - fall - BOX_MARGIN_D * d_max,
        "yhi": wall_height + pr["tap_amplitude"] + BOX_MARGIN_D * d_max,
        "zlo": -BOX_Z_SEGMENTS * mesh_segment,
        "zhi": BOX_Z_SEGMENTS * mesh_segment,
    }
    slot_width = SLOT_GAP * d_max
    n_slots = int(math.floor(width / slot_width))
    return {"wall_height": wall_height, "mesh_segment": mesh_segment, "box": box,
            "slot_x0": -0.5 * width, "slot_pitch": width / n_slots, "surface_min_slow": int(n / 2),
            "y_count": -min(d_ave, COUNT_PLANE_FRACTION * pr["reinject_below"] * d_ave),
            "y_reinject": y_reinject, "reinject_gap": reinject_gap, "slot_width": slot_width, "n_slots": n_slots,
            "slot_stride": _coprime_stride(n_slots), "surface0": packed_height, "ys_max": wall_height - d_max,
            "grid": {"spacing": spacing, "ncols": ncols, "nrows": nrows, "top": grid_top}}


def derive(cfg: dict, R: float, seed: int, step_guard: bool = True) -> RunParams:
    """All derived quantities of one run; raises ConfigError naming the key at fault.  `step_guard`
    False lets dt past STABLE_FRACTION of the velocity-Verlet limit, for the probes that measure what
    such a step does (postproc.frames.held); no run is ever rendered with it."""
    dk, ct, si, tm, pr, sw = (cfg[k] for k in ("disks", "contact", "silo", "time", "protocol", "sweep"))
    d_ave, delta_d, sigma = dk["d_ave"], dk["delta_d"], dk["density"]
    if delta_d >= d_ave:
        raise ConfigError(f"disks.delta_d = {delta_d} must be smaller than disks.d_ave = {d_ave} (diameters must stay positive)")
    d_min, d_max = d_ave - delta_d, d_ave + delta_d
    g, width = si["gravity"], si["width"]
    hole = _check_hole(R, d_ave, d_min, d_max, width)
    m_ave, m_min = float(disk_mass(d_ave, sigma)), float(disk_mass(d_min, sigma))
    kn, eps = ct["kn"], ct["restitution"]
    kt = ct["kt_over_kn"] * kn
    v0 = _scales(d_ave, g)[1]
    engine = cfg.get("engine", "liggghts")
    try:
        cuts = kept_cuts(cfg)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    if engine == "lammps" and ct["normal_model"] == "hysteresis":
        raise ConfigError("contact.normal_model = hysteresis is LIGGGHTS' hooke/hysteresis, which LAMMPS does not have: "
                          "use engine: liggghts, or normal_model: dashpot")
    if ct["lammps_pair"] == "hooke_history":
        if engine != "lammps":
            raise ConfigError("contact.lammps_pair = hooke_history is LAMMPS' gran/hooke/history kernel: use engine: "
                              "lammps, or lammps_pair: granular")
        if dk["delta_d"] > 0 and dk["size_classes"] != 1:
            raise ConfigError(f"contact.lammps_pair = hooke_history has one damping for every pair, and "
                              f"disks.size_classes = {dk['size_classes']} asks one per class pair: set it to 1")
    if ct["normal_model"] == "hysteresis":
        if tm["calibrate_damping"]:
            raise ConfigError("time.calibrate_damping calibrates the dashpot, and contact.normal_model = hysteresis "
                              "has none: set it false")
        hy = _hysteresis(dk, ct, d_min, d_max, v0)
        ts = _time_step(tm, kn, hy["k_stiff"], m_ave, m_min, step_guard)
        contact = _no_dashpot(dk, d_min, d_max, hy["restitution_v0_range"])
        # loading at the softest k_n the smallest disk can meet, stiffer beyond δ_lim: a bound on δ_max per speed
        v_tunnel = TUNNEL_MARGIN * 0.5 * d_min / math.sqrt(m_min / hy["kn_range"][0])
        contact_time = hy["contact_time"]
    else:
        hy = {}
        ts = _time_step(tm, kn, max(kn, 3.0 * kt), m_ave, m_min, step_guard)
        contact = _contact(dk, ct, tm, d_min, d_max, ts["dt"])
        # a head-on wall impact of the smallest disk at v_tunnel would overlap by a whole radius
        # (1 % below: the smallest class's damping is that of its centre); δ_max is linear in v
        v_tunnel = TUNNEL_MARGIN * 0.5 * d_min / SpringDashpot.with_restitution(kn, m_min, eps).max_overlap(1.0)
        contact_time = SpringDashpot.with_restitution(kn, m_ave / 2.0, eps).contact_time
    dt = ts["dt"]
    proto = _protocol(pr, d_ave, g, dt, engine)
    # a disk leaving during a tap falls for half its period and two checks before it is re-injected
    t_fall = 0.5 * proto["tap_period"] + 2.0 * proto["check_steps"] * dt
    walls = _walls_and_grid(dk, pr, width, d_max, g, v0, t_fall)
    walls["grid"]["initial_speed"] = pr["initial_speed"] * v0
    c = pr["jam_c"]
    per, n_segments = segment_plan(sw)
    return RunParams(
        engine=engine, R=float(R), seed=int(seed), preset=cfg.get("preset", ""),
        n=dk["n"], d_ave=d_ave, delta_d=delta_d, d_min=d_min, d_max=d_max, density=sigma, m_ave=m_ave,
        kn=kn, kt=kt, friction=ct["friction"], restitution=eps,
        wall_friction=wall_friction(ct),
        normal_model=ct["normal_model"], lammps_pair=ct["lammps_pair"], **contact, contact_time_disk=contact_time, hysteresis=hy,
        **ts, gravity=g, width=width, hole=hole, **walls,
        jam_c=c, v_jam=v0 / c, jam_quiet_time=c * proto["t0"], v_relax=pr["relax_speed"] * v0, v_slow=v0,
        tap_amplitude=pr["tap_amplitude"], tap_frequency=1.0 / proto["tap_period"],
        tap_frequency_nominal=pr["tap_frequency"], **proto,
        **_unjam(pr, hole, d_ave, proto["v0"], proto["tap_period"], int(seed)),
        skin=tm["neighbor_skin"] * d_ave, thermo_every=THERMO_CHECKS * proto["check_steps"],
        max_time=pr["max_time"], max_overlap=pr["max_overlap"] * d_ave,
        max_wall_overlap=pr["max_wall_overlap"] * d_ave, v_blowup=min(pr["max_speed"] * v0, v_tunnel),
        max_null_taps=pr["max_null_taps"], avalanches=sw["avalanches"],
        segment_avalanches=per, n_segments=n_segments, last_jam=1 + sw["avalanches"], segment_jams=1 + per,
        jam_dump_every=cfg["output"]["jam_dump_every"], cuts=cuts,
    )
