"""./run campaign on the quick preset, in a temporary copy of the project: it fills a ledger, stops by
itself, survives a kill -9, never reuses a seed; the ledger's figures are made without LIGGGHTS."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from postproc.storage import ledger as L

from conftest import REPO, copy_project, seeded_campaign

BUDGET_H = 0.02


def env():
    return dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}", SILO_NICE="0")


def chains(work: Path) -> dict:
    """(R, seed) -> finished segments on disk."""
    out = {}
    for chain in (work / "results" / "quick" / "runs").glob("R*/seed*"):
        out[(chain.parent.name[1:], int(chain.name[4:]))] = len(L.finished_segments(chain))
    return out


def processes_in(work: Path) -> list[str]:
    """Command lines of the processes running in a folder under `work`."""
    found = []
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            if str(Path(os.readlink(proc / "cwd"))).startswith(str(work)):
                found.append((proc / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace"))
        except OSError:
            continue
    return found


def records(work: Path) -> dict:
    return {(f.parent.name[1:], int(f.stem[4:])): json.loads(f.read_text())
            for f in (work / "data" / "quick").glob("R*/seed*.json")}


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    work = copy_project(tmp_path_factory.mktemp("campaign"))
    start = time.monotonic()
    out = subprocess.run(["./run", "campaign", "--hours", str(BUDGET_H), "--preset", "quick", "--jobs", "2"],
                         cwd=work, env=env(), capture_output=True, text=True)
    return work, out, time.monotonic() - start


def test_the_campaign_fills_the_ledger_and_stops_by_itself(campaign):
    work, out, elapsed = campaign
    assert out.returncode == 0, out.stdout + out.stderr
    lines = [ln for ln in out.stdout.splitlines() if re.search(r"seg \d+: \+\d+ avalanches", ln)]
    assert len(lines) >= 2
    # one line per finished segment: totals per R, core-hours, time left to the target
    assert all(re.search(r"ledger 2\.60:\d+/60 3\.00:\d+/60 3\.40:\d+/60 \| [\d.]+ core-h this campaign", ln) for ln in lines)
    assert all("to target:" in ln for ln in lines)
    assert "campaign ends (budget spent)" in out.stdout
    assert L.check([work / "data" / "quick"]) == []
    recs = records(work)
    assert sum(r["avalanches"] for r in recs.values()) == 5 * len(lines)
    assert all(r["core_seconds"] > 0 and r["physics_hash"] for r in recs.values())
    # within the budget plus one segment (the longest measured here) and the start-up
    longest = max(r["wall_seconds"] / r["segments"] for r in recs.values())
    assert elapsed < BUDGET_H * 3600 + 2 * longest + 60


def test_a_kill_9_loses_only_the_running_segments_and_seeds_are_never_reused(campaign, tmp_path):
    work = copy_project(tmp_path / "work")
    proc = subprocess.Popen(seeded_campaign(20261224, "--hours", "0.2", "--preset", "quick", "--jobs", "2"),
                            cwd=work, env=env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 300
    caught = False
    while time.monotonic() < deadline and not caught:
        # kill in the worst moment: a segment has just finished (and another is running) but the
        # campaign has not yet put it in the ledger, and earlier segments are there already
        time.sleep(0.05)
        recs, running = records(work), list((work / "results" / "quick" / "runs").glob("R*/seed*/seg*.partial"))
        caught = bool(recs) and bool(running) and any(
            n > recs.get(key, {}).get("segments", 0) for key, n in chains(work).items())
    os.killpg(proc.pid, signal.SIGKILL)
    assert caught, "no moment with a finished segment not yet in the ledger"
    proc.wait()
    time.sleep(1)
    # the runs with a finished segment (a run whose first segment failed has nothing to put in the ledger)
    on_disk, before = {k: n for k, n in chains(work).items() if n}, records(work)
    assert any(n > before.get(key, {}).get("segments", 0) for key, n in on_disk.items())
    assert processes_in(work) == []  # no LIGGGHTS (or Snakemake) outlives the kill
    # the same stream again: its first draws are the killed campaign's seeds, which it must skip
    out = subprocess.run(seeded_campaign(20261224, "--hours", "0.01", "--preset", "quick", "--jobs", "2"),
                         cwd=work, env=env(), capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    after = records(work)
    assert L.check([work / "data" / "quick"]) == []
    for key, n in on_disk.items():  # every segment that had finished is in the ledger now
        assert key in after and after[key]["segments"] >= n
    for key, rec in before.items():  # the same runs, continued, never restarted under the same seed
        assert after[key]["started"] == rec["started"] and after[key]["segments"] >= rec["segments"]
    seeds = [s for _, s in after]
    assert len(seeds) == len(set(seeds))


def test_the_ledger_makes_the_papers_figures_without_liggghts(campaign, tmp_path):
    work, _, _ = campaign
    fake = tmp_path / "bin"
    fake.mkdir()
    marker = tmp_path / "liggghts-ran"
    (fake / "liggghts").write_text(f"#!/bin/sh\ntouch {marker}\nexit 1\n")
    (fake / "liggghts").chmod(0o755)
    e = dict(env(), PATH=f"{fake}:{env()['PATH']}", SILO_LIGGGHTS=str(fake / "liggghts"))
    out = subprocess.run([sys.executable, "-m", "snakemake", "--cores", "2", "ledger"], cwd=work, env=e,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    res = work / "results" / "ledger" / "quick"
    for f in ("histogram.png", "cumulative.png", "collapse.png", "mean_vs_R.png"):
        assert (res / "figures" / f).stat().st_size > 1000
    report = (res / "report.md").read_text()
    assert "core-s per avalanche" in report and "mean_vs_R.png" in report
    assert not marker.exists()
    # a tampered ledger is refused, naming the file
    rec = next((work / "data" / "quick").glob("R*/seed*.json"))
    rec.write_text(rec.read_text().replace('"physics_hash": "', '"physics_hash": "0'))
    out = subprocess.run([sys.executable, "-m", "snakemake", "--cores", "1", "ledger"], cwd=work, env=e,
                         capture_output=True, text=True)
    assert out.returncode != 0
    log = (work / "logs" / "ledger" / "quick_table.log").read_text()
    assert str(rec.relative_to(work)) in log and "physics hash" in log


def test_a_template_changed_under_a_running_campaign_stops_what_it_would_add(tmp_path, monkeypatch):
    import shutil

    import decks.render
    from campaign.driver import Campaign
    from campaign.plan import load_plan
    from settings.config import read_raw

    templates = tmp_path / "templates"
    shutil.copytree(decks.render.TEMPLATES, templates)
    monkeypatch.setattr(decks.render, "TEMPLATES", templates)
    plan, cfg = load_plan(read_raw(REPO / "config.yaml"), "quick")
    c = Campaign(plan=plan, cfg=cfg, workdir=tmp_path, ledger=tmp_path / "data" / "quick", jobs=1, hours=0.01)
    deck = templates / "in.silo.j2"
    deck.write_text(deck.read_text().replace("neigh_modify    delay 0 every 1", "neigh_modify    delay 0 every 2"))
    with pytest.raises(L.LedgerError, match="templates changed under the running campaign"):
        c.verify_deck("3.00", 123)
    # a template written for newer code (it asks for a parameter this code does not derive) is refused
    # the same way, not a crash of the campaign
    deck.write_text(deck.read_text().replace("{{ p.last_jam }}", "{{ p.no_such_parameter }}"))
    with pytest.raises(L.LedgerError, match="templates changed under the running campaign.*UndefinedError"):
        c.verify_deck("3.00", 123)


def test_several_presets_share_the_job_slots_as_a_queue(tmp_path):
    """`--preset A B --jobs 2` where one run meets A's target: the second job slot goes to B at once
    (B's run starts before A's ends) instead of standing idle until A is done; both ledgers fill,
    each with its own physics, and each line names its data set."""
    import yaml

    work = copy_project(tmp_path / "queue")
    cfg = yaml.safe_load((work / "config.yaml").read_text())
    small = {"R": [2.6], "target": 5, "run_avalanches": 5, "segment_avalanches": 5}
    cfg["campaign"]["plans"]["quick"] = dict(small)
    cfg["campaign"]["plans"]["quick_mu"] = dict(small)
    cfg["presets"]["quick_mu"] = {"base": "quick", "contact": {"wall_friction": 0.25}}
    (work / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False, allow_unicode=True))
    out = subprocess.run(seeded_campaign(20261226, "--hours", "0.05", "--preset", "quick", "quick_mu", "--jobs", "2"),
                         cwd=work, env=env(), capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.count("campaign ends (every target met)") == 2, out.stdout
    a, b = (L.totals(work / "data" / name) for name in ("quick", "quick_mu"))
    assert a["2.60"]["avalanches"] >= 5 and b["2.60"]["avalanches"] >= 5
    hashes = {json.loads((work / "data" / name / "dataset.json").read_text())["physics_hash"] for name in ("quick", "quick_mu")}
    assert len(hashes) == 2
    a_done = re.search(r"\] quick: R=2\.60 seed \d+ seg 0: \+5 avalanches", out.stdout)
    b_begins = re.search(r"\] quick_mu: campaign quick_mu ", out.stdout)
    assert a_done and b_begins and b_begins.start() < a_done.start(), out.stdout  # side by side, not in turn
    assert re.search(r"\] quick_mu: R=2\.60 seed \d+ seg 0: \+5 avalanches", out.stdout), out.stdout


def test_sigterm_stops_the_campaign_and_its_liggghts_at_once(tmp_path):
    """SIGTERM to the campaign alone (not its process group) while a long segment runs: Snakemake told
    SIGTERM would let its job finish, so the campaign stops the whole segment's tree; it ends within
    seconds, nothing is left running, and the ledger stays consistent."""
    import yaml

    work = copy_project(tmp_path / "work")
    cfg = yaml.safe_load((work / "config.yaml").read_text())
    cfg["campaign"]["plans"]["quick"] = {"R": [3.0], "target": 200, "run_avalanches": 200, "segment_avalanches": 200}
    (work / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False, allow_unicode=True))
    proc = subprocess.Popen(seeded_campaign(20261227, "--hours", "0.5", "--preset", "quick", "--jobs", "1"),
                            cwd=work, env=env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not any("liggghts" in c for c in processes_in(work)):
            time.sleep(0.2)
        assert any("liggghts" in c for c in processes_in(work)), "LIGGGHTS never started"
        time.sleep(3)
        proc.send_signal(signal.SIGTERM)
        start = time.monotonic()
        out, _ = proc.communicate(timeout=60)
        took = time.monotonic() - start
    finally:
        os.killpg(proc.pid, signal.SIGKILL) if proc.poll() is None else None
    assert took < 30, f"the campaign took {took:.0f} s to stop"  # far below the 200-avalanche segment's run time
    assert "campaign ends (stopped)" in out, out
    time.sleep(1)
    assert processes_in(work) == [], processes_in(work)
    assert L.check([work / "data" / "quick"]) == []

