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
    assert len(table) == 2 * (3 + 4 + 4) + 1
    assert table.holds.all(), table[~table.holds][["scene", "quantity", "lammps_rel_diff", "liggghts_rel_diff"]]


def test_the_normal_law_on_floor_and_side_wall_is_the_reference_to_round_off(table):
    normal = table[table.quantity.isin(["restitution_n", "contact_time", "max_overlap"])]
    assert (normal.lammps_rel_diff < W.NORMAL_TOL).all() and (normal.liggghts_rel_diff < W.NORMAL_TOL).all()
    assert set(normal.scene.str.split(" ").str[0]) == {"disk-wall", "disk-side-wall"}


def test_lammps_tangential_law_differs_from_liggghts_by_its_known_amount(table):
    """Lever arm r against r − δ/2: a sticking impact's tangential restitution differs by about δ/r."""
    t = table[table.quantity == "restitution_t"]
    assert (t.liggghts_rel_diff < W.NORMAL_TOL).all()
    assert ((t.lammps_rel_diff > 1e-4) & (t.lammps_rel_diff < W.LAMMPS_TANGENTIAL_TOL)).all()
    corner = table[table.scene.str.startswith("corner")].iloc[0]
    assert corner.liggghts < W.NORMAL_TOL and 1e-6 < corner.lammps < W.LAMMPS_CORNER_TOL_D
