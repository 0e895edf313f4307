"""The ledger: runs written from real segment folders, and every inconsistency refused by name."""

import json
import shutil
import subprocess
import sys

import pandas as pd
import pytest

from postproc.storage import ledger as L
from runfiles.avalanches import run_table
from runfiles.parsers import iter_dump_frames

from conftest import DATA, REPO

META = {"dataset": "tiny", "preset": "tiny", "physics_hash": "a" * 64, "liggghts_version": "LIGGGHTS (Version test)",
        "commit": "0" * 40, "cpu_model": "test cpu", "cores": 2, "run_avalanches": 4, "segment_avalanches": 2}


@pytest.fixture
def chain(tmp_path):
    """The real tiny chain (two segments of two avalanches) with the timing files decks.run writes."""
    dst = tmp_path / "runs" / "R2.80" / "seed1"
    shutil.copytree(DATA / "tiny_chain", dst)
    for k, seg in enumerate(sorted(dst.glob("seg*"))):
        (seg / L.TIMING).write_text(json.dumps({"wall_s": 10.0 + k, "cpu_s": 9.0 + k, "ranks": 1}))
    return dst


@pytest.fixture
def ledger(tmp_path, chain):
    root = tmp_path / "data" / "tiny"
    L.open_dataset(root, {k: META[k] for k in ("dataset", "preset", "physics_hash", "liggghts_version")})
    L.harvest(root, chain, META)
    return root


def cli(*args):
    return subprocess.run([sys.executable, "-m", "postproc.storage.ledger", *map(str, args)], cwd=REPO,
                          capture_output=True, text=True)


def test_a_harvested_run_is_its_chains_table_with_its_provenance(ledger, chain):
    table = pd.read_csv(ledger / "R2.80" / "seed1.csv")
    assert list(table.columns) == L.TABLE_COLUMNS  # the arch columns: tests/test_ledger_arches.py
    pd.testing.assert_frame_equal(table[L.COLUMNS], run_table(None, sorted(chain.glob("seg*"))), check_dtype=False)
    rec = json.loads((ledger / "R2.80" / "seed1.json").read_text())
    assert (rec["R"], rec["seed"], rec["segments"], rec["avalanches"]) == (2.8, 1, 2, 4)
    assert rec["core_seconds"] == 19.0 and rec["wall_seconds"] == 21.0
    assert rec["null_avalanches"] == int(table["null"].sum())
    assert rec["simulated_time_s"] > table["end"].max() - 1e-9
    for key in ("physics_hash", "preset", "commit", "liggghts_version", "cpu_model", "cores", "date"):
        assert rec[key]
    params = json.loads((chain / "seg000" / "params.json").read_text())
    assert rec["guards"] == {"max_time_s": params["max_time"], "max_null_taps": params["max_null_taps"],
                             "max_relax_steps": params["max_relax_steps"], "max_overlap_cm": params["max_overlap"],
                             "max_speed_cm_s": params["v_blowup"]}  # this deck predates max_wall_overlap
    assert L.check([ledger]) == []
    out = cli("check", ledger)
    assert out.returncode == 0 and "4 avalanches" in out.stdout


def test_a_prefix_grows_and_never_shrinks(tmp_path, chain):
    root = tmp_path / "data" / "tiny"
    L.open_dataset(root, {k: META[k] for k in ("dataset", "preset", "physics_hash", "liggghts_version")})
    shutil.move(chain / "seg001", tmp_path / "seg001")
    assert L.harvest(root, chain, META)["segments"] == 1  # the finished prefix: one segment
    assert L.check([root]) == []
    shutil.move(tmp_path / "seg001", chain / "seg001")
    assert L.harvest(root, chain, META)["avalanches"] == 4
    shutil.rmtree(chain / "seg001")
    with pytest.raises(L.LedgerError, match="never shrinks"):
        L.harvest(root, chain, META)
    assert json.loads((root / "R2.80" / "seed1.json").read_text())["segments"] == 2


def test_other_physics_is_refused_by_the_run_and_by_the_data_set(ledger, chain):
    other = dict(META, physics_hash="b" * 64)
    with pytest.raises(L.LedgerError, match="not mixed"):
        L.harvest(ledger, chain, other)
    with pytest.raises(L.LedgerError, match="starts a new data set"):
        L.open_dataset(ledger, {k: other[k] for k in ("dataset", "preset", "physics_hash", "liggghts_version")})


def test_another_preset_of_the_same_physics_joins_the_data_set(ledger, chain):
    keys = ("dataset", "preset", "physics_hash", "liggghts_version")
    twin = dict(META, preset="twin")
    have = L.open_dataset(ledger, {k: twin[k] for k in keys})
    assert have["preset"] == META["preset"]  # the data set keeps the preset that started it
    with pytest.raises(L.LedgerError, match="preset 'twin'.*starts a new data set"):
        L.open_dataset(ledger, {k: dict(twin, physics_hash="d" * 64)[k] for k in keys})
    # with the data set's recorded physics, another preset joins only if its guards are the data set's too
    physics = {"protocol": {"max_overlap": 0.1}}
    fresh = ledger.parent / "fresh"
    L.open_dataset(fresh, {**{k: META[k] for k in keys}, "physics": physics})
    L.open_dataset(fresh, {**{k: twin[k] for k in keys}, "physics": physics})
    with pytest.raises(L.LedgerError, match="other values of protocol.max_overlap"):
        L.open_dataset(fresh, {**{k: twin[k] for k in keys}, "physics": {"protocol": {"max_overlap": 0.2}}})


def test_a_guard_moved_under_the_same_preset_is_refused_by_name(tmp_path):
    """The overlap bounds are not in the physics hash: runs of one preset made with max_overlap moved from
    0.2 to 0.3 would join with the hash alone, and dataset.json would misstate their guard."""
    from decks.provenance import physics_record
    from settings.config import load_config

    cfg = load_config(preset="published")
    keys = ("dataset", "preset", "physics_hash", "liggghts_version")
    ds = {**{k: META[k] for k in keys}, "preset": "published"}
    root = tmp_path / "data" / "published"
    L.open_dataset(root, {**ds, "physics": physics_record(cfg)})
    L.open_dataset(root, {**ds, "physics": physics_record(cfg)})  # the same guards join
    moved = load_config(preset="published")
    moved["protocol"]["max_overlap"] = 0.3
    with pytest.raises(L.LedgerError, match=r"protocol\.max_overlap \(protocol\.max_overlap: 0\.2 recorded, 0\.3 now\)"):
        L.open_dataset(root, {**ds, "physics": physics_record(moved)})
    assert L.dataset_record(root)["physics"]["protocol"]["max_overlap"] == 0.2
    # the limits that end a run are each run's own, so a longer max_time joins
    longer = load_config(preset="published")
    longer["protocol"]["max_time"] *= 2
    L.open_dataset(root, {**ds, "physics": physics_record(longer)})


def test_a_data_sets_record_holds_the_values_its_runs_use_and_no_placeholder(tmp_path):
    """physics_record keeps the config's guards and leaves out the limits, which the hash fixes to
    placeholders; an older dataset.json that holds those placeholders fails the check until amended."""
    from decks.provenance import LIMITS, physics_record
    from settings.config import load_config

    cfg = load_config(preset="published")
    rec = physics_record(cfg)
    assert rec["protocol"]["max_overlap"] == cfg["protocol"]["max_overlap"] == 0.2
    assert not L.recorded_limits({"physics": rec})
    root = tmp_path / "data" / "old"
    old = {**{k: META[k] for k in ("dataset", "preset", "physics_hash", "liggghts_version")},
           "physics": {**rec, "protocol": {**rec["protocol"], **{k.split(".")[1]: v for k, v in L.HASHED_LIMITS.items()}}}}
    L.open_dataset(root, old)
    assert L.check([root]) and "amend-limits" in L.check([root])[0]
    assert "max_null_taps" not in L.dataset_record(root)["physics"]["protocol"]  # the reader never shows them
    assert set(L.amend_limits(root)) == set(LIMITS)
    written = json.loads((root / L.DATASET_FILE).read_text())
    assert L.check([root]) == [] and not L.recorded_limits(written)
    assert written[L.AMENDED][0]["removed"]["protocol.max_null_taps"] == 100
    assert L.amend_limits(root) == {}  # once
    real = tmp_path / "data" / "real"
    L.open_dataset(real, dict(old, physics={**rec, "protocol": {**rec["protocol"], "max_null_taps": 200}}))
    with pytest.raises(L.LedgerError, match="max_null_taps = 200"):
        L.amend_limits(real)


def test_check_refuses_a_tampered_hash_by_name(ledger):
    rec_path = ledger / "R2.80" / "seed1.json"
    rec = json.loads(rec_path.read_text())
    rec["physics_hash"] = "c" * 64
    rec_path.write_text(json.dumps(rec))
    problems = L.check([ledger])
    assert any(str(rec_path) in p and "physics hash" in p for p in problems)
    out = cli("check", ledger)
    assert out.returncode == 1 and str(rec_path) in out.stderr


def test_check_refuses_a_count_mismatch_by_name(ledger):
    csv = ledger / "R2.80" / "seed1.csv"
    lines = csv.read_text().splitlines()
    csv.write_text("\n".join(lines[:-1]) + "\n")  # one avalanche fewer than the record says
    out = cli("check", ledger)
    assert out.returncode == 1 and f"{csv}: 3 avalanches, its record seed1.json says 4" in out.stderr


def test_check_refuses_a_duplicated_seed_by_name(ledger):
    for ext in ("csv", "json"):
        shutil.copy(ledger / "R2.80" / f"seed1.{ext}", ledger / "R2.80" / f"seed01.{ext}")
    out = cli("check", ledger)
    assert out.returncode == 1 and "duplicated seed 1 at R = 2.80" in out.stderr and "seed01" in out.stderr


def test_check_refuses_a_table_moved_to_another_R_or_seed(ledger):
    (ledger / "R3.00").mkdir()
    for ext in ("csv", "json"):
        shutil.move(ledger / "R2.80" / f"seed1.{ext}", ledger / "R3.00" / f"seed1.{ext}")
    assert any("its name says R = 3.00" in p for p in L.check([ledger]))


def test_two_data_sets_of_different_physics_are_not_combined(ledger, tmp_path, chain):
    other = tmp_path / "data" / "other"
    meta = dict(META, dataset="other", physics_hash="d" * 64)
    L.open_dataset(other, {k: meta[k] for k in ("dataset", "preset", "physics_hash", "liggghts_version")})
    L.harvest(other, chain, meta)
    assert L.check([other]) == []
    out = cli("table", ledger, other, "--out", tmp_path / "all.csv")
    assert out.returncode == 1 and "different physics" in out.stderr
    assert str(ledger / "dataset.json") in out.stderr and str(other / "dataset.json") in out.stderr
    assert not (tmp_path / "all.csv").exists()


def test_summary_gives_counts_and_cost_per_R(ledger, tmp_path):
    out = subprocess.run([sys.executable, "-m", "postproc.stats.summary", str(ledger), "--json"], cwd=REPO,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    row = json.loads(out.stdout)[0]
    assert (row["R"], row["n"], row["n_runs"]) == (2.8, 4, 1)
    assert row["core_seconds"] == 19.0 and row["core_s_per_avalanche"] == pytest.approx(19.0 / 4)


def test_an_old_record_gets_its_packing_from_its_own_chain_only(ledger, chain, tmp_path):
    """`ledger packing`: a record harvested without φ near the opening gets it from its chain's jam
    dumps, and nothing else in it changes; a chain with a segment's dump missing, or one that does not
    give the record's table (another run under the same name), is refused by name."""
    path = ledger / "R2.80" / "seed1.json"
    before = json.loads(path.read_text())
    assert "orifice_packing" not in before
    dump = DATA / "tiny_run" / "jams.dump"
    shutil.copy(dump, chain / "seg000" / "jams.dump")
    added, skipped = L.add_packing(ledger, [chain.parent.parent])
    assert added == 0 and "no jams.dump" in skipped[0] and "seed1" in skipped[0]
    other = tmp_path / "other" / "R2.80" / "seed1"
    shutil.copytree(chain, other)
    shutil.copy(dump, other / "seg001" / "jams.dump")
    ev = other / "seg001" / "events.txt"
    ev.write_text(ev.read_text().replace("3.56240427362241 185", "3.56240427362241 186"))
    added, skipped = L.add_packing(ledger, [other.parent.parent])
    assert added == 0 and "another run" in skipped[0] and str(other) in skipped[0]
    assert json.loads(path.read_text()) == before
    shutil.copy(dump, chain / "seg001" / "jams.dump")
    out = cli("packing", ledger, "--runs", other.parent.parent.parent / "missing", chain.parent.parent)
    assert out.returncode == 0 and "1 record(s) given" in out.stdout, out.stdout + out.stderr
    after = json.loads(path.read_text())
    phi = after.pop("orifice_packing")
    assert after == before
    assert phi["jams"] == 2 * len(list(iter_dump_frames(dump))) and 0.3 < phi["mean"] < 0.95
    assert L.check([ledger]) == []
    assert L.add_packing(ledger, [chain.parent.parent]) == (0, [])  # already there: untouched
