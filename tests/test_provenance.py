"""The physics hash: blind to comments, layout and bookkeeping, sensitive to every rendered command and number."""

import copy
import shutil

import pytest

import decks.render
from settings.config import load_config
from decks.provenance import normalise, physics_hash

from conftest import TINY_CONFIG

VERSION = "LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, test)"


@pytest.fixture(scope="module")
def cfg():
    return load_config(TINY_CONFIG)


@pytest.fixture
def templates(tmp_path, monkeypatch):
    """A private copy of the templates that the renderer reads from."""
    dst = tmp_path / "templates"
    shutil.copytree(decks.render.TEMPLATES, dst)
    monkeypatch.setattr(decks.render, "TEMPLATES", dst)
    return dst


def test_normalise_drops_comments_and_blanks_but_not_quoted_hashes():
    text = "# a comment\n\nfix  gravity all   gravity 981  # g\nprint \"# not a comment\" file x\n"
    assert normalise(text) == 'fix gravity all gravity 981\nprint "# not a comment" file x\n'


def test_bookkeeping_and_the_preset_name_do_not_change_the_hash(cfg):
    h = physics_hash(cfg, VERSION)
    other = copy.deepcopy(cfg)
    other["sweep"].update(avalanches=999, segment_avalanches=7, R=[3.9], seeds=[5])
    other["output"]["jam_dump_every"] = 5
    other["protocol"]["max_time"] = 123.0
    other["preset"] = "renamed"
    assert physics_hash(other, VERSION) == h


@pytest.mark.parametrize("section,key,value", [("contact", "kn", 5.0e5), ("contact", "friction", 0.4),
                                               ("time", "dt_over_tcoll", 0.03), ("protocol", "tap_amplitude", 0.5),
                                               ("disks", "n", 151), ("protocol", "check_every", 0.2)])
def test_a_physical_parameter_changes_the_hash(cfg, section, key, value):
    other = copy.deepcopy(cfg)
    other[section][key] = value
    assert physics_hash(other, VERSION) != physics_hash(cfg, VERSION)


def test_another_liggghts_changes_the_hash(cfg):
    assert physics_hash(cfg, VERSION) != physics_hash(cfg, VERSION + " rebuilt")


def test_a_cosmetic_template_edit_keeps_the_hash_and_a_command_edit_changes_it(cfg, templates):
    h = physics_hash(cfg, VERSION)
    deck = templates / "in.silo.j2"
    text = deck.read_text()
    deck.write_text("# a new comment line\n\n" + text.replace("fix             twod all enforce2d",
                                                              "fix   twod   all enforce2d    # keep it 2-D"))
    assert physics_hash(cfg, VERSION) == h
    deck.write_text(text.replace("neigh_modify    delay 0 every 1 check yes", "neigh_modify    delay 0 every 2 check yes"))
    assert physics_hash(cfg, VERSION) != h
