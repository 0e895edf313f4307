"""Faults tried on a real quick campaign's ledger, and nothing lost: a kill at each step of a harvest, an
injected ENOSPC, a truncated table or record, and two campaigns on one data set.  Each case ends with
`ledger check` passing and the rows counted: nothing committed is lost and no row is doubled."""

import errno
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml

from postproc.storage import ledger as L

from conftest import REPO, copy_project, seeded_campaign

PLAN = {"R": [2.6], "target": 4, "run_avalanches": 4, "segment_avalanches": 2}  # one run of two segments


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """A real quick campaign (LIGGGHTS) of one run of two segments: its chain and its ledger."""
    work = copy_project(tmp_path_factory.mktemp("faults"))
    cfg = yaml.safe_load((work / "config.yaml").read_text())
    cfg["campaign"]["plans"]["quick"] = dict(PLAN)
    (work / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False, allow_unicode=True))
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}", SILO_NICE="0")
    # a budget well past the two segments' time: the campaign ends by itself when its target is met
    out = subprocess.run(seeded_campaign(20261224, "--hours", "0.25", "--preset", "quick", "--jobs", "1"),
                         cwd=work, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    chains = list((work / "results" / "quick" / "runs").glob("R*/seed*"))
    assert len(chains) == 1 and len(L.finished_segments(chains[0])) == 2, out.stdout
    chain = chains[0]
    return work / "data" / "quick", chain


def rows(ledger: Path) -> int:
    """The avalanches the ledger loads (it checks first: an error if it does not)."""
    try:
        table, _ = L.load([ledger])
    except L.LedgerError as exc:
        if "no runs" in str(exc):
            return 0
        raise
    return len(table)


def meta_of(ledger: Path) -> dict:
    rec = json.loads(next(ledger.glob("R*/seed*.json")).read_text())
    return {k: rec[k] for k in ("dataset", "preset", "physics_hash", "liggghts_version", "commit", "cpu_model",
                                "cores", "run_avalanches", "segment_avalanches")}


def one_segment_ledger(campaign, tmp_path) -> tuple[Path, Path, dict]:
    """A copy of the campaign's ledger whose run holds its first segment only, and a copy of its chain."""
    ledger, chain = campaign
    meta = meta_of(ledger)
    mine, run = tmp_path / "data" / "quick", tmp_path / "runs" / chain.parent.name / chain.name
    shutil.copytree(ledger, mine)
    shutil.copytree(chain, run)
    for rec in mine.glob("R*/seed*.*"):
        rec.unlink()
    hidden = tmp_path / "hidden"
    shutil.move(run / "seg001", hidden)
    L.harvest(mine, run, meta)
    shutil.move(hidden, run / "seg001")
    return mine, run, meta


KILLER = textwrap.dedent("""
    import json, os, signal, sys
    from pathlib import Path
    import postproc.storage.ledger as L
    ledger, chain, meta, step = Path(sys.argv[1]), Path(sys.argv[2]), json.loads(sys.argv[3]), int(sys.argv[4])
    write, calls = L.write_text_atomic, []
    def killed_after(path, text):
        write(path, text)
        calls.append(path)
        if len(calls) == step:
            os.kill(os.getpid(), signal.SIGKILL)
    L.write_text_atomic = killed_after
    L.harvest(ledger, chain, meta)
""")


@pytest.mark.parametrize("step", [1, 2], ids=["after-the-table", "after-the-record"])
def test_a_kill_at_each_step_of_a_harvest_loses_nothing(campaign, tmp_path, step):
    """SIGKILL after the pending table is written (1) or after the record, the commit point (2), of a harvest
    that grows a run from one segment to two: the run is as it was, or `recover` completes it."""
    ledger, chain, meta = one_segment_ledger(campaign, tmp_path)
    before, full = rows(ledger), rows(campaign[0])
    assert 0 < before < full
    proc = subprocess.run([sys.executable, "-c", KILLER, str(ledger), str(chain), json.dumps(meta), str(step)],
                          cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == -9, proc.stderr
    problems = L.check([ledger])
    if step == 1:
        assert problems == [] and rows(ledger) == before  # the old run, whole
    else:
        assert len(problems) >= 1 and any("ledger recover" in p for p in problems), problems
    done = L.recover(ledger)
    assert len(done) == 1 and ("removed" in done[0]) == (step == 1), done
    assert L.check([ledger]) == [] and rows(ledger) == (before if step == 1 else full)
    assert L.recover(ledger) == []
    L.harvest(ledger, chain, meta)  # the next harvest gives the whole run, once
    assert L.check([ledger]) == [] and rows(ledger) == full


@pytest.mark.parametrize("step", [1, 2], ids=["writing-the-table", "writing-the-record"])
def test_a_full_disk_during_a_harvest_loses_nothing(campaign, tmp_path, monkeypatch, step):
    """ENOSPC from the write of the pending table (1) or of the record (2): the harvest fails with the
    error, the run is as it was, and the next harvest adds it."""
    ledger, chain, meta = one_segment_ledger(campaign, tmp_path)
    before, full = rows(ledger), rows(campaign[0])
    write, calls = L.write_text_atomic, []

    def full_disk(path, text):
        calls.append(path)
        if len(calls) == step:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return write(path, text)
    monkeypatch.setattr(L, "write_text_atomic", full_disk)
    with pytest.raises(OSError, match="No space left"):
        L.harvest(ledger, chain, meta)
    monkeypatch.setattr(L, "write_text_atomic", write)
    assert L.check([ledger]) == [] and rows(ledger) == before
    L.recover(ledger)
    assert not list(ledger.glob("R*/.*"))  # no pending table left behind
    L.harvest(ledger, chain, meta)
    assert L.check([ledger]) == [] and rows(ledger) == full


def test_a_truncated_table_or_record_is_named_with_its_file_and_line(campaign, tmp_path):
    ledger = tmp_path / "quick"
    shutil.copytree(campaign[0], ledger)
    csv = next(ledger.glob("R*/seed*.csv"))
    rec = csv.with_suffix(".json")
    text = csv.read_text()
    lines = text.splitlines()
    csv.write_text("\n".join(lines[:-1]) + "\n" + lines[-1][: len(lines[-1]) // 2])
    problems = L.check([ledger])
    assert any(p.startswith(f"{csv}, line {len(lines)}:") for p in problems), problems
    csv.write_text(text)
    good = rec.read_text()
    rec.write_text(good[: len(good) // 2])
    problems = L.check([ledger])
    assert any(p.startswith(f"{rec}: not a readable JSON record") and "line " in p for p in problems), problems
    rec.write_text(good)
    assert L.check([ledger]) == [] and rows(ledger) == rows(campaign[0])


def test_a_second_campaign_on_a_data_set_is_refused_naming_the_first(tmp_path):
    """Two campaigns filling one data set at once would draw runs of the same R side by side from one
    journal: the second is refused, naming the process that holds the data set, and a campaign that dies
    (its lock is the kernel's) leaves the data set free."""
    import subprocess
    import sys
    import textwrap

    from campaign.driver import dataset_lock, hold_dataset
    from postproc.storage.ledger import LedgerError

    holder = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import sys, time
        from campaign.driver import hold_dataset
        fh = hold_dataset({str(tmp_path)!r}, "tiny")
        print("held", flush=True)
        time.sleep(60)
    """)], cwd=REPO, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(LedgerError, match=rf"data set tiny is being filled by another campaign \(pid {holder.pid} "):
            hold_dataset(tmp_path, "tiny")
    finally:
        holder.kill()  # SIGKILL: no handler runs
        holder.wait()
    fh = hold_dataset(tmp_path, "tiny")  # free again, with no stale lock to remove
    assert f"pid {__import__('os').getpid()} " in dataset_lock(tmp_path, "tiny").read_text()
    fh.close()
