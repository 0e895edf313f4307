"""The campaign's loop: keep J runs going through Snakemake, and put every finished segment in the ledger.

Each job slot holds one run (a hole size R and a seed never used in the ledger).  The slot asks
Snakemake for the run's next segment (`results/<preset>/runs/R<R>/seed<seed>/seg<k>`: the same
render and simulate rules, profiles and SLURM profile as a sweep, with the campaign's run length
given as an extra config file), and when Snakemake ends the chain's finished prefix is written to
the ledger (postproc.storage.ledger.harvest).  So a stop, a kill -9 or the end of the budget loses the
segments that were running, nothing else; a segment that ended just before a kill reaches the
ledger at the next start, which re-harvests the runs the campaign's journal lists.

A new segment is started only while the budget lasts and only if it is expected to end within it:
its avalanches times the cost per avalanche at its R (measured in the ledger, or predicted from the
nearest measured R, campaign.plan.predicted_cost), scaled to this machine's speed once a segment
here has measured it (the ledger's runs come from machines of different speeds: the results page's
per-R tables give each R's range), times the wall seconds per core-second this campaign has measured
(a shared machine runs slower).  A run whose next segment would end too late
is left for a later campaign (it stays in the journal and is continued then), and its job slot goes
to a new run at an R whose first segment does fit: the R below target that is furthest from it
among those.  Nor does a run go on once its R has its target (ledger plus running segments): it too
is left in the journal, for a campaign with a higher target, so a target is overshot by at most
the segments running when it is reached, not by the rest of a run.  The campaign ends by itself
once nothing fits and its running segments have ended.  A run that fails is kept for inspection
and its finished segments stay in the ledger; `max_failures` failures in a row stop the campaign.
"""

from __future__ import annotations

import fcntl
import json
import os
import platform
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from decks.overhead import PURE_OVERHEAD, check_cuts
from decks.params import derive
from decks.proc import die_with_parent, signal_tree
from decks.provenance import HASHED_FILES, engine_version, machine, normalise, physics_hash, physics_record, project_commit
from decks.render import render_files
from postproc.storage import ledger as L
from runfiles.atomic import write_text_atomic
from settings.config import ConfigError, REPO, target_name

from .plan import Plan, new_seed, next_R, overlay, predicted_cost

POLL_SECONDS = 1.0
NEW_RUN_OVERHEAD = 1.5  # a new run's first segment also relaxes the packing and discharges it once


class PhysicsChanged(L.LedgerError):
    """The decks on disk no longer give the campaign's physics: nothing more can be added."""


JOURNAL = "chains.tsv"  # a campaign's runs, one "R<TAB>seed" line each, in its state folder


def campaigns_dir(workdir: Path) -> Path:
    """results/campaign/: every campaign's journal, overlay and data set lock."""
    return Path(workdir) / "results" / "campaign"


def state_dir(workdir: Path, plan: Plan) -> Path:
    """The campaign's journal and overlay: results/campaign/<dataset>/, or <dataset>@<preset>/ for a plan
    that fills another preset's data set, so that two presets' campaigns never share them."""
    name = plan.dataset if plan.dataset == plan.preset else f"{plan.dataset}@{plan.preset}"
    return campaigns_dir(workdir) / name


def dataset_lock(workdir: Path, dataset: str) -> Path:
    """The lock that one campaign at a time holds on a data set: results/campaign/<dataset>.lock."""
    return campaigns_dir(workdir) / f"{dataset}.lock"


def hold_dataset(workdir: Path, dataset: str):
    """Take the data set's lock for this process, or refuse naming the campaign that holds it.  The lock is
    the kernel's (flock), so a campaign that dies, even by SIGKILL, leaves no stale lock.  Returns the open
    file that holds it: the lock lasts until it is closed."""
    path = dataset_lock(workdir, dataset)
    path.parent.mkdir(parents=True, exist_ok=True)
    fh = open(path, "a+", encoding="utf-8")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        fh.seek(0)
        holder = fh.read().strip() or "a process that wrote nothing yet"
        fh.close()
        raise L.LedgerError(f"data set {dataset} is being filled by another campaign ({holder}; lock {path}): "
                            "two campaigns would draw the same runs, so wait for it to end or stop it") from None
    fh.seek(0)
    fh.truncate()
    fh.write(f"pid {os.getpid()} on {platform.node()}, since {time.strftime('%Y-%m-%d %H:%M:%S %Z')}\n")
    fh.flush()
    return fh


def dataset_journals(workdir: Path, dataset: str) -> list[Path]:
    """The journals of every campaign into one data set (each preset's state_dir), those that exist."""
    root = campaigns_dir(workdir)
    return [j for j in [root / dataset / JOURNAL, *root.glob(f"{dataset}@*/{JOURNAL}")] if j.is_file()]


def read_journal(path: Path) -> list[tuple[str, int]]:
    """The (R text, seed) of each run a journal lists; none when it does not exist."""
    if not path.exists():
        return []
    return [(line.split()[0], int(line.split()[1])) for line in path.read_text(encoding="utf-8").splitlines()
            if line.strip()]


@dataclass
class Slot:
    R: str
    seed: int
    next_segment: int = 0
    proc: subprocess.Popen | None = None
    started: float = 0.0
    log: Path | None = None
    done: bool = False
    campaign: "Campaign | None" = field(default=None, repr=False, compare=False)  # whose run it is


@dataclass
class Campaign:
    plan: Plan
    cfg: dict
    workdir: Path
    ledger: Path
    jobs: int
    hours: float
    snakemake_args: list = field(default_factory=list)
    out: object = sys.stdout

    def __post_init__(self):
        self.workdir = Path(self.workdir)
        self.ledger = Path(self.ledger)
        self.state = state_dir(self.workdir, self.plan)
        self.journal = self.state / JOURNAL
        self.overlay = self.state / "overlay.yaml"
        self.t0 = time.monotonic()
        self.deadline = self.t0 + 3600.0 * self.hours
        self.core_seconds = 0.0
        self.wall_seconds = 0.0  # of the segments this campaign ran: with core_seconds, the machine's load
        self.before: dict = {}  # R text -> core-seconds per avalanche in the ledger as this campaign began
        self.here: dict = {}  # R text -> (avalanches, core-seconds as of later segments) this campaign added
        self.failures = 0
        self.stopping = False
        self.ended = ""  # why run() ended: every target met, budget spent, stopped, failures
        self.waiting: list[Slot] = []  # runs of the journal to continue before new ones start
        self.tag = ""  # "<dataset>: " before each line, when a queue's campaigns run side by side
        self.exhausted = False  # in a queue: nothing running and nothing more to offer (run_queue)
        version = engine_version(self.cfg.get("engine", "liggghts"))  # recorded as liggghts_version, the ledger's key
        self.meta = {
            "dataset": self.plan.dataset, "preset": self.plan.preset,
            "physics_hash": physics_hash(self.cfg, version), "liggghts_version": version,
            "commit": project_commit(self.workdir), **machine(),
            "run_avalanches": self.plan.run_avalanches, "segment_avalanches": self.plan.segment_avalanches,
        }
        self.lock = hold_dataset(self.workdir, self.plan.dataset)
        try:
            L.open_dataset(self.ledger, {k: self.meta[k] for k in ("dataset", "preset", "physics_hash", "liggghts_version")}
                           | {"physics": physics_record(self.cfg)})
        except L.LedgerError:
            self.lock.close()
            raise
        self.state.mkdir(parents=True, exist_ok=True)
        write_text_atomic(self.overlay, yaml.safe_dump(overlay(self.plan), sort_keys=True))

    # ------------------------------------------------------------ bookkeeping
    def say(self, text: str) -> None:
        print(f"[{(time.monotonic() - self.t0) / 60:6.1f} min] {self.tag}{text}", file=self.out, flush=True)

    def chain_dir(self, R: str, seed: int) -> Path:
        return self.workdir / "results" / target_name(self.cfg) / "runs" / f"R{R}" / f"seed{seed}"

    def deck_dir(self, R: str, seed: int) -> Path:
        return self.workdir / "results" / target_name(self.cfg) / "decks" / f"R{R}" / f"seed{seed}"

    def journal_chains(self) -> list[tuple[str, int]]:
        return read_journal(self.journal)

    def used_seeds(self) -> set[int]:
        """The seeds of the ledger and of every journal of its data set (another preset's into it too)."""
        used = {s for seeds in L.used_seeds(self.ledger).values() for s in seeds}
        return used | {s for j in dataset_journals(self.workdir, self.plan.dataset) for _, s in read_journal(j)}

    def verify_deck(self, R: str, seed: int, whole: bool = False) -> None:
        """The deck a run used is the deck the campaign's config renders (no stale physics), and the
        templates on disk still give the physics hash the campaign started with.  With `whole`, for a
        run that is to go on, its params.json must be the config's too: the guards (overlap bounds,
        timeouts) are not physics and not in the hash, so a finished segment run under older guards is
        still the ledger's, but its next segment would run under them (Snakemake, with --rerun-triggers
        mtime, does not re-render a deck that exists).  Keys that only newer code writes into params.json
        do not stop an older run: the hashed deck files decide its physics.  A deck rendered with other
        deck cuts than the config keeps (params.json's `cuts`) is checked against its own cuts, when each
        is in decks.overhead.PURE_OVERHEAD: it is the same physics."""
        changed = ("the templates changed under the running campaign (the physics hash is not the one it started "
                   "with): stop it and start again, as a new data set if the physics changed")
        deck = self.deck_dir(R, seed)
        try:  # with the code this campaign runs: templates edited for newer code may not even render
            if physics_hash(self.cfg, self.meta["liggghts_version"]) != self.meta["physics_hash"]:
                raise PhysicsChanged(changed)
            # Snakemake renders results/<target>/decks/ with the target's name as the deck's preset
            # (rules/common.smk: deck_config), P@ENGINE for an engine other than LIGGGHTS
            p = derive(dict(self.cfg, preset=target_name(self.cfg)), float(R), seed)
            # with the deck cuts the run was rendered with (decks/overhead.py): other pure ones are the same physics
            want = render_files(p, cuts=self.run_cuts(deck / "params.json", p.engine))
        except L.LedgerError:
            raise
        except Exception as exc:  # noqa: BLE001 - any failure to render is a changed template, not a crash
            raise PhysicsChanged(f"{changed} ({type(exc).__name__}: {exc})") from None
        for name in HASHED_FILES:
            have = (deck / name).read_text(encoding="utf-8")
            if normalise(have) != normalise(want[name]):
                raise L.LedgerError(f"{deck / name} is not what the campaign's config renders for R = {R}, seed = "
                                    f"{seed}: the run was rendered from another config (another physics, or another "
                                    "run or segment length in the plan), so nothing more of it is added")
        if whole:
            have, want = json.loads((deck / "params.json").read_text(encoding="utf-8")), json.loads(want["params.json"])
            # a key the run's params.json lacks came with newer code; its deck files, and its cuts, are checked above
            keys = sorted(k for k in have.keys() | want.keys()
                          if k in have and k != "cuts" and have.get(k) != want.get(k))
            if keys:
                raise L.LedgerError(f"{deck / 'params.json'} is not what the campaign's config renders for R = {R}, "
                                    f"seed = {seed} (it differs in {', '.join(keys)}): the run is not continued")

    @staticmethod
    def run_cuts(params: Path, engine: str) -> tuple:
        """The deck cuts a run's params.json records (none if it has no `cuts` key),
        or a LedgerError naming the file if they are not a list of decks.overhead.PURE_OVERHEAD."""
        try:
            cuts = json.loads(params.read_text(encoding="utf-8")).get("cuts", [])
            if not isinstance(cuts, list):
                raise ValueError(f"`cuts` is {cuts!r}, not a list")
            check_cuts(cuts, engine)
        except (OSError, ValueError) as exc:
            raise L.LedgerError(f"{params}: {exc}; nothing of the run is added") from None
        if not set(cuts) <= PURE_OVERHEAD:
            raise L.LedgerError(f"{params}: the deck cuts {', '.join(cuts)} are not all in decks.overhead.PURE_OVERHEAD "
                                "(they change the events of a seed), so nothing of the run is added")
        return tuple(cuts)

    def harvest(self, R: str, seed: int) -> dict | None:
        chain = self.chain_dir(R, seed)
        if not L.finished_segments(chain):
            return None
        self.verify_deck(R, seed)
        return L.harvest(self.ledger, chain, self.meta)

    @staticmethod
    def measured_costs(tot: dict) -> dict:
        """R text -> core-seconds per avalanche in the ledger."""
        return {r: t["core_seconds"] / t["avalanches"] for r, t in tot.items() if t["avalanches"] > 0}

    def machine_factor(self) -> float | None:
        """This machine's speed against the ledger's: the core-seconds of this campaign's segments (a first
        segment's divided by NEW_RUN_OVERHEAD, as expected_seconds prices it) over the ledger's costs as the
        campaign began (`before`) for their avalanches, at the R the ledger had measured (a prediction
        elsewhere is a bound, not a measurement).  The ledger's runs were made on other machines, whose
        speeds differ even under one CPU name.  None before such a segment here."""
        spent = expected = 0.0
        for R, (n, core) in self.here.items():
            if R in self.before:
                spent, expected = spent + core, expected + n * self.before[R]
        return spent / expected if spent > 0 and expected > 0 else None

    def cost_per_avalanche(self, tot: dict, R: str) -> float | None:
        """Core-seconds per avalanche at R on this machine: once a segment here has measured the machine_factor,
        the ledger's cost at R as the campaign began times that factor; at an R only this campaign has measured,
        its cost there; elsewhere the prediction from the nearest R (campaign.plan.predicted_cost), from the
        ledger as it began times the factor, or before any factor from the ledger as it is."""
        f, measured = self.machine_factor(), self.measured_costs(tot)
        if f is not None and R in self.before:
            return self.before[R] * f
        if f is None or R in measured or (c := predicted_cost(R, self.before)) is None:
            return predicted_cost(R, measured)
        return c * f

    def load_factor(self) -> float:
        """Wall seconds per core-second of this campaign's segments (at least 1; 1 before any)."""
        return max(1.0, self.wall_seconds / self.core_seconds) if self.core_seconds > 0 else 1.0

    def progress(self, tot: dict) -> str:
        parts, left, predicted, unpriced = [], 0.0, False, []
        measured = self.measured_costs(tot)
        for r in self.plan.R:
            n = tot.get(r, {}).get("avalanches", 0)
            parts.append(f"{r}:{n}/{self.plan.target[r]}")
            need = max(0, self.plan.target[r] - n)
            if need and measured:
                if (c := self.cost_per_avalanche(tot, r)) is None:
                    unpriced.append(r)  # beyond the paper's law: predicted_cost gives no bound
                    continue
                left += need * c
                predicted = predicted or r not in measured
        ledger_h = sum(t["core_seconds"] for t in tot.values()) / 3600.0
        f = self.machine_factor()
        eta = "unknown" if not measured else (f"{'~' if predicted else ''}{left / 3600.0:.1f} core-h "
                                             f"({left / 3600.0 / self.jobs:.1f} h on {self.jobs} job(s))"
                                             + (f", this machine ×{f:.2f} the ledger's cost" if f is not None else "")
                                             + (f", R {' '.join(unpriced)} not priced" if unpriced else ""))
        return (f"ledger {' '.join(parts)} | {self.core_seconds / 3600.0:.2f} core-h this campaign, "
                f"{ledger_h:.2f} in the ledger | to target: {eta}")

    # ------------------------------------------------------------ running
    def recover(self) -> list[Slot]:
        """Runs of the journal: segments that finished before a kill reach the ledger now, and the runs
        that can go on here (their last segment's restart file is on this machine, and no other
        process is running their next segment) are continued, so a kill loses only what was running."""
        adopted = []
        for R, seed in self.journal_chains():
            try:
                before = L.totals(self.ledger).get(R, {}).get("avalanches", 0)
                held = L.recorded_run(self.ledger, R, seed)
                done = len(L.finished_segments(self.chain_dir(R, seed)))
                # a run all of whose finished segments are in the ledger has nothing to add, whatever the
                # config renders now (its deck is checked again only if it is to go on)
                rec = held if held is not None and held["segments"] == done else self.harvest(R, seed)
            except (L.LedgerError, OSError) as exc:
                self.say(f"recover R={R} seed {seed}: {exc}")
                continue
            if rec is not None and L.totals(self.ledger).get(R, {}).get("avalanches", 0) > before:
                self.say(f"recovered R={R} seed {seed}: {rec['segments']} segments, {rec['avalanches']} avalanches")
            k = rec["segments"] if rec else 0
            if R in self.plan.R and k < self.plan.segments_per_run and self.can_continue(R, seed, k):
                adopted.append(Slot(R=R, seed=seed, next_segment=k))
        if adopted:
            self.say("continuing " + ", ".join(f"R={s.R} seed {s.seed} at seg {s.next_segment}" for s in adopted))
        return adopted

    def can_continue(self, R: str, seed: int, k: int) -> bool:
        chain = self.chain_dir(R, seed)
        if not (self.deck_dir(R, seed) / "params.json").is_file():
            return False
        if k > 0 and not all((chain / f"seg{k - 1:03d}" / f).is_file() for f in ("restart.seg", "state.seg")):
            return False
        try:
            self.verify_deck(R, seed, whole=True)
        except (L.LedgerError, OSError, ValueError) as exc:
            self.say(f"R={R} seed {seed} is not continued: {exc}")
            return False
        lock = chain / f"seg{k:03d}.lock"
        if not lock.exists():
            return True
        with open(lock, "a") as fh:  # held by a running segment (decks.run's flock)?
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                return False
            fcntl.flock(fh, fcntl.LOCK_UN)
        return True

    def expected_seconds(self, R: str, next_segment: int, tot: dict) -> float | None:
        """Wall seconds the segment is expected to take, or None before any cost is measured."""
        c = self.cost_per_avalanche(tot, R)
        if c is None:
            return None
        return c * self.plan.segment_avalanches * (NEW_RUN_OVERHEAD if next_segment == 0 else 1.0) * self.load_factor()

    def fits(self, R: str, next_segment: int, tot: dict, now: float) -> bool:
        expect = self.expected_seconds(R, next_segment, tot)
        return expect is None or now + expect <= self.deadline

    def target_met(self, slot: Slot, tot: dict, slots: list[Slot]) -> bool:
        """Does slot's R have its target from the ledger and the segments running there now?"""
        running = sum(self.plan.segment_avalanches for s in slots if s.proc is not None and s.R == slot.R)
        return tot.get(slot.R, {}).get("avalanches", 0) + running >= self.plan.target[slot.R]

    def new_slot(self, tot: dict, slots: list[Slot], now: float) -> Slot | None:
        going: dict[str, int] = {}
        for s in slots:
            if not s.done:
                left = self.plan.segments_per_run - s.next_segment + (1 if s.proc else 0)
                going[s.R] = going.get(s.R, 0) + left * self.plan.segment_avalanches
        have = {r: t["avalanches"] for r, t in tot.items()}
        R = next_R(self.plan, have, going, fits=lambda r: self.fits(r, 0, tot, now))
        if R is None:
            return None
        return Slot(R=R, seed=new_seed(self.used_seeds() | {s.seed for s in slots}))

    def start(self, slot: Slot) -> None:
        if slot.next_segment == 0 and (slot.R, slot.seed) not in self.journal_chains():
            # the seed is taken from now on, even if nothing reaches the ledger
            with open(self.journal, "a", encoding="utf-8") as fh:
                fh.write(f"{slot.R}\t{slot.seed}\n")
        target = self.chain_dir(slot.R, slot.seed) / f"seg{slot.next_segment:03d}"
        logs = self.state / "logs"
        logs.mkdir(parents=True, exist_ok=True)
        slot.log = logs / f"R{slot.R}_seed{slot.seed}_seg{slot.next_segment:03d}.log"
        # --rerun-triggers mtime: a campaign never re-renders a run that exists (verify_deck checks its physics)
        cmd = [sys.executable, "-m", "snakemake", "--cores", "1", "--rerun-triggers", "mtime", "--config", f"preset={self.plan.preset}",
               "--configfile", str(self.overlay), *self.snakemake_args, "--", str(target.relative_to(self.workdir))]
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep),
                   PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
        with open(slot.log, "w", encoding="utf-8") as fh:
            slot.proc = subprocess.Popen(cmd, cwd=self.workdir, env=env, stdout=fh, stderr=subprocess.STDOUT,
                                         preexec_fn=die_with_parent(signal.SIGTERM))
        slot.started = time.monotonic()

    def finish(self, slot: Slot, status: int) -> None:
        wall = time.monotonic() - slot.started
        seg = slot.next_segment
        slot.proc = None
        before = L.totals(self.ledger)
        try:
            rec = self.harvest(slot.R, slot.seed)
        except (L.LedgerError, OSError) as exc:
            self.say(f"R={slot.R} seed {slot.seed}: not added to the ledger: {exc}")
            rec, status = None, status or 1
            if isinstance(exc, PhysicsChanged):
                self.stopping = True  # every later segment would be refused too
        tot = L.totals(self.ledger)
        added = tot.get(slot.R, {}).get("avalanches", 0) - before.get(slot.R, {}).get("avalanches", 0)
        core = tot.get(slot.R, {}).get("core_seconds", 0.0) - before.get(slot.R, {}).get("core_seconds", 0.0)
        self.core_seconds += core
        if core > 0:
            self.wall_seconds += wall
            if added > 0:
                n, c = self.here.get(slot.R, (0, 0.0))
                self.here[slot.R] = (n + added, c + core / (NEW_RUN_OVERHEAD if seg == 0 else 1.0))
        if status == 0 and rec is not None and rec["segments"] == seg + 1:
            self.failures = 0
            slot.next_segment += 1
            slot.done = slot.next_segment >= self.plan.segments_per_run
            self.say(f"R={slot.R} seed {slot.seed} seg {seg}: +{added} avalanches in {wall:.0f} s | {self.progress(tot)}")
        elif self.stopping:
            slot.done = True
            self.say(f"R={slot.R} seed {slot.seed} seg {seg}: stopped; its finished segments are in the ledger | "
                     f"{self.progress(tot)}")
        else:
            self.failures += 1
            slot.done = True
            self.say(f"R={slot.R} seed {slot.seed} seg {seg} FAILED (status {status}; see {slot.log}); "
                     f"its finished segments stay in the ledger | {self.progress(tot)}")

    def begin(self) -> list[Slot]:
        """Announce the campaign and recover its journal: the runs to continue before new ones start."""
        self.say(f"campaign {self.plan.dataset} (preset {self.plan.preset}, physics {self.meta['physics_hash'][:12]}): "
                 f"{self.jobs} job(s), budget {self.hours:g} h, runs of {self.plan.run_avalanches} avalanches in segments "
                 f"of {self.plan.segment_avalanches}; ledger {self.ledger}")
        for line in L.recover(self.ledger):  # a harvest that a kill stopped, finished or undone first
            self.say(line)
        self.waiting = self.recover()
        self.before = self.measured_costs(L.totals(self.ledger))
        return self.waiting

    def offer(self, tot: dict, slots: list[Slot], now: float) -> Slot | None:
        """The run a free job slot should take for this campaign: a recovered one, else a new one, else None."""
        if self.waiting:
            return self.waiting.pop(0)
        return self.new_slot(tot, slots, now)

    def conclude(self) -> None:
        tot = L.totals(self.ledger)
        failed = self.failures >= self.plan.max_failures
        self.ended = (f"{self.failures} failed segments in a row" if failed else "stopped" if self.stopping else
                      "every target met" if next_R(self.plan, {r: t["avalanches"] for r, t in tot.items()}, {}) is None
                      else "budget spent")
        self.say(f"campaign ends ({self.ended}) | {self.progress(tot)}")
        self.lock.close()  # the data set is free for the next campaign

    def run(self) -> int:
        return run_queue([lambda: self], self.jobs, self.deadline)


def run_queue(queue, jobs: int, deadline: float) -> int:
    """Keep `jobs` runs going over a queue of campaigns (callables, each building the next Campaign when a
    job slot first goes to it).  A free slot goes to the first campaign that has a run for it: a
    recovered run, or a new run at an R below target whose first segment fits the budget.  So the
    next campaign of the queue starts as soon as the ones before it cannot use a slot (their targets
    are covered by the segments running, or their segments would not fit), not when they have ended:
    no slot stands idle while a run of the last campaign finishes.  A stop (SIGTERM, Ctrl-C), a change
    of physics or too many failures in any campaign stops them all.  A campaign that cannot start (its
    ledger holds other physics) is reported and the queue goes on without it.  Returns 2 if one could
    not start, 1 if one ended by failures, else 0."""
    makers = list(queue)
    started: list[Campaign] = []
    slots: list[Slot] = []
    draining = False  # the budget has no room for another segment: no new starts
    stop_all = False
    errors = 0  # campaigns of the queue that could not start
    previous = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)}

    def stop(signum, frame):
        nonlocal stop_all
        stop_all = True
    for s in previous:
        signal.signal(s, stop)
    try:
        while True:
            for s in slots:
                if s.proc is not None and s.proc.poll() is not None:
                    s.campaign.finish(s, s.proc.returncode)
            for c in started:
                if stop_all or c.failures >= c.plan.max_failures:
                    c.stopping = True
            if any(c.stopping for c in started):
                for s in slots:
                    if s.proc is not None and s.proc.poll() is None:
                        signal_tree(s.proc.pid)  # Snakemake alone would let the segment finish
                for s in slots:
                    if s.proc is not None:
                        s.proc.wait()
                        s.campaign.stopping = True  # a segment cut short is "stopped", not a failure
                        s.campaign.finish(s, s.proc.returncode)
                break
            slots = [s for s in slots if not s.done]
            now = time.monotonic()
            if now >= deadline:
                draining = True
            # an exhausted campaign (no runs of its own going, none to offer) stays so: its ledger no
            # longer grows and its budget test only gets harder, so it is not read again
            tots = {id(c): L.totals(c.ledger) for c in started if not c.exhausted}
            while not draining and len(slots) < jobs:
                s = None
                for c in started:
                    if c.exhausted:
                        continue
                    mine = [y for y in slots if y.campaign is c]
                    s = c.offer(tots[id(c)], mine, now)
                    if s is not None:
                        s.campaign = c
                        break
                    c.exhausted = not mine
                if s is None and makers:
                    try:
                        c = makers.pop(0)()
                    except (ConfigError, L.LedgerError) as exc:  # e.g. its ledger holds other physics
                        print(f"error: {exc}", file=sys.stderr, flush=True)
                        errors += 1
                        continue
                    started.append(c)
                    if len(makers) + len(started) + errors > 1:
                        c.tag = f"{c.plan.dataset}: "
                        c.t0 = started[0].t0  # the queue's clock on every line
                    c.begin()
                    tots[id(c)] = L.totals(c.ledger)
                    continue
                if s is None:
                    break
                slots.append(s)
            parked = False
            for s in slots:
                c = s.campaign
                tot = tots[id(c)]
                if s.proc is not None or draining:
                    continue
                if s.next_segment > 0 and c.target_met(s, tot, [y for y in slots if y.campaign is c]):
                    s.done = parked = True  # no avalanches past the target: a raised target continues it
                    c.say(f"R={s.R} seed {s.seed}: R has its {c.plan.target[s.R]} avalanches; the run "
                          f"is left at seg {s.next_segment} for a later campaign")
                    continue
                if not c.fits(s.R, s.next_segment, tot, now):
                    s.done = parked = True  # left in the journal: a later campaign continues it
                    c.say(f"R={s.R} seed {s.seed} seg {s.next_segment}: expected to take "
                          f"{c.expected_seconds(s.R, s.next_segment, tot) / 60:.0f} min, past the budget: "
                          "left for a later campaign")
                    continue
                c.start(s)
            if parked:
                continue  # its job slot may go to a new run whose first segment fits
            if not any(s.proc is not None for s in slots):
                break
            time.sleep(POLL_SECONDS)
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
    for c in started:
        c.conclude()
    return 2 if errors else 1 if any(c.failures >= c.plan.max_failures for c in started) else 0
