"""./run campaign [--hours H] [--preset P [P ...]] [--jobs J] [--R R ...] [--dataset NAME] [-- SNAKEMAKE ARGS]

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
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from settings.config import ConfigError, read_raw
from decks.params import format_R
from postproc.ledger import LedgerError

from .driver import Campaign, run_queue
from .plan import load_plan


def only_R(plan, Rs):
    """The plan restricted to the hole sizes Rs (all of it for None); an R not in it is refused."""
    if not Rs:
        return plan
    keep = [format_R(r) for r in Rs]
    missing = [r for r in keep if r not in plan.R]
    if missing:
        raise ConfigError(f"--R {' '.join(missing)}: not in campaign.plans.{plan.preset}.R ({', '.join(plan.R)})")
    return plan.__class__(**{**plan.__dict__, "R": tuple(keep), "target": {r: plan.target[r] for r in keep}})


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

        def maker(plan, cfg):
            return lambda: Campaign(plan=plan, cfg=cfg, workdir=Path.cwd(), ledger=ledger / plan.dataset, jobs=args.jobs,
                                    hours=max(0.0, (deadline - time.monotonic()) / 3600.0), snakemake_args=extra)
        return run_queue([maker(plan, cfg) for plan, cfg in plans], args.jobs, deadline)
    except (ConfigError, LedgerError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
