"""Cross-check scenes, run by the reference DEM, and by LIGGGHTS and LAMMPS from the project's templates.

A `Scene` holds an initial `State`, flat wall panels, gravity, the time step and the
output interval; `run_reference`, `run_liggghts` and `run_lammps` return a `Trajectory` sampled at
the same steps, and the observables below are computed from either in the same way.
All parameters come from `decks.params.RunParams` (never re-typed).
"""

from __future__ import annotations

import math
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import geometry
from ..params import RunParams, disk_mass
from ..render import contact_tables, environment, packing_atoms, render_data
from ..proc import ENGINE_NAME, engine_exe
from .. import hysteresis as H
from ..springdashpot import SpringDashpot
from .contact import ContactParams
from .integrator import run
from .model import ForceModel
from .state import State, make_state

APPROACH_STEPS = 20   # free-flight steps before a collision begins
TRAJ_DUMP = "traj.dump"


@dataclass(frozen=True)
class Scene:
    name: str
    state: State
    panels: tuple          # flat walls ((x0, y0, x1, y1), ...)
    gravity: float         # [cm/s^2], along -y; 0 for none
    dt: float
    nsteps: int
    every: int = 1


@dataclass(frozen=True)
class Trajectory:
    steps: np.ndarray      # (F,)
    x: np.ndarray          # (F, n, 2)
    v: np.ndarray          # (F, n, 2)
    omega: np.ndarray      # (F, n)
    dt: float

    @property
    def t(self) -> np.ndarray:
        return self.steps * self.dt


# ---------------------------------------------------------------- engines

def deck_types(scene: Scene, p: RunParams) -> list[int]:
    """Config types a scene uses (its disk classes, then the wall): deck type k is keep[k-1]."""
    keep = sorted(set(int(t) for t in scene.state.types))
    return keep + [p.wall_type] if scene.panels else keep


def _renumbered(scene: Scene, keep: list[int]) -> State:
    lookup = {t: k + 1 for k, t in enumerate(keep)}
    return scene.state.evolve(types=np.array([lookup[int(t)] for t in scene.state.types]))


def run_reference(scene: Scene, p: RunParams) -> Trajectory:
    keep = deck_types(scene, p)
    model = ForceModel(ContactParams.from_tables(contact_tables(p, keep)), len(keep), scene.dt, scene.panels,
                       gravity=(0.0, -scene.gravity))
    steps, xs, vs, ws = [], [], [], []
    for step, s in run(_renumbered(scene, keep), model, scene.dt, scene.nsteps, scene.every):
        steps.append(step)
        xs.append(s.x.copy())
        vs.append(s.v.copy())
        ws.append(s.omega.copy())
    return Trajectory(np.array(steps), np.array(xs), np.array(vs), np.array(ws), scene.dt)


def scene_box(scene: Scene, p: RunParams) -> dict:
    s = scene.state
    pts = [s.x - s.radius[:, None], s.x + s.radius[:, None]]
    for x0, y0, x1, y1 in scene.panels:
        pts.append(np.array([[x0, y0], [x1, y1]]))
    pts = np.vstack(pts)
    travel = np.abs(s.v).max() * scene.dt * scene.nsteps + 0.5 * scene.gravity * (scene.dt * scene.nsteps) ** 2
    margin = 4.0 * p.d_max + travel
    lo, hi = pts.min(axis=0) - margin, pts.max(axis=0) + margin
    return {"xlo": lo[0], "xhi": hi[0], "ylo": lo[1], "yhi": hi[1], "zlo": p.box["zlo"], "zhi": p.box["zhi"]}


def scene_data(env, scene: Scene, p: RunParams, keep: list[int]) -> str:
    """data.scene of either engine: the scene's disks with their deck types and spins."""
    s = _renumbered(scene, keep)
    atoms = packing_atoms(geometry.Packing(
        ids=np.arange(1, s.n + 1), types=s.types, diameters=2 * s.radius, x=s.x[:, 0], y=s.x[:, 1],
        vx=s.v[:, 0], vy=s.v[:, 1]))
    for a, w in zip(atoms, s.omega):
        a["omegaz"] = float(w)
    return render_data(env, f"scene {scene.name}", len(keep), scene_box(scene, p), p.density, atoms)


def liggghts_files(scene: Scene, p: RunParams) -> dict[str, str]:
    env = environment()
    keep = deck_types(scene, p)
    files = {
        "in.scene": env.get_template("scene.in.j2").render(p=p, scene=scene, ct=contact_tables(p, keep),
                                                           wall_type=len(keep)),
        "data.scene": scene_data(env, scene, p, keep),
    }
    if scene.panels:
        # one quad per whole panel: collinear panels are one flat wall in both engines
        files["walls.stl"] = env.get_template("mesh.stl.j2").render(
            name="walls", triangles=geometry.segments_to_triangles(scene.panels, p.d_ave))
    return files


def read_traj_dump(path, n: int, dt: float) -> Trajectory:
    from runfiles.parsers import iter_dump_frames  # the project's dump parser

    steps, xs, vs, ws = [], [], [], []
    for f in iter_dump_frames(path):
        if f.natoms != n:
            raise RuntimeError(f"{path}: frame at step {f.timestep} has {f.natoms} disks, expected {n}")
        order = np.argsort(f["id"])
        steps.append(f.timestep)
        xs.append(np.c_[f["x"][order], f["y"][order]])
        vs.append(np.c_[f["vx"][order], f["vy"][order]])
        ws.append(f["omegaz"][order])
    return Trajectory(np.array(steps), np.array(xs), np.array(vs), np.array(ws), dt)


def _run_scene(scene: Scene, files: dict[str, str], engine: str, keep: Path | None) -> Trajectory:
    """Write a scene deck, run it with the engine's binary and read its trajectory (the folder kept at `keep`)."""
    what = ENGINE_NAME[engine]
    work = Path(tempfile.mkdtemp(prefix=f"scene-{engine}-{scene.name}-"))
    try:
        for name, text in files.items():
            (work / name).write_text(text, encoding="utf-8")
        out = subprocess.run([engine_exe(engine), "-in", "in.scene", "-log", "none", "-echo", "none"], cwd=work,
                             capture_output=True, text=True, errors="replace")
        if out.returncode != 0 or "ERROR" in out.stdout:
            tail = "\n".join(out.stdout.splitlines()[-15:])
            raise RuntimeError(f"{what} failed on scene {scene.name} (status {out.returncode}):\n{tail}")
        traj = read_traj_dump(work / TRAJ_DUMP, scene.state.n, scene.dt)
        if keep is not None:
            keep = Path(keep)
            if keep.exists():
                shutil.rmtree(keep)
            shutil.copytree(work, keep)
        return traj
    finally:
        shutil.rmtree(work, ignore_errors=True)


def run_liggghts(scene: Scene, p: RunParams, keep: Path | None = None) -> Trajectory:
    return _run_scene(scene, liggghts_files(scene, p), "liggghts", keep)


def panel_blocks(scene: Scene, p: RunParams) -> dict[str, tuple]:
    """LAMMPS region blocks (xlo, xhi, ylo, yhi) whose outer faces are the scene's axis-aligned panels,
    as the silo's (decks/geometry.py: wall_blocks): a horizontal panel is a floor, a thin plate under its
    line; a vertical one a thick block on the side away from the disks."""
    t, plate = geometry.WALL_BLOCK_D * p.d_max, geometry.WALL_PLATE_D * p.d_ave
    c = scene.state.x.mean(axis=0)
    out = {}
    for k, (x0, y0, x1, y1) in enumerate(scene.panels):
        if y0 == y1:
            lo, hi = sorted((x0, x1))
            out[f"panel{k}"] = (lo, hi, y0 - plate, y0)  # a floor: every scene's disks come from above
        elif x0 == x1:
            lo, hi = sorted((y0, y1))
            out[f"panel{k}"] = (x0 - t, x0, lo, hi) if c[0] > x0 else (x0, x0 + t, lo, hi)
        else:
            raise ValueError(f"scene {scene.name}: panel {k} is not axis-aligned, which LAMMPS' blocks need")
    return out


def lammps_files(scene: Scene, p: RunParams) -> dict[str, str]:
    env = environment()
    keep = deck_types(scene, p)
    n_disk_types = len(keep) - (1 if scene.panels else 0)
    return {
        "in.scene": env.get_template("lammps_scene.in.j2").render(
            p=p, scene=scene, ct=contact_tables(p, keep), wall_type=len(keep), blocks=panel_blocks(scene, p),
            disk_types=list(range(1, n_disk_types + 1)) if scene.panels else []),
        "data.scene": scene_data(env, scene, p, keep),
    }


def run_lammps(scene: Scene, p: RunParams, keep: Path | None = None) -> Trajectory:
    """The scene run by LAMMPS, with the silo deck's LAMMPS contact law and block walls."""
    return _run_scene(scene, lammps_files(scene, p), "lammps", keep)


def disk_side_wall(p: RunParams, speed: float, angle_deg: float, dt: float | None = None) -> Scene:
    """A disk hits the side wall x = 0 from the right with `speed` at `angle_deg` from the normal
    (upwards along the wall), without gravity: friction on a vertical panel."""
    dt = p.dt if dt is None else dt
    d, t = centre_class(p)
    th = math.radians(angle_deg)
    v0 = np.array([-speed * math.cos(th), speed * math.sin(th)])
    half = 4.0 * d
    touch = np.array([0.5 * d, -0.5 * half])
    x0 = _start(touch, v0, dt, None)
    st = make_state([x0], [v0], [0.0], [d], p.density, [t])
    return Scene(f"disk-side-wall v={speed:g} angle={angle_deg:g}", st, ((0.0, -half, 0.0, half),), 0.0, dt,
                 collision_steps(p, dt, float(st.mass[0])))


# ---------------------------------------------------------------- scenes

def centre_class(p: RunParams) -> tuple[float, int]:
    """Diameter and type of the size class whose centre is nearest d_ave (exact ε there)."""
    k = int(np.argmin(np.abs(np.asarray(p.class_diameters) - p.d_ave)))
    return float(p.class_diameters[k]), k + 1


def collision_steps(p: RunParams, dt: float, meff: float) -> int:
    """Approach plus twice the (undamped) contact time."""
    return APPROACH_STEPS + int(math.ceil(2.0 * math.pi * math.sqrt(meff / p.kn) / dt))


def gamman_of(p: RunParams, wall: bool = False) -> float:
    _, t = centre_class(p)
    return p.gamman[t - 1][(p.wall_type if wall else t) - 1]


def _start(touch, v0, dt, phase):
    """Where a body starts so that it touches after APPROACH_STEPS steps and `phase` of a step more
    (phase None: just after the step, the scenes of the cross-check table)."""
    if phase is None:
        return touch - v0 * APPROACH_STEPS * dt * 1.0000001
    return touch - v0 * dt * (APPROACH_STEPS + phase)


def disk_disk(p: RunParams, speed: float, angle_deg: float = 0.0, dt: float | None = None,
              phase: float | None = None) -> Scene:
    """Disk 0 hits disk 1 (at rest) with relative speed `speed` at `angle_deg` from the normal.

    Disk 0 starts APPROACH_STEPS steps of free flight before touching at (-(r0+r1), 0), so the
    normal at impact is the x axis."""
    dt = p.dt if dt is None else dt
    d, t = centre_class(p)
    th = math.radians(angle_deg)
    v0 = np.array([speed * math.cos(th), speed * math.sin(th)])
    touch = np.array([-d, 0.0])
    x0 = _start(touch, v0, dt, phase)
    st = make_state([x0, [0.0, 0.0]], [v0, [0.0, 0.0]], [0.0, 0.0], [d, d], p.density, [t, t])
    m = float(st.mass[0])
    return Scene(f"disk-disk v={speed:g} angle={angle_deg:g}", st, (), 0.0, dt, collision_steps(p, dt, m / 2))


def disk_wall(p: RunParams, speed: float, angle_deg: float = 0.0, dt: float | None = None,
              phase: float | None = None) -> Scene:
    """A disk hits the flat floor y = 0 with `speed` at `angle_deg` from the normal."""
    dt = p.dt if dt is None else dt
    d, t = centre_class(p)
    th = math.radians(angle_deg)
    v0 = np.array([speed * math.sin(th), -speed * math.cos(th)])
    half = 4.0 * d
    touch = np.array([-0.5 * half, 0.5 * d])  # away from the quad's diagonal (it crosses z = 0 at x = 0)
    x0 = _start(touch, v0, dt, phase)
    st = make_state([x0], [v0], [0.0], [d], p.density, [t])
    return Scene(f"disk-wall v={speed:g} angle={angle_deg:g}", st, ((-half, 0.0, half, 0.0),), 0.0, dt,
                 collision_steps(p, dt, float(st.mass[0])))


def column(p: RunParams, k: int, settle_tc: float = 300.0, frames: int = 200, start: float = 0.5) -> Scene:
    """k equal disks stacked on the floor under gravity, left to settle.

    They start at rest with `start` times the overlaps of the static solution (contact j from
    the top carries j m g, δ_j = j m g/κ), so they oscillate about each engine's own equilibrium
    without the contacts opening; `static_overlaps` averages that oscillation out."""
    d, t = centre_class(p)
    m = float(disk_mass(d, p.density))
    delta = start * np.arange(k, 0, -1) * m * p.gravity / p.kn  # floor contact first
    y = 0.5 * d - delta[0] + np.r_[0.0, np.cumsum(d - delta[1:])]
    st = make_state(np.c_[np.zeros(k), y], np.zeros((k, 2)), np.zeros(k), np.full(k, d), p.density, np.full(k, t))
    nsteps = int(round(settle_tc * p.t_coll / p.dt))
    half = 2.0 * d
    return Scene(f"column k={k}", st, ((-half, 0.0, half, 0.0),), p.gravity, p.dt, nsteps,
                 every=max(1, nsteps // frames))


PRESSED_DT_TC = 0.005   # the pressed disk's time step, in t_coll: fine enough to resolve its swing's extremes


def pressed_force_scale(p: RunParams, load: float, start: float) -> float:
    """Body-force acceleration [cm/s^2] that loads the centre-class disk on the floor to `load` δ_lim
    (hysteresis law) when released at rest at `start` times its static overlap."""
    c = hysteresis_pair(p, wall=True)
    return load * c["dlim"] / (2.0 - start) * c["kn"] / c["m"]


def pressed(p: RunParams, load: float = 0.75, start: float = 0.5, periods: float = 12.0) -> Scene:
    """The load-unload-reload cycle: one disk pressed onto the floor by a body force (a stand-in for the
    weight of a packing) large enough to load it to `load` δ_lim, released at rest at `start` times its
    static overlap (decks.hysteresis.pressed_cycle gives the swing it keeps for ever)."""
    d, t = centre_class(p)
    g = pressed_force_scale(p, load, start)
    c = hysteresis_pair(p, wall=True)
    kn, m = c["kn"], c["m"]
    y = 0.5 * d - start * m * g / kn
    st = make_state([[0.0, y]], [[0.0, 0.0]], [0.0], [d], p.density, [t])
    dt = PRESSED_DT_TC * p.t_coll
    nsteps = int(round(periods * 2.0 * math.pi * math.sqrt(m / kn) / dt))
    half = 2.0 * d
    return Scene(f"pressed load={load:g} start={start:g}", st, ((-half, 0.0, half, 0.0),), g, dt, nsteps)


def corner(p: RunParams, offset: float = 0.1, duration_tc: float = 150.0) -> Scene:
    """A disk released at rest on the sharp edge of the opening: the floor panel ends at
    x = hole/2 and the disk's centre is `offset` radii on the hole's side of that edge."""
    d, t = centre_class(p)
    r = 0.5 * d
    edge = 0.5 * p.hole
    x0 = edge - offset * r
    y0 = math.sqrt(r * r - (offset * r) ** 2)  # touching the edge point
    st = make_state([[x0, y0]], [[0.0, 0.0]], [0.0], [d], p.density, [t])
    nsteps = int(round(duration_tc * p.t_coll / p.dt))
    return Scene(f"corner offset={offset:g}", st, ((edge, 0.0, 0.5 * p.width, 0.0),), p.gravity, p.dt, nsteps,
                 every=max(1, nsteps // 300))


def edge_pass(p: RunParams, inset: float = 0.5, duration_tc: float = 150.0) -> Scene:
    """A disk falling at v_0 past the opening's edge, its centre `inset` radii inside the opening: it
    glances off the edge (the panel's end point) and goes on falling below the bottom's level, where
    a wall with side faces at the opening would still touch it."""
    d, t = centre_class(p)
    r = 0.5 * d
    edge = 0.5 * p.hole
    x0 = edge - inset * r  # the panel is on the right of the edge: the opening is x < edge
    y0 = 1.5 * r
    st = make_state([[x0, y0]], [[0.0, -p.v0]], [0.0], [d], p.density, [t])
    nsteps = int(round(duration_tc * p.t_coll / p.dt))
    return Scene(f"edge pass inset={inset:g}", st, ((edge, 0.0, 0.5 * p.width, 0.0),), p.gravity, p.dt, nsteps,
                 every=max(1, nsteps // 300))


def below_edge(p: RunParams, depth: float = 0.8, duration_tc: float = 20.0) -> Scene:
    """A disk at rest, without gravity, below the bottom's level inside the opening: its centre `depth`
    radii below and inside the edge, farther than a radius from the edge point.  A panel touches it
    nowhere, so it must stay at rest; a wall with a side face at the opening would push it away."""
    d, t = centre_class(p)
    r = 0.5 * d
    edge = 0.5 * p.hole
    st = make_state([[edge - depth * r, -depth * r]], [[0.0, 0.0]], [0.0], [d], p.density, [t])
    nsteps = int(round(duration_tc * p.t_coll / p.dt))
    return Scene(f"below the edge depth={depth:g}", st, ((edge, 0.0, 0.5 * p.width, 0.0),), 0.0, p.dt, nsteps,
                 every=max(1, nsteps // 20))


def rolling(p: RunParams, speed: float) -> Scene:
    """A disk sliding without spin on the floor: friction makes it roll at v_f = v0/(1+k), I = k m r^2."""
    d, t = centre_class(p)
    m = float(disk_mass(d, p.density))
    y = 0.5 * d - m * p.gravity / p.kn  # at its static overlap
    st = make_state([[-3.0 * d, y]], [[speed, 0.0]], [0.0], [d], p.density, [t])
    slide_time = speed / (p.friction * p.gravity)
    nsteps = int(1.5 * slide_time / p.dt)
    span = 4.0 * d + 2.0 * speed * slide_time
    return Scene(f"rolling v={speed:g}", st, ((-span, 0.0, span, 0.0),), p.gravity, p.dt, nsteps, every=nsteps // 20)


def pile(p: RunParams, n_side: int = 5, seed: int = 1, duration_tc: float = 400.0) -> Scene:
    """n_side^2 polydisperse disks dropped into a box (floor and side walls) under gravity."""
    rng = np.random.default_rng(seed)
    n = n_side * n_side
    diam = geometry.sample_diameters(p, rng, n)
    types = geometry.size_class(p, diam)
    sp = 1.15 * p.d_max
    col, row = np.arange(n) % n_side, np.arange(n) // n_side
    x = (col - (n_side - 1) / 2) * sp + rng.uniform(-0.05, 0.05, n) * p.d_ave
    y = 0.5 * sp + row * sp + 0.2 * p.d_ave
    v = rng.normal(0.0, 0.5 * p.v0, (n, 2))
    st = make_state(np.c_[x, y], v, np.zeros(n), diam, p.density, types)
    w = 0.5 * n_side * sp + 0.5 * p.d_ave
    panels = ((-w, 0.0, w, 0.0), (-w, 0.0, -w, 3 * n_side * sp), (w, 0.0, w, 3 * n_side * sp))
    nsteps = int(round(duration_tc * p.t_coll / p.dt))
    return Scene(f"pile n={n}", st, panels, p.gravity, p.dt, nsteps, every=max(1, nsteps // 200))


# ---------------------------------------------------------------- observables

def _crossing(t, y, k):
    """Time where y crosses 0 between samples k-1 and k (linear interpolation)."""
    return t[k - 1] + (t[k] - t[k - 1]) * y[k - 1] / (y[k - 1] - y[k])


def collision_observables(traj: Trajectory, scene: Scene) -> dict:
    """Restitutions, contact time, maximum overlap, final velocities and spin of one collision.

    Normal n = the contact normal at impact (x for disk-disk, y for the floor, ±x for a side wall); tangential
    restitution β = −u_t'/u_t with u_t the tangential velocity of the contact point."""
    s = scene.state
    t = traj.t
    if len(s.radius) == 2:
        gap = np.linalg.norm(traj.x[:, 0] - traj.x[:, 1], axis=-1) - (s.radius[0] + s.radius[1])
        n, tang = np.array([-1.0, 0.0]), np.array([0.0, 1.0])  # from disk 1 to disk 0
        vrel = traj.v[:, 0] - traj.v[:, 1]
        spin = s.radius[0] * traj.omega[:, 0] + s.radius[1] * traj.omega[:, 1]
    else:  # one disk on the scene's one panel: the floor (n = y) or a side wall (n = ±x)
        x0, y0, x1, y1 = scene.panels[0]
        if x0 == x1:
            n = np.array([1.0 if s.x[0, 0] > x0 else -1.0, 0.0])
            gap = (traj.x[:, 0, 0] - x0) * n[0] - s.radius[0]
        else:
            n = np.array([0.0, 1.0])
            gap = traj.x[:, 0, 1] - y0 - s.radius[0]
        tang = np.array([n[1], -n[0]])
        vrel = traj.v[:, 0]
        spin = s.radius[0] * traj.omega[:, 0]
    overlap = -gap
    inside = np.nonzero(overlap > 0)[0]
    if len(inside) == 0 or inside[-1] == len(t) - 1:
        raise RuntimeError(f"scene {scene.name}: the collision did not start and end within the run")
    k0, k1 = inside[0], inside[-1] + 1
    t_start, t_end = _crossing(t, gap, k0), _crossing(t, gap, k1)
    # e_n x (n x v) = v - (v.n) n: the contact-point velocity along tang, LIGGGHTS' sign convention
    ut = lambda k: vrel[k] @ tang + spin[k] * (n[1] * tang[0] - n[0] * tang[1])  # noqa: E731
    vn_before, vn_after = vrel[0] @ n, vrel[-1] @ n
    ut_before, ut_after = ut(0), ut(-1)
    return {
        "restitution_n": -vn_after / vn_before,
        "restitution_t": -ut_after / ut_before if abs(ut_before) > 0 else float("nan"),
        "contact_time": t_end - t_start,
        "max_overlap": float(overlap.max()),
        "v_after": traj.v[-1].tolist(),
        "omega_after": traj.omega[-1].tolist(),
    }


def hysteresis_pair(p: RunParams, wall: bool) -> dict:
    """k_n, m_eff, r_eff, the disk's mass and δ_lim of the centre class against itself or the wall
    (hysteresis law: the coefficients the decks give it)."""
    d, t = centre_class(p)
    hy = p.hysteresis
    other = p.wall_type if wall else t
    m = float(disk_mass(d, p.density))
    meff, reff = (m, 0.5 * d) if wall else (0.5 * m, 0.25 * d)
    return {"kn": hy["kn"][t - 1][other - 1], "meff": meff, "reff": reff, "m": m,
            "dlim": H.delta_lim(hy["kmax"], hy["phiF"][t - 1][other - 1], reff)}


def collision_analytic(p: RunParams, scene: Scene, speed: float) -> dict:
    s = scene.state
    wall = len(s.radius) == 1
    if p.normal_model == "hysteresis":
        c, K = hysteresis_pair(p, wall), p.hysteresis["kmax"]
        dmax = H.max_overlap(speed, c["kn"], c["meff"], K, c["dlim"])
        return {"restitution_n": H.restitution(speed, c["kn"], c["meff"], K, c["dlim"]), "max_overlap_head_on": dmax,
                "contact_time": H.contact_time(speed, c["kn"], c["meff"], K, c["dlim"], scene.dt)
                if dmax < c["dlim"] else None}
    m = float(s.mass[0])
    meff = m if wall else m / 2
    sd = SpringDashpot(p.kn, meff, gamman_of(p, wall))
    return {"restitution_n": sd.restitution, "contact_time": sd.contact_time, "max_overlap_head_on": sd.max_overlap(speed)}


def static_overlaps(traj: Trajectory, scene: Scene) -> np.ndarray:
    """Overlaps of a column from the floor up (floor contact first), averaged over the second half
    of the run: the slowest modes of a column ring for long, but oscillate about equilibrium.  The
    frames are chosen by step (multiples of `every` from nsteps/2), the same ones in both engines:
    LIGGGHTS dumps no frame at nsteps when `every` does not divide it, the reference does."""
    r = scene.state.radius
    out = []
    late = (traj.steps >= scene.nsteps // 2) & (traj.steps % scene.every == 0)
    for x in traj.x[late]:
        order = np.argsort(x[:, 1])
        ys, rs = x[order, 1], r[order]
        out.append(np.r_[rs[0] - ys[0], rs[:-1] + rs[1:] - np.diff(ys)])
    return np.mean(out, axis=0)


def column_energy(traj: Trajectory, scene: Scene, p: RunParams) -> np.ndarray:
    """Total energy of a vertical column on the floor at each frame: kinetic (translation and
    spin) + gravitational + the normal springs' elastic energy (no tangential load in a column)."""
    s = scene.state
    ke = 0.5 * (s.mass * (traj.v**2).sum(axis=-1)).sum(axis=1) + 0.5 * (s.inertia * traj.omega**2).sum(axis=1)
    pe = scene.gravity * (s.mass * traj.x[..., 1]).sum(axis=1)
    elastic = []
    for x in traj.x:
        order = np.argsort(x[:, 1])
        ys, rs = x[order, 1], s.radius[order]
        ov = np.r_[rs[0] - ys[0], rs[:-1] + rs[1:] - np.diff(ys)]
        elastic.append(0.5 * p.kn * (np.clip(ov, 0, None) ** 2).sum())
    return ke + pe + np.asarray(elastic)


def inertia_factor(traj: Trajectory, scene: Scene) -> float:
    """k = I/(m r^2) from the rolling scene: v_f = v0/(1+k)."""
    v0, vf = scene.state.v[0, 0], traj.v[-1, 0, 0]
    return v0 / vf - 1.0


def swing(traj: Trajectory, scene: Scene) -> dict:
    """Floor overlap of the pressed disk: its largest value, and over the second half of the run the
    extremes, their midpoint (the swing's centre) and the mean period between upward crossings of it."""
    ov = scene.state.radius[0] - traj.x[:, 0, 1]
    late = slice(len(ov) // 2, None)
    hi, lo = float(ov[late].max()), float(ov[late].min())
    mid = 0.5 * (hi + lo)
    t, y = traj.t[late], ov[late] - mid
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0] + 1
    times = np.array([_crossing(t, y, k) for k in up])
    return {"max_overlap": float(ov.max()), "late_max": hi, "min_overlap": lo, "mean_overlap": mid,
            "period": float(np.diff(times).mean()) if len(times) > 1 else float("nan")}
