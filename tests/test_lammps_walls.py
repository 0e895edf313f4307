"""The silo's wall contacts in LAMMPS (block regions, templates/lammps.j2) against the reference DEM and
LIGGGHTS: decks/refdem/wallcheck.py, run here on a few angles with the real engines."""

import pytest

from settings.config import load_config
from decks.params import derive
from decks.refdem import wallcheck as W

from conftest import REPO


@pytest.fixture(scope="module")
def table():
    p = derive(load_config(REPO / "config.yaml", "fast14"), 3.6, 1)
    return W.wallcheck(p, angles=(0.0, 30.0, 60.0))


def test_every_wall_check_holds_in_both_engines(table):
    assert len(table) == 3 * (3 + 4 + 4) + 3
    assert table.holds.all(), table[~table.holds][["scene", "quantity", "lammps_rel_diff", "liggghts_rel_diff"]]


def test_the_normal_law_on_floor_and_side_wall_is_the_reference_to_round_off(table):
    normal = table[table.quantity.isin(["restitution_n", "contact_time", "max_overlap"])]
    walls = normal[~normal.scene.str.startswith("disk-disk")]
    assert (walls.lammps_rel_diff < W.NORMAL_TOL).all() and (normal.liggghts_rel_diff < W.NORMAL_TOL).all()
    assert set(walls.scene.str.split(" ").str[0]) == {"disk-wall", "disk-side-wall"}
    head_on = normal[normal.scene.str.startswith("disk-disk") & normal.scene.str.endswith("angle=0")]
    assert len(head_on) == 3 and (head_on.lammps_rel_diff < W.NORMAL_TOL).all()


def test_lammps_tangential_law_differs_from_liggghts_by_its_known_amount(table):
    """Lever arm r against r − δ/2: a sticking impact's tangential restitution differs by about δ/r; two
    disks sliding through their impact (60°) meet the same cap in both laws."""
    t = table[table.quantity == "restitution_t"]
    assert (t.liggghts_rel_diff < W.NORMAL_TOL).all() and (t.lammps_rel_diff < W.LAMMPS_TANGENTIAL_TOL).all()
    walls, pairs = t[~t.scene.str.startswith("disk-disk")], t[t.scene.str.startswith("disk-disk")].set_index("scene")
    assert (walls.lammps_rel_diff > 1e-4).all()
    assert pairs.lammps_rel_diff.filter(like="angle=30").iloc[0] > 1e-4
    assert pairs.lammps_rel_diff.filter(like="angle=60").iloc[0] < W.NORMAL_TOL
    for name in ("corner", "edge pass"):
        row = table[table.scene.str.startswith(name)].iloc[0]
        assert row.liggghts < W.NORMAL_TOL and 1e-6 < row.lammps < W.LAMMPS_CORNER_TOL_D


def test_the_opening_has_no_side_faces_in_lammps(table):
    """A disk below the bottom's level inside the opening, out of the edge point's reach, stays at rest:
    LAMMPS' bottom is a thin plate, not a block whose side face would push it (decks/geometry.py)."""
    row = table[table.scene.str.startswith("below the edge")].iloc[0]
    assert row.lammps == 0.0 and row.liggghts == 0.0 and row.holds
