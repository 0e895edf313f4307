"""The campaign's use of the end of its budget: costs predicted at R not yet measured, the next R
chosen among those whose segment fits, and a run whose next segment would end too late left for a
later campaign while its job slot goes to a run that fits (real quick segments)."""

import json
import time

import pytest
import yaml

from campaign.plan import Plan, next_R, predicted_cost
from postproc.storage import ledger as L
from postproc.base.paper import power_law_ratio

from conftest import copy_project


@pytest.fixture(autouse=True)
def reproducible_seeds(monkeypatch):
    """New runs take their seeds from a fixed stream rather than from secrets: each campaign here runs the
    same real segments on every machine, so that a seed whose run trips a guard (a failed segment, which
    the campaign handles by starting another run) fails here and in CI alike, not once in thirty CI runs."""
    import random

    import campaign.driver as drv
    from campaign.plan import SEED_RANGE

    stream = random.Random(20261222)

    def seed(used: set[int]) -> int:
        while (s := stream.randrange(*SEED_RANGE)) in used:
            pass
        return s

    monkeypatch.setattr(drv, "new_seed", seed)


def with_segment_logs(text: str, work) -> str:
    """A campaign's log, and when a segment failed the end of each segment's Snakemake log and engine log:
    what an assertion on the log should print."""
    if "FAILED" not in text:
        return text
    logs = sorted((work / "results" / "campaign").glob("*/logs/*.log")) + sorted((work / "logs" / "simulate").glob("*/*.log"))
    tails = [f"--- {f.relative_to(work)}\n" + "\n".join(f.read_text(errors="replace").splitlines()[-40:]) for f in logs]
    return "\n".join([text, *tails])


def quick_campaign_at_2_6(work, target: int, run_avalanches: int):
    """A real quick campaign in `work` at R = 2.6 (segments of 5, one job, 0.25 h) with this target and run
    length written into its config.yaml: (the campaign, its log with the failed segments' logs)."""
    from campaign.driver import Campaign
    from campaign.plan import load_plan
    from settings.config import read_raw

    raw = yaml.safe_load((work / "config.yaml").read_text())
    raw["campaign"]["plans"]["quick"] = {"R": [2.6], "target": target, "run_avalanches": run_avalanches,
                                         "segment_avalanches": 5}
    (work / "config.yaml").write_text(yaml.safe_dump(raw, sort_keys=False, allow_unicode=True))
    p, cfg = load_plan(read_raw(work / "config.yaml"), "quick")
    log = work / f"campaign{target}_{run_avalanches}.log"
    with open(log, "w") as out:
        c = Campaign(plan=p, cfg=cfg, workdir=work, ledger=work / "data" / "quick", jobs=1, hours=0.25, out=out)
        assert c.run() == 0, with_segment_logs(log.read_text(), work)
    return c, with_segment_logs(log.read_text(), work)


def plan(R, target):
    return Plan(dataset="x", preset="x", R=tuple(R), target=dict(zip(R, target)), run_avalanches=10,
                segment_avalanches=5, max_failures=3)


def test_a_cost_is_measured_where_it_can_be_and_otherwise_an_upper_bound_from_the_nearest_R():
    measured = {"3.60": 5.0, "4.00": 20.0}
    assert predicted_cost("3.60", measured) == 5.0
    assert predicted_cost("4.50", measured) == pytest.approx(20.0 * ((6.7 - 4.0) / (6.7 - 4.5)) ** 8.16)
    assert predicted_cost("4.10", measured) == pytest.approx(20.0 * power_law_ratio(4.1, 4.0))
    assert predicted_cost("3.40", measured) == 5.0      # not scaled down: the tap and the jam wait stay
    assert predicted_cost("3.80", measured) == 20.0     # a tie goes to the larger R, which is not scaled down
    assert predicted_cost("3.60", {}) is None
    assert predicted_cost("7.00", measured) is None     # beyond the paper's R_c: no prediction


def test_the_next_R_is_the_furthest_below_target_among_those_that_fit():
    p = plan(["3.40", "3.60", "4.50"], [250, 1000, 250])
    have = {"3.40": 100, "3.60": 1000, "4.50": 0}
    assert next_R(p, have, {}) == "4.50"
    assert next_R(p, have, {}, fits=lambda r: r != "4.50") == "3.40"
    assert next_R(p, have, {"3.40": 150}, fits=lambda r: r != "4.50") is None  # 3.40 is covered by its runs
    assert next_R(p, have, {}, fits=lambda r: False) is None


def test_a_run_whose_next_segment_is_too_long_is_left_and_its_slot_goes_to_a_run_that_fits(tmp_path, monkeypatch):
    """R = 3.40's first segment runs; its cost is then made to look 10^4 times larger, so its second
    segment cannot end within the budget: the run is left (journal kept) and the job runs R = 2.60
    to its target instead of standing idle (before, one such segment ended the whole campaign)."""
    from campaign.driver import Campaign
    from campaign.plan import load_plan
    from settings.config import read_raw

    work = copy_project(tmp_path / "w")
    raw = yaml.safe_load((work / "config.yaml").read_text())
    raw["campaign"]["plans"]["quick"] = {"R": [3.4, 2.6], "target": 10, "run_avalanches": 10, "segment_avalanches": 5}
    (work / "config.yaml").write_text(yaml.safe_dump(raw, sort_keys=False, allow_unicode=True))
    real = Campaign.measured_costs

    def costs(tot):
        out = real(tot)
        if "3.40" in out:
            out["3.40"] *= 1e4
        out.setdefault("2.60", 0.01)  # so that 2.60 is not priced from 3.40's inflated cost
        return out
    monkeypatch.setattr(Campaign, "measured_costs", staticmethod(costs))
    monkeypatch.setattr(Campaign, "machine_factor", lambda self: None)  # priced by the inflated ledger alone
    monkeypatch.chdir(work)
    p, cfg = load_plan(read_raw(work / "config.yaml"), "quick")
    log = work / "campaign.log"
    with open(log, "w") as out:
        c = Campaign(plan=p, cfg=cfg, workdir=work, ledger=work / "data" / "quick", jobs=1, hours=0.25, out=out)
        start = time.monotonic()
        assert c.run() == 0
    text = log.read_text()
    assert time.monotonic() - start < 0.25 * 3600
    tot = L.totals(work / "data" / "quick")
    assert tot["3.40"]["avalanches"] == 5 and tot["2.60"]["avalanches"] == 10, text
    assert "R=3.40" in text and "seg 1: expected to take" in text and "left for a later campaign" in text
    assert c.ended == "budget spent", text
    seed = next(int(line.split("\t")[1]) for line in c.journal.read_text().splitlines() if line.startswith("3.40"))
    assert c.can_continue("3.40", seed, 1)  # a later campaign goes on with it
    # ... unless its config changed a guard since: not physics (the hash stands), but runs under another
    # bound are another data set, which the campaign refuses to add to this one by name; and into a new
    # data set the run is not continued either, since its next segment would run under the deck's old bound
    raw["protocol"] = {**raw.get("protocol", {}), "max_overlap": 0.3}
    (work / "config.yaml").write_text(yaml.safe_dump(raw, sort_keys=False, allow_unicode=True))
    p, cfg = load_plan(read_raw(work / "config.yaml"), "quick")
    with open(log, "a") as out:
        with pytest.raises(L.LedgerError, match=r"protocol\.max_overlap: 0\.1 recorded, 0\.3 now"):
            Campaign(plan=p, cfg=cfg, workdir=work, ledger=work / "data" / "quick", jobs=1, hours=0.25, out=out)
        c = Campaign(plan=p, cfg=cfg, workdir=work, ledger=work / "data" / "quick_overlap03", jobs=1, hours=0.25,
                     out=out)
        c.verify_deck("3.40", seed)  # its finished segment is the ledger's physics
        assert not c.can_continue("3.40", seed, 1)
    assert "differs in max_overlap" in log.read_text()


def test_a_run_in_another_engine_that_snakemake_rendered_is_one_a_later_campaign_continues(tmp_path, monkeypatch):
    """A LAMMPS run's deck lives in results/<preset>@lammps/ and records that name as its preset: the
    campaign renders it so too, so that its own check of the deck passes and a later campaign continues
    the run rather than starting a new one."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    from campaign.driver import Campaign
    from campaign.plan import load_plan
    from settings.config import read_raw

    work = copy_project(tmp_path / "w")
    monkeypatch.chdir(work)
    raw = yaml.safe_load((work / "config.yaml").read_text())
    raw["presets"]["quick_lammps"] = {"base": "quick", "engine": "lammps"}
    raw["campaign"]["plans"]["quick_lammps"] = {"R": [2.6], "target": 10, "run_avalanches": 10, "segment_avalanches": 5}
    (work / "config.yaml").write_text(yaml.safe_dump(raw, sort_keys=False, allow_unicode=True))
    p, cfg = load_plan(read_raw(work / "config.yaml"), "quick_lammps")
    log = work / "campaign.log"
    with open(log, "w") as out:
        c = Campaign(plan=p, cfg=cfg, workdir=work, ledger=work / "data" / "quick_lammps", jobs=1, hours=0.25, out=out)
        deck = c.deck_dir("2.60", 7)
        assert deck.parent.parent.parent.name == "quick_lammps@lammps"
        made = subprocess.run([sys.executable, "-m", "snakemake", "--cores", "1", "--config", "preset=quick_lammps",
                               "--configfile", str(c.overlay), "--", str(deck.relative_to(work))],
                              cwd=work, capture_output=True, text=True,
                              env=dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"))
        assert made.returncode == 0, made.stdout[-3000:] + made.stderr[-3000:]
        assert c.can_continue("2.60", 7, 0), log.read_text()
        params = json.loads((deck / "params.json").read_text())
        assert params["engine"] == "lammps" and params["preset"] == "quick_lammps@lammps"


def test_a_run_stops_at_its_R_target_and_is_left_for_a_higher_one(tmp_path, monkeypatch):
    """Runs of 20 avalanches against a target of 10: the ledger gets 10 (two segments of 5), not 20;
    the run stays in the journal, and a campaign with the target raised to 20 continues it."""
    work = copy_project(tmp_path / "w")
    monkeypatch.chdir(work)

    def campaign(target, run_avalanches=20):
        return quick_campaign_at_2_6(work, target, run_avalanches)

    c, text = campaign(10)
    assert c.ended == "every target met", text
    tot = L.totals(work / "data" / "quick")
    assert tot["2.60"]["avalanches"] == 10, text
    assert "R has its 10 avalanches; the run is left at seg 2" in text, text
    # a plan whose runs are longer renders another deck: the run left, all of it in the ledger, is not
    # reported as one whose segments were refused, and it is not continued under the new length
    c, text = campaign(10, run_avalanches=25)
    assert "recover R=2.60" not in text, text
    assert "is not continued" in text and "another run or segment length in the plan" in text, text
    assert L.totals(work / "data" / "quick") == tot
    c, text = campaign(20)
    assert "continuing R=2.60" in text and c.ended == "every target met", text
    tot = L.totals(work / "data" / "quick")
    assert tot["2.60"]["avalanches"] == 20 and tot["2.60"]["runs"] == 1, (tot, text)


def test_a_ledger_made_on_a_slower_machine_is_priced_at_this_ones_speed_once_a_segment_has_run(tmp_path, monkeypatch):
    """A ledger whose run cost 10 times what this machine takes (its record's core-seconds scaled, as a slower
    machine's would be): the next campaign's first segment measures this machine, and from then on its costs
    per avalanche, and so its budget and its time to target, are the ledger's scaled by that speed."""
    import re

    from campaign.driver import NEW_RUN_OVERHEAD

    work = copy_project(tmp_path / "w")
    monkeypatch.chdir(work)

    def campaign(target):
        return quick_campaign_at_2_6(work, target, 5)

    c, text = campaign(5)
    assert c.machine_factor() is None and "this machine" not in text, text  # nothing in the ledger to scale
    (rec,) = (work / "data" / "quick" / "R2.60").glob("seed*.json")
    slow = json.loads(rec.read_text())
    slow["core_seconds"] *= 10.0
    rec.write_text(json.dumps(slow))
    c, text = campaign(10)
    tot = L.totals(work / "data" / "quick")
    assert tot["2.60"] == {"avalanches": 10, "runs": 2, "core_seconds": pytest.approx(slow["core_seconds"] + c.core_seconds)}
    # this campaign's one segment, a new run's first, on this machine: a later segment's cost per avalanche
    here = c.core_seconds / 5 / NEW_RUN_OVERHEAD
    assert c.machine_factor() == pytest.approx(here / (slow["core_seconds"] / 5))
    assert c.cost_per_avalanche(tot, "2.60") == pytest.approx(here)  # not the ledger's, many times as much
    assert c.cost_per_avalanche(tot, "3.00") == pytest.approx(here * power_law_ratio(3.0, 2.6))
    assert c.expected_seconds("2.60", 1, tot) == pytest.approx(here * 5 * c.load_factor())
    assert c.expected_seconds("2.60", 0, tot) == pytest.approx(c.core_seconds * c.load_factor())
    assert re.search(r"this machine ×0\.\d\d the ledger's cost", text), text
    c.here = {"3.00": (5, 50.0)}  # an R the ledger never measured: its prediction is a bound, not the machine
    assert c.machine_factor() is None


def test_a_queue_stops_reading_the_ledger_of_a_campaign_with_nothing_left(tmp_path, monkeypatch):
    """run_queue with a campaign that has no run to offer (A) before one whose run takes a while (B): A
    is asked once and then left alone, its ledger not read at every poll while B's run goes on.
    (The campaigns here are stand-ins for the queue's bookkeeping; the run is a real process.)"""
    import subprocess
    import sys
    from types import SimpleNamespace

    import campaign.driver as drv

    reads = {}
    real_totals = L.totals
    monkeypatch.setattr(L, "totals", lambda d: reads.__setitem__(d.name, reads.get(d.name, 0) + 1) or real_totals(d))
    monkeypatch.setattr(drv, "POLL_SECONDS", 0.02)

    class Standin(SimpleNamespace):
        def begin(self):
            return []

        def offer(self, tot, mine, now):
            if self.runs:
                self.runs -= 1
                return drv.Slot(R="3.60", seed=1)
            return None

        def fits(self, R, k, tot, now):
            return True

        def target_met(self, slot, tot, slots):
            return False

        def start(self, slot):
            slot.proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(1.5)"])

        def finish(self, slot, status):
            slot.proc, slot.done = None, True
            self.finished += 1

        def conclude(self):
            pass

    def standin(name, runs):
        return Standin(ledger=tmp_path / name, plan=SimpleNamespace(max_failures=3, dataset=name), runs=runs,
                       failures=0, stopping=False, exhausted=False, tag="", t0=0.0, finished=0)
    a, b = standin("a", 0), standin("b", 1)
    assert drv.run_queue([lambda: a, lambda: b], 2, time.monotonic() + 60) == 0
    assert b.finished == 1 and a.exhausted
    assert reads["a"] <= 3 and reads["b"] > 20, reads  # B is polled all along, A no longer
