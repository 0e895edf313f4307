"""./run campaign --dry-run: the data set a plan fills, its physics hash, the ledger per R and the price of
the rest, on a scratch ledger holding the real tiny run; nothing is started and nothing written."""

import subprocess

import yaml

import campaign.__main__ as cli
from campaign.plan import load_plan
from decks.provenance import physics_hash, physics_record
from postproc.storage import ledger as L
from postproc.base.paper import power_law_ratio
from settings.config import read_raw

from conftest import REPO
from test_ledger import META, chain  # noqa: F401 -- the real tiny chain (R = 2.8, 4 avalanches, 19 core-s)

VERSION = "LIGGGHTS (Version test)"


def files(folder):
    """Path -> bytes of every file under a folder."""
    return {p: p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_dry_run_prints_the_plan_and_its_price_and_starts_nothing(tmp_path, chain, monkeypatch, capsys):
    raw = yaml.safe_load((REPO / "config.yaml").read_text())
    raw["campaign"]["plans"]["quick"] = {"R": [2.8, 3.4, 7.0], "target": [10, 10, 10], "run_avalanches": 10,
                                         "segment_avalanches": 5, "dataset": "scratch"}
    config = tmp_path / "config.yaml"
    config.write_text(yaml.safe_dump(raw, sort_keys=False, allow_unicode=True))
    plan, cfg = load_plan(read_raw(config), "quick")
    h = physics_hash(cfg, VERSION)
    ledger = tmp_path / "data" / "scratch"
    L.open_dataset(ledger, {"dataset": "scratch", "preset": "quick", "physics_hash": h, "liggghts_version": VERSION,
                            "physics": physics_record(cfg)})
    L.harvest(ledger, chain, dict(META, dataset="scratch", preset="quick", physics_hash=h, liggghts_version=VERSION))
    before = files(tmp_path)

    def no_process(*args, **kw):
        raise AssertionError(f"the dry run started a process: {args}")
    monkeypatch.setattr(subprocess, "Popen", no_process)  # subprocess.run and the engine's banner go through it
    monkeypatch.chdir(tmp_path)
    assert cli.main(["--dry-run", "--preset", "quick", "--jobs", "2", "--config", str(config), "--data", "data"]) == 0
    out = capsys.readouterr().out
    assert files(tmp_path) == before  # nothing written
    assert not (tmp_path / "results").exists() and not (tmp_path / ".snakemake").exists()
    assert "dry run: data set scratch (data/scratch), preset quick" in out
    assert f"physics hash {h} (with the engine version line of data/scratch/dataset.json): the data set's" in out
    assert "runs of 10 avalanches in segments of 5 (2 a run)" in out
    cost = 19.0 / 4  # core-s per avalanche measured at 2.80
    rows = {line.split()[0]: line.split() for line in out.splitlines() if line[:4] in ("2.80", "3.40", "7.00")}
    assert rows["2.80"][1:5] == ["10", "4", "1", "6"] and rows["2.80"][5:] == [f"{cost:.1f}", f"{6 * cost / 3600:.2f}"]
    bound = cost * power_law_ratio(3.4, 2.8)  # not measured: the upper bound from 2.80
    assert rows["3.40"][1:] == ["10", "0", "0", "10", "<=", f"{bound:.1f}", "<=", f"{10 * bound / 3600:.2f}"]
    assert rows["7.00"][5:] == ["not", "priced", "-"]
    assert f"to target: at most {(6 * cost + 10 * bound) / 3600:.2f} core-h" in out
    assert "R 7.00 not priced (at or beyond the paper's R_c)" in out


def test_a_dry_run_says_when_the_campaign_would_refuse_the_data_set(tmp_path, monkeypatch, capsys):
    ledger = tmp_path / "data" / "quick"
    L.open_dataset(ledger, {"dataset": "quick", "preset": "quick", "physics_hash": "0" * 64, "liggghts_version": VERSION})
    before = files(ledger)
    monkeypatch.setattr(subprocess, "Popen", None)
    assert cli.main(["--dry-run", "--preset", "quick", "--config", str(REPO / "config.yaml"),
                     "--data", str(tmp_path / "data")]) == 0
    out = capsys.readouterr().out
    assert "not the data set's 000000000000: the campaign would refuse to add to it" in out
    assert "R 2.60 3.00 3.40 not priced (nothing is measured in the ledger)" in out
    assert files(ledger) == before
