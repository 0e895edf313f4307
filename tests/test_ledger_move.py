"""`ledger move`: a data set's runs into another of its physics, every row kept, refused by name
otherwise, and finished (never doubled) by a second move after a crash."""

import json
import re
import shutil

import pytest

from postproc.storage import ledger as L

from test_ledger import META, chain, cli, ledger  # noqa: F401 -- the real tiny run harvested, and the CLI

KEYS = ("dataset", "preset", "physics_hash", "liggghts_version")


def harvest_seed(root, chain, seed, **meta):
    """The tiny chain harvested into data set folder `root` as the run of `seed` (its params.json says so)."""
    other = chain.parent / f"seed{seed}"
    if other != chain:
        shutil.copytree(chain, other, dirs_exist_ok=True)
    for params in other.glob("seg*/params.json"):
        params.write_text(json.dumps(dict(json.loads(params.read_text()), seed=seed)))
    m = dict(META, dataset=root.name, **meta)
    L.open_dataset(root, {k: m[k] for k in KEYS})
    return L.harvest(root, other, m)


def files(folder):
    """Relative name -> bytes of every file under a folder."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def assert_moved(src_files, dst, src_name):
    """Every run of src is in dst: its table byte for byte, its record renamed with its history."""
    for name, data in src_files.items():
        if name.endswith(".csv"):
            assert (dst / name).read_bytes() == data
        elif name != L.DATASET_FILE:
            rec = json.loads((dst / name).read_text())
            assert rec == dict(json.loads(data), dataset=dst.name, moved_from=[src_name])


def test_a_move_into_a_new_folder_keeps_every_row_and_names_it(ledger, chain, tmp_path):
    harvest_seed(ledger, chain, 2)
    before = files(ledger)
    dst = tmp_path / "data" / "renamed"
    out = cli("move", ledger, dst)
    assert out.returncode == 0, out.stderr
    assert not ledger.exists()
    assert L.check([dst]) == []
    assert_moved(before, dst, "tiny")
    ds = json.loads((dst / L.DATASET_FILE).read_text())
    assert ds == dict(json.loads(before[L.DATASET_FILE]), dataset="renamed", moved_from=["tiny"])
    assert L.totals(dst)["2.80"]["avalanches"] == 8 and L.totals(dst)["2.80"]["runs"] == 2
    assert "2.80" in out.stdout and "8 (2)" in out.stdout and "0 (0)" in out.stdout


def test_a_move_into_a_data_set_of_the_same_physics_adds_its_rows(ledger, chain, tmp_path):
    harvest_seed(ledger, chain, 4)
    before = files(ledger)
    dst = tmp_path / "data" / "twin"
    harvest_seed(dst, chain, 2, preset="twin")
    harvest_seed(dst, chain, 3, preset="twin")
    dst_ds = (dst / L.DATASET_FILE).read_bytes()
    L.move(ledger, dst)
    assert not ledger.exists() and L.check([dst]) == []
    assert_moved(before, dst, "tiny")
    assert (dst / L.DATASET_FILE).read_bytes() == dst_ds  # the data set it joins stays as it is
    assert (L.totals(dst)["2.80"]["avalanches"], L.totals(dst)["2.80"]["runs"]) == (16, 4)
    assert json.loads((dst / "R2.80" / "seed1.json").read_text())["preset"] == "tiny"  # the preset that made it


def test_a_move_across_physics_is_refused_by_name_and_changes_nothing(ledger, chain, tmp_path):
    dst = tmp_path / "data" / "other"
    harvest_seed(dst, chain, 2, physics_hash="b" * 64)
    src_before, dst_before = files(ledger), files(dst)
    out = cli("move", ledger, dst)
    assert out.returncode == 2 and out.stderr.startswith("error: ")
    assert f"{ledger / L.DATASET_FILE}: physics hash aaaaaaaaaaaa, {dst / L.DATASET_FILE} has bbbbbbbbbbbb" in out.stderr
    assert files(ledger) == src_before and files(dst) == dst_before
    # into a new folder, a record of other physics than its data set's is named (check refuses it first)
    rec = ledger / "R2.80" / "seed1.json"
    rec.write_text(json.dumps(dict(json.loads(rec.read_text()), physics_hash="c" * 64)))
    with pytest.raises(L.LedgerError, match=re.escape(f"{rec}: physics hash cccccccccccc")):
        L.move(ledger, tmp_path / "data" / "new")
    assert not (tmp_path / "data" / "new").exists()


def test_a_run_already_in_the_destination_is_refused(ledger, chain, tmp_path):
    dst = tmp_path / "data" / "dst"
    harvest_seed(dst, chain, 1)  # the same run (R = 2.80, seed 1) in both, as a campaign into each could make it
    src_before, dst_before = files(ledger), files(dst)
    out = cli("move", ledger, dst)
    assert out.returncode == 2
    assert f"{dst / 'R2.80' / 'seed1.json'}: {dst} holds R = 2.80, seed = 1 already" in out.stderr
    assert files(ledger) == src_before and files(dst) == dst_before


class Crash(Exception):
    pass


@pytest.mark.parametrize("moment", ["a table copied, not its record", "every run copied, none removed",
                                    "a table removed, not its record"])
def test_a_move_run_again_after_a_crash_finishes_it_without_doubling_a_row(ledger, chain, tmp_path, monkeypatch, moment):
    harvest_seed(ledger, chain, 2)
    before = files(ledger)
    dst = tmp_path / "data" / "dst"
    harvest_seed(dst, chain, 3)
    real_write, real_unlink = L.write_text_atomic, type(ledger).unlink

    def write(path, text):
        if moment.startswith("a table copied") and path.suffix == ".json" and path.parent.name == "R2.80":
            raise Crash(path)
        return real_write(path, text)

    def unlink(path, *args, **kw):  # of a run's file in the data set moved, the first or its first record
        if path.parent.parent == ledger and not path.name.startswith(".") and (
                moment.startswith("every run") or path.suffix == ".json"):
            raise Crash(path)
        return real_unlink(path, *args, **kw)

    monkeypatch.setattr(L, "write_text_atomic", write)
    monkeypatch.setattr(type(ledger), "unlink", unlink)
    with pytest.raises(Crash):
        L.move(ledger, dst)
    monkeypatch.undo()
    assert L.check([ledger]) != [] or L.check([dst]) != [] or moment.startswith("every run")
    out = cli("move", ledger, dst)
    assert out.returncode == 0, out.stderr
    assert "resumed:" in out.stdout
    assert not ledger.exists() and L.check([dst]) == []
    assert_moved(before, dst, "tiny")
    assert (L.totals(dst)["2.80"]["avalanches"], L.totals(dst)["2.80"]["runs"]) == (12, 3)
    assert cli("move", ledger, dst).returncode == 2  # and a third: nothing left to move


def test_a_moved_run_that_grows_keeps_its_history(tmp_path, chain):
    """A campaign into the new data set continues a moved run: its longer record still says where it was."""
    src, dst = tmp_path / "data" / "tiny", tmp_path / "data" / "renamed"
    shutil.move(chain / "seg001", tmp_path / "seg001")
    L.open_dataset(src, {k: META[k] for k in KEYS})
    L.harvest(src, chain, META)  # the finished prefix: one segment
    L.move(src, dst)
    shutil.move(tmp_path / "seg001", chain / "seg001")
    rec = L.harvest(dst, chain, dict(META, dataset="renamed"))
    assert (rec["segments"], rec["dataset"], rec["moved_from"]) == (2, "renamed", ["tiny"])
    assert L.check([dst]) == []


def test_a_move_names_a_preset_of_its_physics_and_refuses_one_of_other_physics(chain, tmp_path):
    from decks.provenance import physics_hash
    from settings.config import read_raw, resolve
    config = L.Path(__file__).resolve().parent.parent / "config.yaml"
    quick = physics_hash(resolve(read_raw(config), "quick"), META["liggghts_version"])
    src = tmp_path / "data" / "old_name"
    harvest_seed(src, chain, 2, physics_hash=quick)
    out = cli("move", src, tmp_path / "data" / "x", "--preset", "paper", "--config", config)
    assert out.returncode == 2 and "--preset paper: renders physics" in out.stderr and src.exists()
    dst = tmp_path / "data" / "quick"
    out = cli("move", src, dst, "--preset", "quick", "--config", config)
    assert out.returncode == 0, out.stderr
    assert L.check([dst]) == []
    for rec in [json.loads(p.read_text()) for p in dst.rglob("*.json")]:
        assert rec["preset"] == "quick" and rec["presets_before"] == [META["preset"]] and rec["dataset"] == "quick"
