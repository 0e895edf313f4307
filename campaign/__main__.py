"""./run campaign [--hours H] [--preset P [P ...]] [--jobs J] [--R R ...] [--dataset NAME] [--dry-run] [-- SNAKEMAKE ARGS]

Starts new runs (seeds never used in the ledger for that preset and R) of the plan in
config.yaml's `campaign` section, J at a time, through Snakemake, and writes each finished
segment's avalanches to data/<dataset>/ at once.  It stops by itself when the budget of H hours
has no room for another segment (a running segment is let finish), when every target is met, or
on SIGTERM/Ctrl-C (the running segments are lost, nothing else).  One line per finished segment:
the ledger's totals per R, core-hours, and the time left to the targets at the measured rate.
Arguments after `--` go to Snakemake, e.g. `-- --profile profiles/slurm` on a cluster.
Several presets are a queue within the one budget (`--preset fast_N1000 fast_N3000 fast_hyst`,
issue 11's): a job slot that a preset cannot use (its targets are covered by the segments running,
or its next segments would not fit the budget) goes to the next one, so no core stands idle while
the last runs of a preset finish.
With --dry-run it prints, for each plan, the data set it fills, the physics hash it renders, the plan,
the ledger's avalanches and runs per R and the core-hours left to the targets, and starts nothing.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from decks.params import format_R
from decks.provenance import physics_hash, physics_record
from postproc.storage import ledger as L
from postproc.storage.ledger import LedgerError
from settings.config import ConfigError, read_raw

from .driver import Campaign, run_queue
from .plan import Plan, load_plan, predicted_cost


def only_R(plan, Rs):
    """The plan restricted to the hole sizes Rs (all of it for None); an R not in it is refused."""
    if not Rs:
        return plan
    keep = [format_R(r) for r in Rs]
    missing = [r for r in keep if r not in plan.R]
    if missing:
        raise ConfigError(f"--R {' '.join(missing)}: not in campaign.plans.{plan.preset}.R ({', '.join(plan.R)})")
    return plan.__class__(**{**plan.__dict__, "R": tuple(keep), "target": {r: plan.target[r] for r in keep}})


def dry_run(plan: Plan, cfg: dict, ledger: Path, jobs: int, out=None) -> None:
    """Print what a campaign of `plan` would fill and what is left of it, starting nothing and writing nothing:
    the data set, the physics hash the campaign renders (Campaign's physics_hash of `cfg`, with the engine's
    version line that the data set's dataset.json records, since the installed engine is not run), the plan,
    the ledger's avalanches and runs per R, and the core-hours to the targets at the ledger's cost per
    avalanche (postproc.storage.ledger.totals; at an R not measured, campaign.plan.predicted_cost's upper bound)."""
    def say(text):
        print(text, file=out or sys.stdout)
    ds_path = Path(ledger) / L.DATASET_FILE
    say(f"dry run: data set {plan.dataset} ({ledger}), preset {plan.preset}; nothing is started or written")
    if ds_path.is_file():
        ds = L.dataset_record(ledger)
        h = physics_hash(cfg, ds["liggghts_version"])
        if h != ds.get("physics_hash"):
            verdict = f"not the data set's {str(ds.get('physics_hash'))[:12]}: the campaign would refuse to add to it"
        else:
            try:  # the file exists, so open_dataset only compares
                L.open_dataset(ledger, {"dataset": plan.dataset, "preset": plan.preset, "physics_hash": h,
                                        "liggghts_version": ds["liggghts_version"], "physics": physics_record(cfg)})
                verdict = "the data set's"
            except LedgerError as exc:
                verdict = f"the campaign would refuse: {exc}"
        say(f"physics hash {h} (with the engine version line of {ds_path}): {verdict}")
    else:
        say(f"physics hash: not computed: {ds_path} does not exist yet, and the hash holds the installed engine's "
            "version line, which a dry run does not run the engine to read")
    say(f"plan: runs of {plan.run_avalanches} avalanches in segments of {plan.segment_avalanches} "
        f"({plan.segments_per_run} a run), at most {plan.max_failures} failed segments in a row")
    tot = L.totals(ledger)
    measured = Campaign.measured_costs(tot)
    left, bound, unpriced = 0.0, False, []
    say("R     target  avalanches  runs  to go  core-s per avalanche  core-h to target")
    for r in plan.R:
        n, runs = tot.get(r, {}).get("avalanches", 0), tot.get(r, {}).get("runs", 0)
        need = max(0, plan.target[r] - n)
        c = predicted_cost(r, measured)
        if c is None:
            cost, hours = "not priced", ("-" if need else "0.00")
            if need:
                unpriced.append(r)
        else:
            at_most = "" if r in measured else "<= "
            bound = bound or (need > 0 and bool(at_most))
            cost, hours = f"{at_most}{c:.1f}", f"{at_most}{need * c / 3600.0:.2f}"
            left += need * c
        say(f"{r:<5} {plan.target[r]:>6}  {n:>10}  {runs:>4}  {need:>5}  {cost:<20}  {hours}")
    other = sorted(set(tot) - set(plan.R), key=float)
    if other:
        say("also in the ledger, avalanches (runs): " + ", ".join(f"{r}: {tot[r]['avalanches']} ({tot[r]['runs']})"
                                                                  for r in other))
    why = "nothing is measured in the ledger" if not measured else "at or beyond the paper's R_c"
    say(f"to target: {'at most ' if bound else ''}{left / 3600.0:.2f} core-h ({left / 3600.0 / jobs:.2f} h on {jobs} "
        "job(s)) at the ledger's cost per avalanche" + (" (<=: an upper bound from the nearest measured R)" if bound else "")
        + (f", over the R priced; R {' '.join(unpriced)} not priced ({why})" if unpriced else ""))


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    extra = []
    if "--" in argv:
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1:]
    ap = argparse.ArgumentParser(prog="./run campaign", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hours", type=float, default=1.0, help="budget of wall time [h] (default 1)")
    ap.add_argument("--preset", nargs="+", default=[None],
                    help="preset(s) whose plans to run, as a queue (default: campaign.preset)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="runs at a time (default: the cores)")
    ap.add_argument("--R", type=float, nargs="+", default=None, help="only these hole sizes of the plan")
    ap.add_argument("--dataset", default=None,
                    help="ledger folder name under data/ (default: the plan's dataset, else the preset)")
    ap.add_argument("--config", default="config.yaml")
    ap.add_argument("--data", default="data", help="folder of the ledgers (default data/)")
    ap.add_argument("--dry-run", action="store_true",
                    help="print each plan's data set, physics hash, ledger and cost to target; start nothing")
    args = ap.parse_args(argv)
    if args.hours <= 0 or args.jobs < 1:
        ap.error("--hours must be positive and --jobs at least 1")
    if len(args.preset) > 1 and args.dataset:
        ap.error("--dataset names the ledger of one preset, not of several")
    deadline = time.monotonic() + 3600.0 * args.hours
    try:
        raw = read_raw(args.config)
        plans = [(only_R(plan, args.R), cfg) for plan, cfg in (load_plan(raw, preset, args.dataset)
                                                               for preset in args.preset)]  # all checked before any runs
        filled = [plan.dataset for plan, _ in plans]
        twice = sorted({d for d in filled if filled.count(d) > 1})
        if twice:
            raise ConfigError(f"the queue's plans fill one data set twice ({', '.join(twice)}): run one of them at a time")
        ledger = Path(args.data)
        if args.dry_run:
            for plan, cfg in plans:
                dry_run(plan, cfg, ledger / plan.dataset, args.jobs)
            return 0

        def maker(plan, cfg):
            return lambda: Campaign(plan=plan, cfg=cfg, workdir=Path.cwd(), ledger=ledger / plan.dataset, jobs=args.jobs,
                                    hours=max(0.0, (deadline - time.monotonic()) / 3600.0), snakemake_args=extra)
        return run_queue([maker(plan, cfg) for plan, cfg in plans], args.jobs, deadline)
    except (ConfigError, LedgerError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
