"""The profile (decks/profile.py): its render option leaves every normal deck alone, the speed page's
generated section is what the committed table gives, and a tiny silo profiles end to end in both engines."""

import json
import math

import pandas as pd
import pytest

from conftest import REPO, TINY_CONFIG
from decks import profile as P
from decks.params import derive
from decks.render import render_files
from prose import breaches
from settings.config import load_config


def test_the_profile_option_only_turns_the_log_and_the_breakdowns_on():
    p = derive(load_config(REPO / "config.yaml", "published"), 3.6, 1)
    plain, profiled = render_files(p), render_files(p, profile=True)
    assert {k: v for k, v in plain.items() if k != "in.silo"} == {k: v for k, v in profiled.items() if k != "in.silo"}
    a, b = plain["in.silo"].splitlines(), profiled["in.silo"].splitlines()
    assert "log             engine.log" in b and not any(line.startswith("log ") for line in a)
    assert [line for line in b if line != "log             engine.log"] == [line.replace("post no", "post yes") for line in a]


def test_the_speed_page_shows_the_committed_profile_table():
    table = pd.read_csv(REPO / "docs" / "engines" / "profile.csv")
    meta = json.loads((REPO / "docs" / "engines" / "profile_meta.json").read_text())
    block = P.page_block(table, meta)
    page = (REPO / "docs" / "speed.md").read_text(encoding="utf-8")
    assert block in page, "docs/speed.md's profile section is not what docs/engines/profile.csv gives (snakemake --cores 2 profile)"
    assert breaches(block, "docs/speed.md (profile)") == []
    assert set(zip(table.engine, table.R)) == {(e, R) for e in ("LIGGGHTS", "LAMMPS") for R in (3.6, 4.5)}


def test_the_profile_of_a_tiny_silo_in_both_engines(tmp_path):
    """A real profile, end to end, on the tiny silo (150 disks): each phase's loop and outside time add up
    to its wall time, its shares to 100 %, and the page block renders from its table."""
    assert P.main(["run", "--config", str(TINY_CONFIG), "--preset", "tiny", "--R", "2.8", "--sim-time", "1.5",
                   "--out", str(tmp_path)]) == 0
    table = pd.read_csv(tmp_path / "table.csv")
    assert list(zip(table.engine, table.phase)) == [(e, ph) for e in ("LIGGGHTS", "LAMMPS") for ph in P.PHASES]
    for _, r in table.iterrows():
        shares = sum(0.0 if math.isnan(r[f"{s}_pct"]) else r[f"{s}_pct"] for s in P.SECTIONS)
        assert shares == pytest.approx(100.0, abs=0.01)
        assert r.loop_wall_s + r.outside_wall_s == pytest.approx(r.wall_s)
        assert 0 < r.cpu_share <= 1.05 and r.disk_steps == 150 * r.steps
    whole = table[table.phase == "whole"].set_index("engine")
    parts = table[table.phase != "whole"].groupby("engine")[["steps", "wall_s"]].sum().loc[whole.index]
    assert (parts.steps.to_numpy() == whole.steps.to_numpy()).all()
    assert parts.wall_s.to_numpy() == pytest.approx(whole.wall_s.to_numpy())
    assert P.PAGE_BEGIN in (tmp_path / "table.md").read_text()
