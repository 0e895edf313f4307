"""The blocking arch of each jammed configuration: its disks, span, height, aspect ratio and angles.

    python -m postproc.frames.arches --dump RUN/jams.dump --params RUN/params.json [--frame K] [--json]

Geometry (decks/geometry.py): y up, the bottom at y = 0, the side walls at x = ±D/2, the opening
|x| < d_h/2 in the bottom; its edges (-d_h/2, 0) and (d_h/2, 0) are the inner ends of the two
bottom panels.  Lengths are cm.

Contacts.  Two disks touch when their centres are closer than the sum of their radii plus
CONTACT_TOL_D d_ave (5e-5 cm for the paper's disks); a disk touches a wall panel when its centre
is closer than its radius plus the same tolerance to the nearest point of the panel (so a disk
resting on an edge of the opening touches that panel at its end point, the corner).  In a jammed
frame most contacts overlap by 1e-3 to 1e-1 d (fast14 jams at R = 3.4: about 1 % of the pairs closer
than 1e-3 d lie within ±1e-4 d of touching); the tolerance only absorbs the dump's 6-digit rounding
(at most 1e-5 cm on a centre distance for |x|, |y| < 10 cm).

The arch.  Left supports are the disks touching the left bottom panel (its corner included),
right supports those touching the right one.  The arch is the lowest contact chain across the
opening: the part, between a left and a right support, of the boundary of the void region that
the opening opens into (the face of the contact network plus the bottom that contains the hole).
It is found by walking that boundary from below with the void on the right hand:

  1. start at the left support whose contact with the bottom is nearest the opening, coming from
     the bottom (the direction of that contact point);
  2. at each disk, turn counter-clockwise from the direction back to where the walk came from and
     take the first contact met (a planar face traversal: the swept sector is void); the bottom
     under a left support counts as a contact there, and taking it moves the walk along the bottom
     to the next left support further from the opening;
  3. a left support reached restarts the chain there (the void reaches the bottom behind it); a
     loop (a disk met again: a dead end or a pocket) is cut out of the chain; the walk stops at
     the first right support reached.

The disks passed from the last left support to the first right support form the arch, ordered
from left to right.  No disk above it can fall through the opening without crossing it: it is
a contact path from the left bottom to the right bottom, and every other disk of the network lies
above it or outside the void.  The walk is mirror symmetric: walked from the right it finds the
same disks.  There is no arch (n_disks 0, with a reason) when a bottom has no disk on it, or when
the walk reaches a side wall, runs out of left supports or closes on itself before reaching the
right: then the void over the opening is not closed by contacts.

Measures (after Garcimartín, Zuriguel, Pugnaloni & Janda, "Shape of jamming arches in
two-dimensional deposits", PRE 82, 031306 (2010): arch size, span, aspect ratio; and Lozano,
Lumay, Zuriguel, Hidalgo & Garcimartín, "Breaking arches with vibrations: the role of defects",
PRL 109, 068001 (2012): the largest angle, > 180° a defect):

- `n_disks`, `ids`: the disks of the arch, the dump's atom ids, from left to right;
- `span`: the horizontal distance between the centres of the two end disks [cm];
- `height`: the highest centre of an arch disk above the bottom (y = 0) [cm];
- `aspect`: height / (span / 2) (None for a one-disk arch, span 0);
- `angles`: at each inner disk, the angle [degrees] between the centres of its two arch neighbours,
  measured on the side of the opening (below the arch): counter-clockwise from the direction of
  the left neighbour to that of the right one.  A smooth arch bowing upwards has every angle
  below 180° (equal disks on a circle: 180° minus the arc between neighbours); an inner disk
  pushed down, a convexity defect, has one above 180°;
- `max_angle` (None with fewer than 3 disks), `convex`: every angle ≤ 180°.

Frames are checked against their params: the atom count n, radii in [d_min/2, d_max/2], centres
inside the silo; and the jam: no disk faster than the jam test's bound v_0/c, v_0 = g t_0,
t_0 = sqrt(d_ave/g), c = protocol.jam_c (with a relative SPEED_RTOL for the dump's rounding).
A frame that fails raises `ArchInputError` naming the file and the frame.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from runfiles.parsers import ParseError, iter_dump_frames
from runfiles.silo import silo_panels

CONTACT_TOL_D = 1e-4  # contact tolerance, in d_ave: above the dump's rounding, far below the contacts' overlaps
SPEED_RTOL = 1e-5     # relative tolerance of the jam test's speed bound (the dump's 6 significant digits)
SIZE_RTOL = 1e-5      # relative tolerance of the radius bounds (same)
REQUIRED_COLUMNS = ("id", "radius", "x", "y", "vx", "vy")
PARAM_KEYS = ("n", "d_ave", "d_min", "d_max", "width", "hole", "wall_height", "gravity", "jam_c")


class ArchInputError(ParseError):
    """A dump or params file that cannot be analysed: mismatched, incomplete, or not jammed."""


@dataclass(frozen=True)
class Silo:
    """What the arch analysis needs of a run's params (cgs; y up, the bottom at y = 0)."""

    width: float
    hole: float
    wall_height: float
    d_ave: float
    d_min: float
    d_max: float
    n: int
    v_jam: float  # v_0 / c

    @classmethod
    def from_params(cls, params: dict, path="params") -> "Silo":
        missing = [k for k in PARAM_KEYS if k not in params]
        if missing:
            raise ArchInputError(path, None, f"missing key(s) {', '.join(missing)}: not a run's params.json")
        g, d_ave = float(params["gravity"]), float(params["d_ave"])
        v0 = g * math.sqrt(d_ave / g)
        return cls(width=float(params["width"]), hole=float(params["hole"]), wall_height=float(params["wall_height"]),
                   d_ave=d_ave, d_min=float(params["d_min"]), d_max=float(params["d_max"]), n=int(params["n"]),
                   v_jam=v0 / float(params["jam_c"]))

    @property
    def tol(self) -> float:
        return CONTACT_TOL_D * self.d_ave

    def panels(self):
        """(left bottom, right bottom, left side, right side) panels (x0, y0, x1, y1)."""
        return silo_panels(self.width, self.hole, self.wall_height)


@dataclass(frozen=True)
class Arch:
    """The blocking arch of one configuration; `ids` empty and `reason` set when there is none."""

    ids: tuple
    span: float | None
    height: float | None
    aspect: float | None
    angles: tuple
    max_angle: float | None
    convex: bool | None
    reason: str = ""

    @property
    def n_disks(self) -> int:
        return len(self.ids)

    def to_dict(self) -> dict:
        d = {"n_disks": self.n_disks, "ids": list(self.ids), "span": self.span, "height": self.height,
             "aspect": self.aspect, "angles": list(self.angles), "max_angle": self.max_angle, "convex": self.convex}
        if self.reason:
            d["reason"] = self.reason
        return d


def no_arch(reason: str) -> Arch:
    return Arch(ids=(), span=None, height=None, aspect=None, angles=(), max_angle=None, convex=None, reason=reason)


# ---- geometry -------------------------------------------------------------------------------

def contact_neighbours(xy: np.ndarray, radius: np.ndarray, tol: float) -> list[list[int]]:
    """Per disk, the indices of the disks it touches: |x_i - x_j| < r_i + r_j + tol."""
    if len(xy) < 2:
        return [[] for _ in range(len(xy))]
    pairs = cKDTree(xy).query_pairs(2.0 * float(radius.max()) + tol, output_type="ndarray")
    nbrs = [[] for _ in range(len(xy))]
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        touch = np.linalg.norm(xy[i] - xy[j], axis=1) < radius[i] + radius[j] + tol
        for a, b in zip(i[touch], j[touch]):
            nbrs[a].append(int(b))
            nbrs[b].append(int(a))
    return nbrs


def panel_contact(xy: np.ndarray, radius: np.ndarray, panel, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """(touching mask, nearest point of the panel) of every disk and one panel (x0, y0, x1, y1)."""
    x0, y0, x1, y1 = panel
    a, ab = np.array([x0, y0]), np.array([x1 - x0, y1 - y0])
    t = np.clip(((xy - a) @ ab) / (ab @ ab), 0.0, 1.0)
    point = a + t[:, None] * ab
    return np.linalg.norm(xy - point, axis=1) < radius + tol, point


def _direction(v) -> float:
    return math.atan2(v[1], v[0]) % (2.0 * math.pi)


def arch_angles(xy: np.ndarray) -> np.ndarray:
    """The angle [deg] at each inner point of a chain ordered left to right, between the directions to its
    two neighbours, counter-clockwise from the left one: the side of the opening (below the chain)."""
    if len(xy) < 3:
        return np.zeros(0)
    back = xy[:-2] - xy[1:-1]
    fwd = xy[2:] - xy[1:-1]
    a = np.arctan2(fwd[:, 1], fwd[:, 0]) - np.arctan2(back[:, 1], back[:, 0])
    return np.degrees(np.mod(a, 2.0 * np.pi))


def arch_measures(xy: np.ndarray, ids) -> Arch:
    """Span, height, aspect ratio and angles of a chain of disk centres ordered left to right."""
    xy = np.asarray(xy, dtype=float)
    span = float(abs(xy[-1, 0] - xy[0, 0]))
    height = float(xy[:, 1].max())
    angles = arch_angles(xy)
    max_angle = float(angles.max()) if len(angles) else None
    return Arch(ids=tuple(int(i) for i in ids), span=span, height=height,
                aspect=height / (0.5 * span) if span > 0 else None,
                angles=tuple(float(a) for a in angles), max_angle=max_angle,
                convex=bool((angles <= 180.0).all()))


def find_arch(xy, radius, ids, silo: Silo) -> Arch:
    """The lowest contact chain across the opening (module docstring), measured; or `no_arch(reason)`."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    radius = np.asarray(radius, dtype=float)
    ids = np.asarray(ids)
    tol = silo.tol
    left_panel, right_panel, left_side, right_side = silo.panels()
    on_left, left_point = panel_contact(xy, radius, left_panel, tol)
    on_right, _ = panel_contact(xy, radius, right_panel, tol)
    on_side = panel_contact(xy, radius, left_side, tol)[0] | panel_contact(xy, radius, right_side, tol)[0]
    if not on_left.any():
        return no_arch("no disk rests on the left bottom panel")
    if not on_right.any():
        return no_arch("no disk rests on the right bottom panel")
    # left supports ordered along the bottom from the opening's edge outwards (by contact point, then distance)
    gap = np.hypot(*(xy - left_point).T) - radius
    supports = sorted(np.flatnonzero(on_left), key=lambda k: (-left_point[k, 0], gap[k]))
    rank = {int(k): n for n, k in enumerate(supports)}
    nbrs = contact_neighbours(xy, radius, tol)
    floor = -1  # the bottom, as a pseudo-neighbour of a left support

    cur = int(supports[0])
    back = _direction(left_point[cur] - xy[cur])
    chain = [cur]
    seen = set()
    for _ in range(2 * sum(map(len, nbrs)) + 2 * len(supports) + 2):
        if on_right[cur]:
            return arch_measures(xy[chain], ids[chain])
        if on_side[cur]:
            return no_arch(f"the lowest contacts from the left bottom reach a side wall at disk id {int(ids[cur])} "
                           "without bridging the opening")
        options = [(nb, _direction(xy[nb] - xy[cur])) for nb in nbrs[cur]]
        if on_left[cur]:
            options.append((floor, _direction(left_point[cur] - xy[cur])))
        # first contact counter-clockwise from the way back (that one last, a full turn)
        nxt, _ = min(options, key=lambda o: (o[1] - back) % (2.0 * math.pi) or 2.0 * math.pi)
        step = (cur, nxt)
        if step in seen:
            return no_arch(f"the lowest contacts from the left bottom close on themselves (at disk id {int(ids[cur])}) "
                           "without reaching the right bottom: nothing bridges the opening")
        seen.add(step)
        if nxt == floor:
            following = rank[cur] + 1
            if following >= len(supports):
                return no_arch("the void over the opening runs along the left bottom past its last disk")
            cur = int(supports[following])
            back = _direction(left_point[cur] - xy[cur])
            chain = [cur]
            continue
        back = _direction(xy[cur] - xy[nxt])
        cur = nxt
        if on_left[cur]:
            chain = [cur]
        elif cur in chain:
            del chain[chain.index(cur) + 1:]
        else:
            chain.append(cur)
    return no_arch("the walk along the lowest contacts did not end (a bug: please report the frame)")


# ---- frames ---------------------------------------------------------------------------------

def check_frame(xy, radius, velocity, ids, silo: Silo, path, frame: int, timestep: int | None = None) -> None:
    """Refuse a frame that does not match its params (count, radii, positions) or is not jammed."""
    where = f"frame {frame}" + (f" (timestep {timestep})" if timestep is not None else "")
    xy, radius, velocity = (np.asarray(a, dtype=float) for a in (xy, radius, velocity))
    ids = np.asarray(ids)
    if len(xy) != silo.n:
        raise ArchInputError(path, None, f"{where} has {len(xy)} atoms, the params' n is {silo.n}: "
                                         "the dump does not match its params")
    lo, hi = 0.5 * silo.d_min * (1 - SIZE_RTOL), 0.5 * silo.d_max * (1 + SIZE_RTOL)
    bad = np.flatnonzero((radius < lo) | (radius > hi))
    if len(bad):
        k = bad[0]
        raise ArchInputError(path, None, f"{where}: radius {radius[k]:g} cm of disk id {int(ids[k])} is outside "
                                         f"[d_min/2, d_max/2] = [{0.5 * silo.d_min:g}, {0.5 * silo.d_max:g}] cm "
                                         f"({len(bad)} disks): the dump does not match its params")
    x, y, tol = xy[:, 0], xy[:, 1], silo.tol
    outside = ((np.abs(x) > 0.5 * silo.width + tol) | (y > silo.wall_height + tol)
               | ((y < -tol) & (np.abs(x) >= 0.5 * silo.hole)) | (y < -silo.d_max))
    bad = np.flatnonzero(outside)
    if len(bad):
        k = bad[0]
        raise ArchInputError(path, None, f"{where}: disk id {int(ids[k])} at ({x[k]:g}, {y[k]:g}) cm is outside the silo "
                                         f"(|x| <= {0.5 * silo.width:g}, 0 <= y <= {silo.wall_height:g}, below the bottom "
                                         f"only in the opening |x| < {0.5 * silo.hole:g}) ({len(bad)} disks): "
                                         "the dump does not match its params")
    speed = np.linalg.norm(velocity, axis=1)
    k = int(np.argmax(speed)) if len(speed) else 0
    if len(speed) and speed[k] > silo.v_jam * (1 + SPEED_RTOL):
        raise ArchInputError(path, None, f"{where} is not jammed: disk id {int(ids[k])} moves at {speed[k]:.4g} cm/s, "
                                         f"faster than the jam test's v_0/c = {silo.v_jam:.4g} cm/s")


def frame_arrays(frame, path, index: int):
    """(xy, radius, velocity, ids) of a DumpFrame; a missing column is an error."""
    missing = [c for c in REQUIRED_COLUMNS if c not in frame.columns]
    if missing:
        raise ArchInputError(path, None, f"frame {index} (timestep {frame.timestep}) lacks column(s) "
                                         f"{', '.join(missing)} (needs {' '.join(REQUIRED_COLUMNS)})")
    vel = [frame["vx"], frame["vy"]] + ([frame["vz"]] if "vz" in frame.columns else [])
    return np.c_[frame["x"], frame["y"]], frame["radius"], np.column_stack(vel), frame["id"]


def load_params(path) -> dict:
    """A params.json file, or the params.json of a run or deck folder."""
    path = Path(path)
    if path.is_dir():
        path = path / "params.json"
    try:
        with open(path, encoding="utf-8") as fh:
            params = json.load(fh)
    except FileNotFoundError:
        raise ParseError(path, None, "file does not exist") from None
    except json.JSONDecodeError as exc:
        raise ParseError(path, exc.lineno, f"invalid JSON: {exc.msg}") from None
    if not isinstance(params, dict):
        raise ArchInputError(path, None, "not a JSON object: not a run's params.json")
    return params


def dump_arches(dump, params: dict, frame: int | None = None, params_path="params") -> list[dict]:
    """One dict per frame of `dump` (or only frame `frame`, counted from 0): 'frame', 'timestep' and the
    arch's measures (Arch.to_dict)."""
    silo = Silo.from_params(params, params_path)
    out = []
    count = 0
    for k, f in enumerate(iter_dump_frames(dump)):
        count += 1
        if frame is not None and k != frame:
            continue
        xy, r, v, ids = frame_arrays(f, dump, k)
        check_frame(xy, r, v, ids, silo, dump, k, f.timestep)
        out.append({"frame": k, "timestep": int(f.timestep), **find_arch(xy, r, ids, silo).to_dict()})
        if frame is not None:
            break
    if frame is not None and not out:
        raise ArchInputError(dump, None, f"no frame {frame}: the dump has {count} frames (counted from 0)")
    return out


def _fmt(v, spec=".3f"):
    return "-" if v is None else format(v, spec)


def text_table(rows: list[dict]) -> str:
    lines = [f"{'frame':>5} {'n':>3} {'span':>7} {'height':>7} {'aspect':>6} {'max_ang':>7} convex  ids / reason"]
    for r in rows:
        tail = " ".join(map(str, r["ids"])) if r["n_disks"] else r.get("reason", "")
        convex = "-" if r["convex"] is None else ("yes" if r["convex"] else "no")
        lines.append(f"{r['frame']:>5} {r['n_disks']:>3} {_fmt(r['span']):>7} {_fmt(r['height']):>7} "
                     f"{_fmt(r['aspect'], '.2f'):>6} {_fmt(r['max_angle'], '.1f'):>7} {convex:>6}  {tail}")
    found = [r for r in rows if r["n_disks"]]
    if rows:
        lines.append(f"{len(rows)} frames, {len(found)} with an arch"
                     + (f", {sum(r['convex'] for r in found)} convex" if found else ""))
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dump", required=True, help="a run's jams.dump (LIGGGHTS custom dump: id radius x y vx vy ...)")
    ap.add_argument("--params", required=True, help="the run's params.json (or its folder)")
    ap.add_argument("--frame", type=int, help="only this frame (counted from 0 in the file)")
    ap.add_argument("--json", action="store_true", help="print a JSON list, one object per frame")
    args = ap.parse_args(argv)
    try:
        rows = dump_arches(args.dump, load_params(args.params), args.frame, args.params)
    except ParseError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(rows, indent=1) if args.json else text_table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
