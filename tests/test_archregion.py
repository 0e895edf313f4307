"""postproc.stats.archregion: does the block of unjam local hold the arch?  On a hand-built arch (tests/test_arches.py)."""

import json

import numpy as np
import pytest

from postproc.stats.archregion import arch_extents, coverage, held, main
from postproc.frames.arches import load_params
from runfiles.parsers import ParseError

from test_arches import PARAMS, circle_arch, frame_inputs, write_run


def hand_built_run(tmp_path):
    dump, params = write_run(tmp_path, [frame_inputs(), frame_inputs()])
    params.write_text(json.dumps({**json.loads(params.read_text()), "R": 2.8}))
    return dump


def test_the_extents_are_the_arch_centres_reach(tmp_path):
    dump = hand_built_run(tmp_path)
    arch_xy, _, _ = circle_arch(36.0)
    beyond = np.abs(arch_xy[:, 0]).max() - PARAMS["hole"] / 2  # d_ave = 1 cm
    ext = arch_extents(dump, load_params(tmp_path))
    assert len(ext) == 2
    assert ext[0] == pytest.approx((beyond, arch_xy[:, 1].max(), arch_xy[:, 1].min()), abs=1e-9)


def test_the_block_holds_an_arch_only_when_every_centre_is_inside(tmp_path):
    ext = arch_extents(hand_built_run(tmp_path), load_params(tmp_path))
    beyond, top, _ = ext[0]
    assert held(ext, beyond + 1e-6, top + 1e-6) == (2, 2)
    assert held(ext, beyond - 1e-6, top + 1e-6) == (0, 2)
    assert held(ext, beyond + 1e-6, top - 1e-6) == (0, 2)
    assert held([(0.0, 1.0, -0.6)], 1.0, 2.0) == (0, 1)  # a centre below the block's floor, d_ave/2 under the bottom


def test_cli_per_R_with_counts(tmp_path, capsys):
    hand_built_run(tmp_path)
    rows = coverage([tmp_path], 10.0, 10.0)
    assert [(r["R"], r["held"], r["arches"], r["fraction"]) for r in rows] == [(2.8, 2, 2, 1.0)]
    assert main([str(tmp_path), "--margin", "0.1", "--height", "10", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["margin"] == 0.1 and out["rows"][0]["held"] == 0 and out["rows"][0]["arches"] == 2
    assert main([str(tmp_path / "missing")]) == 2
    assert "no such file or folder" in capsys.readouterr().err


def test_each_run_is_measured_against_its_own_block(tmp_path):
    """Two runs at one R: one whose params hold a block that takes the arch, one whose block is too narrow;
    a run without a block takes the default, and with no default it is refused with its file."""
    for name in ("wide", "narrow", "old"):
        (tmp_path / name).mkdir()
        hand_built_run(tmp_path / name)
    beyond, top, _ = arch_extents(tmp_path / "wide" / "jams.dump", load_params(tmp_path / "wide"))[0]
    hole, d = PARAMS["hole"], PARAMS["d_ave"]
    for name, m in (("wide", beyond + 0.01), ("narrow", beyond - 0.01)):
        p = tmp_path / name / "params.json"
        p.write_text(json.dumps({**json.loads(p.read_text()), "local_region": [-(hole / 2 + m * d), hole / 2 + m * d,
                                                                                -0.5 * d, (top + 0.01) * d]}))
    rows = coverage([tmp_path / "wide", tmp_path / "narrow", tmp_path / "old"], default=(beyond + 0.01, top + 0.01))
    assert [(r["held"], r["arches"]) for r in rows] == [(4, 6)]  # wide 2 of 2, narrow 0 of 2, old (default) 2 of 2
    assert rows[0]["blocks"] == sorted({(round(beyond + 0.01, 9), round(top + 0.01, 9)),
                                        (round(beyond - 0.01, 9), round(top + 0.01, 9))})
    assert coverage([tmp_path / "narrow"], margin=10.0, height=10.0)[0]["held"] == 2  # set for every run
    with pytest.raises(ParseError, match="no local_region"):
        coverage([tmp_path / "old"])


def test_a_block_that_is_not_the_decks_is_refused_with_its_file(tmp_path):
    hand_built_run(tmp_path)
    p = tmp_path / "params.json"
    p.write_text(json.dumps({**json.loads(p.read_text()), "local_region": [-2.0, 3.0, -0.5, 4.0]}))
    with pytest.raises(ParseError, match="params.json.*not the deck's block"):
        coverage([tmp_path], default=(1.0, 1.0))
