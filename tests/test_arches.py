"""postproc.frames.arches: the blocking arch of hand-built configurations whose answers are known, of the
real jams of tests/data/tiny_run, and the CLI on a hand-written dump."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from postproc.frames.arches import (ArchInputError, Silo, arch_angles, check_frame, contact_neighbours, dump_arches,
                             find_arch, frame_arrays, load_params, main, panel_contact)
from runfiles.parsers import iter_dump_frames

from conftest import REPO, TINY_RUN

R = 0.5                 # the hand-built disks' radius [cm]
CHORD = 2 * R - 1e-3    # centre distance of two touching disks (an overlap of 1e-3 cm)
Y_FLOOR = R - 1e-3      # centre height of a disk on the bottom
PARAMS = {"n": 0, "d_ave": 1.0, "d_min": 0.9, "d_max": 1.1, "width": 12.0, "hole": 2.8, "wall_height": 20.0,
          "gravity": 981.0, "jam_c": 8.0}
V_JAM = math.sqrt(981.0 * 1.0) / 8.0


def silo(**kw):
    return Silo.from_params({**PARAMS, **kw})


def circle_arch(delta_deg=36.0):
    """Five equal disks on a circle, neighbours touching, arcs of delta_deg between them, the two end
    disks on the bottom beside the opening.  Returns (xy, rho, yc)."""
    d = math.radians(delta_deg)
    rho = CHORD / (2 * math.sin(d / 2))
    phis = math.pi / 2 + d * np.array([2, 1, 0, -1, -2])
    yc = Y_FLOOR - rho * math.sin(phis[0])
    return np.c_[rho * np.cos(phis), yc + rho * np.sin(phis)], rho, yc


def floor_row(x_start, x_stop, step):
    """Touching disks on the bottom from x_start towards x_stop (not beyond it)."""
    xs = np.arange(x_start, x_stop, step)
    return np.c_[xs, np.full(len(xs), Y_FLOOR)]


def with_surroundings(arch_xy):
    """The arch, rows of touching disks on the bottom out to the side walls from its feet, and a disk
    resting on top of each arch disk (radially out from the arch's middle): none of them in the arch."""
    left = floor_row(arch_xy[0, 0] - CHORD, -6.0 + R, -CHORD)
    right = floor_row(arch_xy[-1, 0] + CHORD, 6.0 - R, CHORD)
    mid = np.array([0.0, arch_xy[:, 1].min() - 1.0])
    out = arch_xy[1:-1] - mid
    above = arch_xy[1:-1] + CHORD * out / np.linalg.norm(out, axis=1)[:, None]
    return np.vstack([arch_xy, left, right, above])


def shuffled(xy, seed=1):
    """(xy, radius, ids) with the disks in a random order and ids 101, 102, ... in the original order."""
    ids = 101 + np.arange(len(xy))
    perm = np.random.default_rng(seed).permutation(len(xy))
    return xy[perm], np.full(len(xy), R), ids[perm]


# ---- hand-built arches --------------------------------------------------------------------------

def test_symmetric_five_disk_arch():
    arch_xy, rho, yc = circle_arch(36.0)
    xy, r, ids = shuffled(with_surroundings(arch_xy))
    a = find_arch(xy, r, ids, silo())
    assert a.ids == (101, 102, 103, 104, 105) and a.n_disks == 5 and not a.reason
    # an inscribed regular polygon: the angle at each vertex, towards the circle's centre (below), is 180° - arc
    assert a.angles == pytest.approx([144.0, 144.0, 144.0], abs=1e-9)
    assert a.max_angle == pytest.approx(144.0) and a.convex is True
    span = 2 * rho * math.cos(math.radians(18.0))  # end disks at 18° and 162°
    assert a.span == pytest.approx(span, rel=1e-12)
    assert a.height == pytest.approx(yc + rho, rel=1e-12)
    assert a.aspect == pytest.approx((yc + rho) / (rho * math.cos(math.radians(18.0))), rel=1e-12)
    # by hand: rho = 0.999 / (2 sin 18°) = 1.616416, height = 1.615916, half-span = 1.537303
    assert (a.span, a.height, a.aspect) == pytest.approx((3.074606, 1.615916, 1.051137), abs=2e-6)


def test_arch_is_mirror_symmetric():
    arch_xy, _, _ = circle_arch(30.0)
    xy, r, ids = shuffled(with_surroundings(arch_xy))
    a = find_arch(xy, r, ids, silo())
    b = find_arch(xy * [-1, 1], r, ids, silo())
    assert a.n_disks == 5 and b.ids == a.ids[::-1] and b.angles == pytest.approx(a.angles[::-1])


def test_loose_disk_on_the_edge_below_the_arch_is_not_part_of_it():
    """With a narrow opening, a disk resting on the left edge under the arch (touching no other disk) is the
    support nearest the opening: the walk goes from it along the bottom to the next support, the arch's foot."""
    arch_xy, _, _ = circle_arch(36.0)
    loose = np.array([[-0.45, 0.44]])  # on the corner (-0.5, 0): 0.443 cm from it, clear of the arch disks
    xy = np.vstack([with_surroundings(arch_xy), loose])
    r = np.full(len(xy), R)
    r[-1] = 0.45
    ids = 101 + np.arange(len(xy))
    s = silo(hole=1.0)
    assert panel_contact(xy, r, s.panels()[0], s.tol)[0][-1]
    assert not contact_neighbours(xy, r, s.tol)[-1]
    a = find_arch(xy, r, ids, s)
    assert a.ids == (101, 102, 103, 104, 105) and a.angles == pytest.approx([144.0] * 3)


def test_disk_hanging_under_the_arch_is_cut_out():
    """A disk touching only the top arch disk, from below: the walk goes into it and back (a dead end)."""
    arch_xy, _, _ = circle_arch(36.0)
    hanging = arch_xy[2] - [0.0, CHORD]
    xy = np.vstack([with_surroundings(arch_xy), hanging])
    s = silo()
    nb = contact_neighbours(xy, np.full(len(xy), R), s.tol)
    assert nb[-1] == [2]
    xy, r, ids = shuffled(xy, seed=5)
    a = find_arch(xy, r, ids, s)
    assert a.ids == (101, 102, 103, 104, 105) and a.angles == pytest.approx([144.0] * 3)


def kinked_arch():
    """Five disks, the middle one pushed down between its neighbours (which do not touch each other)."""
    a, y1 = 0.9, 1.2
    h = math.sqrt(CHORD**2 - a**2)          # the middle disk sits h below its neighbours
    dy = y1 - Y_FLOOR
    dx = math.sqrt(CHORD**2 - dy**2)        # the feet touch the outer disks and the bottom
    xy = np.array([[-a - dx, Y_FLOOR], [-a, y1], [0.0, y1 - h], [a, y1], [a + dx, Y_FLOOR]])
    return xy, a, h, dx, dy


def test_non_convex_arch():
    arch_xy, a, h, dx, dy = kinked_arch()
    xy, r, ids = shuffled(with_surroundings(arch_xy), seed=3)  # with a disk on top of the middle one
    arch = find_arch(xy, r, ids, silo())
    assert arch.ids == (101, 102, 103, 104, 105)
    alpha, beta = math.degrees(math.atan2(dy, dx)), math.degrees(math.atan2(h, a))
    # below the arch: 180° + 2β at the pushed-down disk; 180° - α - β at its neighbours
    assert arch.angles == pytest.approx([180 - alpha - beta, 180 + 2 * beta, 180 - alpha - beta], abs=1e-9)
    assert arch.angles[1] == pytest.approx(231.45, abs=0.01)  # β = atan(0.4336 / 0.9) = 25.72°
    assert arch.max_angle == pytest.approx(180 + 2 * beta) and arch.convex is False
    assert arch.span == pytest.approx(2 * (a + dx)) and arch.height == pytest.approx(1.2)


def test_angles_of_a_straight_chain_and_of_a_v():
    flat = np.array([[-1.0, 1.0], [0.0, 1.0], [1.0, 1.0]])
    assert arch_angles(flat) == pytest.approx([180.0])
    assert arch_angles(flat + [[0, 0], [0, 1], [0, 0]]) == pytest.approx([90.0])    # a roof: open below
    assert arch_angles(flat - [[0, 0], [0, 1], [0, 0]]) == pytest.approx([270.0])   # a V: a defect


def open_hole_rows(x_inner):
    """Rows of touching disks on the bottom from the side walls in to |x| = x_inner."""
    left = floor_row(-6.0 + R, -x_inner + 1e-9, CHORD)
    return np.vstack([left, left * [-1, 1]])


@pytest.mark.parametrize("case", ["rows to the walls", "rows to the edges", "short rows", "empty left"])
def test_frame_without_an_arch(case):
    floating = np.c_[np.linspace(-4, 4, 9), np.full(9, 10.0)]  # far above, touching nothing
    if case == "rows to the walls":
        xy, why = np.vstack([open_hole_rows(2.5), floating]), "side wall"
    elif case == "rows to the edges":  # disks on both edges, nothing over the opening
        xy, why = np.vstack([open_hole_rows(1.4 - 0.3), floating]), "side wall"
    elif case == "short rows":  # three disks on each side, touching each other, not the walls
        rows = floor_row(-2.0, -2.0 - 3 * CHORD + 1e-9, -CHORD)
        xy, why = np.vstack([rows, rows * [-1, 1], floating]), "runs along the left bottom past its last disk"
    else:
        xy, why = np.vstack([open_hole_rows(2.5)[open_hole_rows(2.5)[:, 0] > 0], floating]), "no disk rests on the left"
    xy, r, ids = shuffled(xy)
    a = find_arch(xy, r, ids, silo())
    assert a.n_disks == 0 and a.ids == () and a.span is None and a.convex is None
    assert why in a.reason
    assert a.to_dict()["reason"] == a.reason and a.to_dict()["n_disks"] == 0


# ---- refused frames -----------------------------------------------------------------------------

def frame_inputs():
    arch_xy, _, _ = circle_arch(36.0)
    xy, r, ids = shuffled(with_surroundings(arch_xy))
    return xy, r, np.zeros_like(xy), ids


def test_not_jammed_frame_is_refused():
    xy, r, v, ids = frame_inputs()
    s = silo(n=len(xy))
    check_frame(xy, r, v + 0.99 * V_JAM / math.sqrt(2), ids, s, "jams.dump", 3)  # below the bound: fine
    v[4] = [0.0, -1.5 * V_JAM]
    with pytest.raises(ArchInputError, match=rf"jams.dump: frame 3 \(timestep 70\) is not jammed: disk id {ids[4]} "
                                             rf"moves at {1.5 * V_JAM:.4g} cm/s, faster than the jam test's v_0/c = 3.915"):
        check_frame(xy, r, v, ids, s, "jams.dump", 3, timestep=70)


@pytest.mark.parametrize("change, message", [
    ("count", r"frame 0 \(timestep 10\) has 14 atoms, the params' n is 15: the dump does not match its params"),
    ("radius", r"frame 0 \(timestep 10\): radius 0.6 cm of disk id \d+ is outside \[d_min/2, d_max/2\] = \[0.45, 0.55\] cm"),
    ("wall", r"frame 0 \(timestep 10\): disk id \d+ at \(6.5, 3\) cm is outside the silo"),
    ("below", r"frame 0 \(timestep 10\): disk id \d+ at \(-3, -0.2\) cm is outside the silo"),
])
def test_mismatched_dump_is_refused(tmp_path, change, message):
    xy, r, v, ids = frame_inputs()
    n = len(xy)
    if change == "radius":
        r = r.copy()
        r[7] = 0.6
    elif change == "wall":
        xy = xy.copy()
        xy[7] = [6.5, 3.0]
    elif change == "below":
        xy = xy.copy()
        xy[7] = [-3.0, -0.2]
    else:
        n += 1
    dump, params = write_run(tmp_path, [(xy, r, v, ids)], n=n)
    with pytest.raises(ArchInputError, match=str(dump).replace("\\", "\\\\") + ": " + message):
        dump_arches(dump, load_params(params), params_path=params)


def test_params_missing_keys_are_refused(tmp_path):
    with pytest.raises(ArchInputError, match=r"p.json: missing key\(s\) hole, jam_c: not a run's params.json"):
        Silo.from_params({k: v for k, v in PARAMS.items() if k not in ("hole", "jam_c")}, "p.json")


# ---- the CLI on hand-written files --------------------------------------------------------------

def write_run(tmp_path, frames, n=None):
    """jams.dump (LIGGGHTS custom dump, the deck's columns) and params.json of the frames (xy, r, v, ids)."""
    lines = []
    for k, (xy, r, v, ids) in enumerate(frames):
        lines += ["ITEM: TIMESTEP", str(10 * (k + 1)), "ITEM: NUMBER OF ATOMS", str(len(xy)),
                  "ITEM: BOX BOUNDS ff ff pp", "-8 8", "-4 22", "-1 1", "ITEM: ATOMS id type radius x y vx vy omegaz"]
        lines += [" ".join([str(int(i)), "1"] + [repr(float(c)) for c in (ri, x, y, vx, vy)] + ["0"])
                  for i, ri, (x, y), (vx, vy) in zip(ids, r, xy, v)]
    dump = tmp_path / "jams.dump"
    dump.write_text("\n".join(lines) + "\n")
    params = tmp_path / "params.json"
    params.write_text(json.dumps({**PARAMS, "n": len(frames[0][0]) if n is None else n}))
    return dump, params


def cli_frames():
    xy, r, v, ids = frame_inputs()
    rows = open_hole_rows(2.5)
    pad = np.c_[np.linspace(-4, 4, len(xy) - len(rows)), np.full(len(xy) - len(rows), 10.0)]
    return [(xy, r, v, ids), (np.vstack([rows, pad]), r, v, ids)]


def test_cli_json(tmp_path, capsys):
    dump, params = write_run(tmp_path, cli_frames())
    assert main(["--dump", str(dump), "--params", str(params), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [o["frame"] for o in out] == [0, 1] and [o["timestep"] for o in out] == [10, 20]
    keys = {"frame", "n_disks", "ids", "span", "height", "aspect", "angles", "max_angle", "convex"}
    assert keys <= set(out[0]) and "reason" not in out[0]
    assert out[0]["n_disks"] == 5 and out[0]["ids"] == [101, 102, 103, 104, 105] and out[0]["convex"] is True
    assert out[0]["angles"] == pytest.approx([144.0] * 3) and out[0]["span"] == pytest.approx(3.074606, abs=2e-6)
    assert out[1]["n_disks"] == 0 and out[1]["ids"] == [] and out[1]["span"] is None and "side wall" in out[1]["reason"]
    # one frame; the params' folder instead of the file; the readable table
    assert main(["--dump", str(dump), "--params", str(tmp_path), "--frame", "1", "--json"]) == 0
    one = json.loads(capsys.readouterr().out)
    assert len(one) == 1 and one[0]["frame"] == 1 and one[0]["n_disks"] == 0
    assert main(["--dump", str(dump), "--params", str(params)]) == 0
    table = capsys.readouterr().out
    assert "101 102 103 104 105" in table and "2 frames, 1 with an arch, 1 convex" in table


def test_cli_errors(tmp_path, capsys):
    frames = cli_frames()
    xy, r, v, ids = frames[1]
    v = v.copy()
    v[0] = [V_JAM * 2, 0.0]
    dump, params = write_run(tmp_path, [frames[0], (xy, r, v, ids)])
    assert main(["--dump", str(dump), "--params", str(params), "--json"]) == 1
    err = capsys.readouterr().err
    assert f"error: {dump}: frame 1 (timestep 20) is not jammed" in err
    assert main(["--dump", str(dump), "--params", str(params), "--frame", "0", "--json"]) == 0  # frame 0 is fine
    capsys.readouterr()
    assert main(["--dump", str(dump), "--params", str(params), "--frame", "5"]) == 1
    assert "no frame 5: the dump has 2 frames" in capsys.readouterr().err
    assert main(["--dump", str(dump), "--params", str(tmp_path / "nope.json")]) == 1
    assert "nope.json: file does not exist" in capsys.readouterr().err


def test_cli_module_entry_point(tmp_path):
    dump, params = write_run(tmp_path, cli_frames()[:1])
    out = subprocess.run([sys.executable, "-m", "postproc.frames.arches", "--dump", str(dump), "--params", str(params),
                          "--json"], cwd=REPO, capture_output=True, text=True, check=True)
    assert json.loads(out.stdout)[0]["ids"] == [101, 102, 103, 104, 105]


# ---- real jams ----------------------------------------------------------------------------------

def real_frames():
    for k, f in enumerate(iter_dump_frames(TINY_RUN / "jams.dump")):
        yield k, frame_arrays(f, TINY_RUN / "jams.dump", k)


def test_contacts_against_all_pairs_on_a_real_frame():
    s = Silo.from_params(load_params(TINY_RUN))
    _, (xy, r, _, _) = next(real_frames())
    nbrs = contact_neighbours(xy, r, s.tol)
    d = np.linalg.norm(xy[:, None] - xy[None], axis=2)
    touch = (d < r[:, None] + r[None] + s.tol) & ~np.eye(len(xy), dtype=bool)
    assert [sorted(n) for n in nbrs] == [list(np.flatnonzero(row)) for row in touch]


def test_arches_of_real_jams():
    """tiny_run (R = 2.8): every jam has an arch of touching disks from the left bottom to the right
    bottom, 3-8 disks, found the same from either side."""
    s = Silo.from_params(load_params(TINY_RUN))
    rows = dump_arches(TINY_RUN / "jams.dump", load_params(TINY_RUN))
    assert len(rows) == 5 and all(3 <= r["n_disks"] <= 8 for r in rows)
    for (k, (xy, r, _, ids)), row in zip(real_frames(), rows):
        at = {int(i): n for n, i in enumerate(ids)}
        chain = [at[i] for i in row["ids"]]
        nbrs = contact_neighbours(xy, r, s.tol)
        assert all(b in nbrs[a] for a, b in zip(chain, chain[1:]))
        on_left = panel_contact(xy, r, s.panels()[0], s.tol)[0]
        on_right = panel_contact(xy, r, s.panels()[1], s.tol)[0]
        assert on_left[chain[0]] and on_right[chain[-1]]
        assert not on_left[chain[1:]].any() and not on_right[chain[:-1]].any()
        assert xy[chain[0], 0] < -s.hole / 2 + s.d_max / 2 and xy[chain[-1], 0] > s.hole / 2 - s.d_max / 2
        assert row["span"] > s.hole - s.d_max and 0 < row["height"] < 3 * s.hole
        assert row["convex"] == (row["max_angle"] <= 180.0)
        mirrored = find_arch(xy * [-1, 1], r, ids, s)
        assert list(mirrored.ids) == row["ids"][::-1]
    # frame 0 of tiny_run, looked at by hand: 8 disks bowing up to 1.32 cm; frame 1 has a defect
    assert rows[0]["ids"] == [8, 19, 56, 68, 76, 65, 36, 12] and rows[0]["convex"]
    assert rows[1]["n_disks"] == 7 and rows[1]["max_angle"] == pytest.approx(202.2, abs=0.1)
