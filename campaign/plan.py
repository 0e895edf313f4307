"""What the campaign runs next: the plan of config.yaml's `campaign` section, and the choice rule.

Rule: the next run goes to the hole size R whose avalanches (in the ledger, plus those the runs
already going there will add) are the smallest fraction of its target.  Equal fractions mean
equal relative statistical errors of ⟨s⟩ across R at the end of any session, which is what the
fits of ⟨s⟩(R) weigh; the expensive large R are not starved by the cheap small ones.  Near the
end of a budget the rule is asked only among the R whose next segment is expected to end in time
(`fits`), so the last hour goes to small R instead of standing idle behind one large R.

The cost per avalanche at an R the ledger has not measured yet is predicted from the nearest
measured R: scaled up with the paper's power law of ⟨s⟩ when R is larger (an avalanche's flow
lasts about as long as ⟨s⟩ is large; its tap and jam wait do not grow, so this is an upper
bound), and not scaled down when R is smaller (the fixed part stays: an upper bound too).
"""

from __future__ import annotations

import secrets
from dataclasses import dataclass

from decks.params import format_R, segment_plan
from postproc.base.paper import POWER_LAW, power_law_ratio
from settings.config import ConfigError, deep_merge, plan_dataset, resolve, section

SEED_RANGE = (10**8, 10**9)  # random nine-digit seeds: runs started on different machines do not collide


@dataclass(frozen=True)
class Plan:
    dataset: str
    preset: str
    R: tuple            # canonical texts, e.g. ('3.40', '3.50')
    target: dict        # R text -> avalanches wanted
    run_avalanches: int
    segment_avalanches: int
    max_failures: int

    @property
    def segments_per_run(self) -> int:
        return segment_plan({"avalanches": self.run_avalanches, "segment_avalanches": self.segment_avalanches})[1]


def load_plan(raw: dict, preset: str | None = None, dataset: str | None = None) -> tuple[Plan, dict]:
    """(the plan, the resolved run config with the campaign's run length) of a raw config mapping."""
    camp = section(raw, "campaign")
    name = preset or camp["preset"]
    plans = camp["plans"]
    if name not in plans:
        raise ConfigError(f"campaign.plans has no entry for preset {name!r} (have: {', '.join(sorted(plans)) or 'none'})")
    entry = plans[name]
    Rs = [format_R(r) for r in entry["R"]]
    target = entry["target"]
    if isinstance(target, list):
        if len(target) != len(Rs):
            raise ConfigError(f"campaign.plans.{name}.target has {len(target)} entries for {len(Rs)} values of R")
        targets = dict(zip(Rs, target))
    else:
        targets = {r: target for r in Rs}
    plan = Plan(dataset=dataset or plan_dataset(raw, name), preset=name, R=tuple(Rs), target=targets,
                run_avalanches=entry.get("run_avalanches", camp["run_avalanches"]),
                segment_avalanches=entry.get("segment_avalanches", camp["segment_avalanches"]),
                max_failures=camp["max_failures"])
    cfg = resolve(raw, name)
    cfg = deep_merge(cfg, {"sweep": {"avalanches": plan.run_avalanches, "segment_avalanches": plan.segment_avalanches}})
    return plan, cfg


def overlay(plan: Plan) -> dict:
    """The config file Snakemake gets on top of config.yaml, so that its runs have the campaign's length."""
    return {"preset": plan.preset,
            "presets": {plan.preset: {"sweep": {"avalanches": plan.run_avalanches,
                                                "segment_avalanches": plan.segment_avalanches}}}}


def next_R(plan: Plan, have: dict, going: dict, fits=None) -> str | None:
    """The R furthest below its target relative to it, or None when every target is met.

    have: R text -> avalanches in the ledger; going: R text -> avalanches the running runs will add;
    fits: if given, a predicate on R, and only the R it accepts are considered."""
    best, best_frac = None, None
    for r in plan.R:
        n = have.get(r, 0) + going.get(r, 0)
        if n >= plan.target[r] or (fits is not None and not fits(r)):
            continue
        frac = n / plan.target[r]
        if best_frac is None or frac < best_frac:
            best, best_frac = r, frac
    return best


def predicted_cost(R: str, measured: dict) -> float | None:
    """Core-seconds per avalanche at R (text): measured there, or an upper bound from the nearest
    measured R (scaled with the paper's power law of ⟨s⟩ if R is larger), or None if nothing is measured.

    measured: R text -> core-seconds per avalanche."""
    if R in measured:
        return measured[R]
    if not measured or float(R) >= POWER_LAW["R_c"]:
        return None  # nothing to scale from, or beyond the paper's law: no prediction
    near = min(measured, key=lambda k: (round(abs(float(k) - float(R)), 9), -float(k)))
    return measured[near] * max(1.0, power_law_ratio(float(R), float(near)))


def new_seed(used: set[int]) -> int:
    while True:
        seed = SEED_RANGE[0] + secrets.randbelow(SEED_RANGE[1] - SEED_RANGE[0])
        if seed not in used:
            return seed

