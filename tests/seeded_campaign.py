"""`python -m campaign` with new runs' seeds from a fixed stream instead of `secrets`:
`python tests/seeded_campaign.py STREAM [campaign args]`, run in a copy of the project (its cwd).
A campaign test then runs the same seeds on every machine: a seed whose run trips a guard on this build
of the engine trips it in every run of the test."""

import os
import random
import runpy
import sys

sys.path.insert(0, os.getcwd())  # the copy's packages, not those beside this file

import campaign.driver as drv  # noqa: E402
from campaign.plan import SEED_RANGE  # noqa: E402

stream = random.Random(int(sys.argv.pop(1)))


def new_seed(used: set[int]) -> int:
    while (s := stream.randrange(*SEED_RANGE)) in used:
        pass
    return s


drv.new_seed = new_seed  # the driver imported the name: replace it there
sys.argv[0] = "campaign"
runpy.run_module("campaign", run_name="__main__", alter_sys=True)
