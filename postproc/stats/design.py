"""The price of a decision between the models of ⟨s⟩(R): how many avalanches, at which R, and
what they cost.

    python -m postproc.stats.design DATA... [--json] [--target-delta-aic 10] [--prob 0.95] [--R-max 5.0]
                              [--truth data|paper] [--sims 100] [--plan-yaml F] [--question TRUTH:RIVAL ...]
                              [--at R ... [--N 25 50 ...]]

DATA are ledger folders (data/<dataset>, whose records give the cost) or avalanche CSVs.

The candidate truths are the four models of postproc.stats.models (power law, exponential, exp_R2,
essential) with the maximum-likelihood parameters of the data (`--truth data`, needs three or
more values of R).  With fewer, or with `--truth paper`, the truth is the paper's power law
(R_c = 6.7, γ = 8.16) through the measured ⟨s⟩ at the R with most avalanches, and each rival is
the member of its family closest to it (least squares of ln⟨s⟩ on the paper's R = 3.4 … 4.5): the
hardest rivals the paper's own range leaves.

A design adds non-null avalanches to the data: N at each R of a grid from 3.4 to R_hi in steps of
0.1 (`grid`), or N at each of three or four equally spaced R from 3.4 to R_hi (`three`, `four`),
for R_hi from the paper's 4.5 up to --R-max in steps of 0.25.  A design *decides* when, whichever
candidate made the data, it beats every rival it can be told from by ΔAIC ≥ target with
probability ≥ --prob; the pairs to decide are those the grid to --R-max can decide at all (three
values of R, say, fit any three-parameter model exactly, and decide nothing between two of them).  That probability is
estimated by simulation (geometric sizes with the truth's mean at each R; every model refitted by
maximum likelihood).  N is predicted from the Asimov data set (the expected sums: its ΔAIC is the
median's, and it is fast) with the spread of a pilot simulation, then confirmed by simulation.

A rival that contains the truth as a limit (a power law or an essential singularity with R_c far
away imitates an exponential) cannot be beaten by more than the AIC penalty of its extra
parameter, 2: such pairs, and pairs whose Asimov ΔAIC stays below the target at any N up to
--n-max, are reported as `undecidable` and left out of the decision.  (Against an exponential the
data can only push R_c away, which is a bound, not a decision.)

The cost: core-seconds per avalanche at each R, from the ledger's records, proportional to ⟨s⟩(R)
of the reference model (the best truth) when extrapolated (the flow is most of an avalanche's
time, so this over-prices the small R and under-prices nothing by much); null avalanches, which
cost but do not inform the fit, at the probability the data measure at that R or else the
paper's, log-linear between 0.20 at R = 3.4 and 0.019 at 4.4.  The cheapest deciding design is
printed with its per-R totals in the form of config.yaml's campaign plans (`--plan-yaml`).

`--at R [R ...]` prices avalanches added at those R past the paper's alone, N per R for each N of
--N: the probability that the power law beats exp_R2 and the exponential, and each of them the power
law, and the lower bound on R_c that the data give should exp_R2 be the truth (`design_at`).

`--question TRUTH:RIVAL` (repeatable) prices narrower questions instead: that truth beating that
one rival, on the grids to R = 4.5 and to --R-max (`exp_R2:exponential`, say: does ln⟨s⟩ bend
like R²?).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from postproc.base import paper
from postproc.base.avalanche_csv import TableError, read_tables
from postproc.base.binomial import binomial_error
from postproc.stats.models import MODELS, N_PARAMS, curve, fit_suff, log_mu, rc_lower_bound, start
from runfiles.atomic import write_text_atomic

PAPER_R = paper.R_RANGE
PAPER_POWER = paper.POWER_LAW
PAPER_NULL = paper.NULL_PROB
NULL_CLIP = (0.005, 0.5)
STEP = 0.1
# rival -> the models it contains as a limit: s0/(R_c − R)^γ and s0 exp[b/(R_c − R)] become s0 e^(R/R_0)
# as R_c → ∞ with γ/R_c (b/R_c²) = 1/R_0 fixed, so an exponential truth never beats them by more
# than the AIC penalty of the extra parameter (their bounds only postpone the limit)
NESTS = {"power_law": {"exponential"}, "essential": {"exponential"}}


class DesignError(ValueError):
    pass


# ---------------------------------------------------------------- data and cost

@dataclass
class Data:
    R: np.ndarray         # values of R with data
    n: np.ndarray         # non-null avalanches at each
    S: np.ndarray         # their summed sizes
    total: np.ndarray     # all avalanches (nulls included)
    null_prob: np.ndarray
    cost_R: float | None = None          # R of the measured cost
    core_s_per_avalanche: float | None = None
    preset: str = "design"               # the ledger's preset: the name of the campaign plan

    def at(self, R: float) -> int | None:
        hit = np.flatnonzero(np.isclose(self.R, R))
        return int(hit[0]) if len(hit) else None


def load(paths, cost: float | None = None, cost_R: float | None = None) -> Data:
    """Avalanches of ledger folders or CSVs; the cost per avalanche from the ledger records (at the
    R with most core-seconds), or as given."""
    from postproc.storage.ledger import LedgerError, dataset_record, load as load_ledger

    tables, records, presets = [], [], set()
    for p in map(Path, paths):
        if p.is_dir():
            try:
                t, rec = load_ledger([p])
                presets.add(dataset_record(p)["preset"])  # the data set's, which its plan is named after
            except LedgerError as exc:
                raise DesignError(str(exc)) from exc
            tables.append(t)
            records += rec
        else:
            try:
                tables.append(read_tables([p]))
            except TableError as exc:
                raise DesignError(str(exc)) from exc
    table = pd.concat(tables, ignore_index=True)
    g = table.groupby("R")
    R = np.array(sorted(g.groups), dtype=float)
    n = np.array([(g.get_group(r)["size"] > 0).sum() for r in R], dtype=float)
    S = np.array([g.get_group(r)["size"].sum() for r in R], dtype=float)
    total = np.array([len(g.get_group(r)) for r in R], dtype=float)
    data = Data(R, n, S, total, 1.0 - n / total)
    if cost is not None:
        data.core_s_per_avalanche, data.cost_R = float(cost), float(cost_R if cost_R is not None else R[np.argmax(total)])
    elif records:
        rec = pd.DataFrame(records).groupby("R").agg(core_seconds=("core_seconds", "sum"), avalanches=("avalanches", "sum"))
        best = rec.core_seconds.idxmax()
        data.cost_R, data.core_s_per_avalanche = float(best), float(rec.core_seconds[best] / rec.avalanches[best])
        data.preset = presets.pop() if len(presets) == 1 else "design"
    return data


def null_prob(data: Data, R: float) -> float:
    i = data.at(R)
    if i is not None and data.total[i] >= 50:
        return float(data.null_prob[i])
    (r1, p1), (r2, p2) = PAPER_NULL
    lp = math.log(p1) + (R - r1) * (math.log(p2) - math.log(p1)) / (r2 - r1)
    return float(np.clip(math.exp(lp), *NULL_CLIP))


# ---------------------------------------------------------------- truths

def truths_from_data(data: Data) -> dict:
    """Each model's maximum-likelihood θ on the data (sufficient statistics)."""
    if len(data.R) < 3:
        raise DesignError(f"the data have {len(data.R)} value(s) of R; fitting the models needs 3 (use --truth paper)")
    mean = data.S / data.n
    sem = mean / np.sqrt(data.n)
    out = {}
    for m in MODELS:
        th, _ = fit_suff(m, data.R, data.n, data.S, start(m, data.R, mean, sem), polish=True)
        out[m] = th
    return out


def truths_from_paper(data: Data) -> dict:
    """The paper's power law through the measured ⟨s⟩ at the best-measured R, and each rival's
    closest member (least squares of ln μ on R = 3.4 … 4.5)."""
    i = int(np.argmax(data.n))
    R0, mu0 = data.R[i], data.S[i] / data.n[i]
    Rc, g = PAPER_POWER["R_c"], PAPER_POWER["gamma"]
    power = np.array([math.log(mu0) + g * math.log(Rc - R0), Rc, g])
    target = log_mu("power_law", PAPER_R, power)
    out = {"power_law": power}
    from scipy import optimize

    for m in MODELS:
        if m == "power_law":
            continue
        mean = np.exp(target)
        th0 = start(m, PAPER_R, mean, mean * 0.05)
        res = optimize.least_squares(lambda th: log_mu(m, PAPER_R, th) - target, th0)
        out[m] = res.x
    return out


# ---------------------------------------------------------------- designs

@dataclass
class Design:
    family: str
    R_hi: float
    R: np.ndarray      # every R of the design (data's R and the added ones)
    base_n: np.ndarray  # non-null avalanches already there
    add_w: np.ndarray   # 1 where N is added

    def counts(self, N: float) -> np.ndarray:
        return self.base_n + np.round(N * self.add_w)


def designs(data: Data, R_max: float, R_lo: float = 3.4) -> list[Design]:
    out = []
    his = np.round(np.arange(PAPER_R[-1], R_max + 1e-9, 0.25), 2)
    if not np.isclose(his[-1], R_max):
        his = np.r_[his, R_max]
    for R_hi in his:
        grid = np.round(np.arange(R_lo, R_hi + 1e-9, STEP), 2)
        spaced = {k: np.unique(np.round(np.round(np.linspace(R_lo, R_hi, k) / STEP) * STEP, 2)) for k in (3, 4)}
        for family, add in (("grid", grid), ("three", spaced[3]), ("four", spaced[4])):
            R = np.unique(np.r_[data.R, add])
            base = np.array([data.n[data.at(r)] if data.at(r) is not None else 0.0 for r in R])
            w = np.isin(np.round(R, 2), np.round(add, 2)).astype(float)
            out.append(Design(family, float(R_hi), R, base, w))
    return out


# ---------------------------------------------------------------- the decision

def _aic(model: str, nll: float) -> float:
    return 2 * N_PARAMS[model] + 2 * nll


def asimov(truths: dict, truth: str, R, n, fits: dict | None = None, rivals=None) -> dict:
    """ΔAIC of each rival against the truth on the expected data (S = n μ): the median's.  With
    `fits`, each rival's best θ on those data is put there (the start of its fits to simulations)."""
    mu = curve(truth, truths[truth], R)
    S = n * mu
    keep = n > 0
    R, n, S = R[keep], n[keep], S[keep]
    _, nll_t = fit_suff(truth, R, n, S, truths[truth])
    out = {}
    for q in (rivals if rivals is not None else MODELS):
        if q == truth:
            continue
        starts = [truths[q], start(q, R, mu[keep], mu[keep] / np.sqrt(n))]
        th_q, nll_q = min((fit_suff(q, R, n, S, th) for th in starts), key=lambda r: r[1])
        out[q] = _aic(q, nll_q) - _aic(truth, nll_t)
        if fits is not None:
            fits[q] = th_q
    return out


def simulate_sums(rng, n, mu, sims: int) -> np.ndarray:
    """Sums of n geometric sizes (s ≥ 1, mean μ) at each R, `sims` replicas: n + NegBin(n, 1/μ)."""
    n = np.asarray(n, dtype=float)
    out = np.zeros((sims, len(n)))
    has = n > 0
    out[:, has] = n[has] + rng.negative_binomial(n[has], 1.0 / mu[has], size=(sims, int(has.sum())))
    return out


def decision_probability(truths: dict, truth: str, R, n, target: float, sims: int, seed: int,
                         rivals=None, spread: bool = False) -> dict:
    """Per rival, the fraction of simulated data sets (made by `truth`) in which the truth beats it
    by ΔAIC ≥ target; and the fraction in which it beats all `rivals` at once."""
    rng = np.random.default_rng(seed)
    rivals = [q for q in (rivals if rivals is not None else MODELS) if q != truth]
    starts: dict = {}
    asimov(truths, truth, R, n, starts, rivals)  # each rival starts from its best imitation of the truth
    mu = curve(truth, truths[truth], R)
    keep = n > 0
    R, n = R[keep], n[keep]
    sums = simulate_sums(rng, n, mu[keep], sims)
    delta = {q: [] for q in rivals}
    for S in sums:
        _, nll_t = fit_suff(truth, R, n, S, truths[truth])
        for q in rivals:
            nll_q = fit_suff(q, R, n, S, starts[q])[1]
            delta[q].append(_aic(q, nll_q) - _aic(truth, nll_t))
    won = np.array([np.asarray(delta[q]) >= target for q in rivals])
    out = {"per_rival": {q: float(w.mean()) for q, w in zip(rivals, won)}, "all": float(won.all(axis=0).mean()),
           "sims": sims}
    if spread:
        # robust: the interquartile range of a normal is 1.349 σ
        out["sd"] = {q: float(np.subtract(*np.percentile(delta[q], [75, 25])) / 1.349) for q in rivals}
    return out


def decidable_pairs(truths: dict, design: Design, target: float, n_max: float) -> dict:
    """truth -> the rivals it can be told from: not one that contains the truth as a limit (NESTS),
    and Asimov ΔAIC ≥ target at N = n_max."""
    out = {}
    for t in truths:
        d = asimov(truths, t, design.R, design.counts(n_max))
        out[t] = {q: v for q, v in d.items() if v >= target and t not in NESTS.get(q, ())}
    return out


def _median_N(truths, design, t, q, target, n_max) -> float:
    """The N at which the Asimov ΔAIC of truth t against q reaches the target (bisection in log N)."""
    base = design.counts(0)
    if (base > 0).sum() >= max(N_PARAMS.values()) and asimov(truths, t, design.R, base, rivals=[q])[q] >= target:
        return 0.0
    lo, hi = 1.0, n_max
    while hi / lo > 1.03:
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if asimov(truths, t, design.R, design.counts(mid), rivals=[q])[q] >= target else (mid, hi)
    return hi


def required_N(truths: dict, design: Design, target: float, prob: float, sims: int, n_max: float,
               pairs: dict, seed: int = 7, max_steps: int = 8) -> dict:
    """The smallest N (non-null avalanches added per R of the design) with which every truth beats
    every rival of `pairs` by ΔAIC ≥ target in a fraction ≥ prob of the simulations.

    The Asimov data give each pair's median N; a pilot simulation there gives the spread of ΔAIC,
    which grows as √N, so that median − z·spread = target predicts N; simulations at the
    prediction confirm it, and N grows by 15 % until they do (the reported probability is the
    simulated one, with its binomial error)."""
    from scipy import stats

    if not any(pairs.values()):
        return {"N": None, "reason": "no pair to decide"}
    z = float(stats.norm.ppf(prob))
    medians = {(t, q): _median_N(truths, design, t, q, target, n_max) for t, qs in pairs.items() for q in qs}
    if max(medians.values()) >= n_max:
        return {"N": None, "reason": f"not decided with N ≤ {n_max:g} per R"}

    def simulate_at(N, k=sims):
        return {t: decision_probability(truths, t, design.R, design.counts(N), target, k, seed, list(qs),
                                        spread=True) for t, qs in pairs.items() if qs}

    N_med = max(max(medians.values()), 10.0)
    pilot = simulate_at(N_med, max(20, sims // 2))
    predicted = N_med
    for (t, q), m in medians.items():
        sd = pilot[t]["sd"][q]
        lo, hi = max(m, 1.0), n_max
        while hi / lo > 1.03:  # median(N) − z sd √(N / N_med) ≥ target
            mid = math.sqrt(lo * hi)
            ok = asimov(truths, t, design.R, design.counts(mid), rivals=[q])[q] - z * sd * math.sqrt(mid / N_med) >= target
            lo, hi = (lo, mid) if ok else (mid, hi)
        predicted = max(predicted, hi)
    N = float(math.ceil(predicted))
    for step in range(max_steps):
        probs = simulate_at(N)
        worst = min(p["all"] for p in probs.values())
        if worst >= prob:
            err = binomial_error(worst, sims)
            return {"N": N, "worst_probability": worst, "worst_probability_err": err, "probabilities": probs,
                    "asimov_median_N": {f"{t} vs {q}": v for (t, q), v in medians.items()}, "predicted_N": predicted,
                    "confirm_steps": step + 1}
        N = float(math.ceil(N * 1.15))
    return {"N": None, "reason": f"simulations at N = {N:g} still below probability {prob}"}


def _need_cost(data: Data) -> None:
    if data.core_s_per_avalanche is None:
        raise DesignError("no cost: give ledger folders (their records hold the core-seconds) or --cost-per-avalanche")


def cost_of(design: Design, N: float, data: Data, ref_theta, ref_model: str) -> dict:
    """Added avalanches (nulls included) per R, and their core-hours."""
    _need_cost(data)
    mu = curve(ref_model, ref_theta, design.R)
    mu_ref = float(curve(ref_model, ref_theta, [data.cost_R])[0])
    per = data.core_s_per_avalanche * mu / mu_ref
    added_nonnull = np.round(N * design.add_w)
    total = design.counts(N)
    nulls = np.array([null_prob(data, r) for r in design.R])
    added = np.ceil(added_nonnull / (1 - nulls))
    target = np.array([data.total[data.at(r)] if data.at(r) is not None else 0.0 for r in design.R]) + added
    return {"R": [round(float(r), 2) for r in design.R], "added_avalanches": added.astype(int).tolist(),
            "target_avalanches": target.astype(int).tolist(), "nonnull_total": total.astype(int).tolist(),
            "core_s_per_avalanche": per.tolist(), "core_hours": float(np.sum(added * per) / 3600.0)}


def truths_and_reference(data: Data, truth_mode: str) -> tuple[dict, str, str, str]:
    """The truths, the model whose ⟨s⟩(R) prices the avalanches (the paper's power law, or the best
    fit), the truth mode used and a note: data with fewer than 3 R cannot fit the models, so their
    truths are the paper's (through their measured ⟨s⟩) and the note says so."""
    note = ""
    if truth_mode == "data" and len(data.R) < 3:
        truth_mode = "paper"
        note = f"the data have {len(data.R)} value(s) of R: the truths are the paper's power law and its closest rivals"
    truths = truths_from_data(data) if truth_mode == "data" else truths_from_paper(data)
    ref = "power_law" if truth_mode == "paper" else min(
        MODELS, key=lambda m: _aic(m, fit_suff(m, data.R, data.n, data.S, truths[m])[1]))
    return truths, ref, truth_mode, note


def design_all(data: Data, truth_mode: str, target: float, prob: float, R_max: float, sims: int,
               n_max: float = 1e6) -> dict:
    _need_cost(data)
    truths, ref, truth_mode, note = truths_and_reference(data, truth_mode)
    ds = designs(data, R_max)
    # the pairs every design must decide: those the richest design (every R to R_max) can decide
    richest = max((d for d in ds if d.family == "grid"), key=lambda d: d.R_hi)
    pairs = decidable_pairs(truths, richest, target, n_max)
    rows = []
    for d in ds:
        own = decidable_pairs(truths, d, target, n_max)
        missing = sorted(f"{t} vs {q}" for t, qs in pairs.items() for q in qs if q not in own[t])
        if missing:
            req = {"N": None, "reason": "cannot decide " + ", ".join(missing)}
        else:
            req = required_N(truths, d, target, prob, sims, n_max, pairs)
        row = {"family": d.family, "R_hi": d.R_hi, "R_added": [round(float(r), 2) for r in d.R[d.add_w > 0]], **req}
        if req["N"] is not None:
            row["cost"] = cost_of(d, req["N"], data, truths[ref], ref)
        rows.append(row)
    priced = [r for r in rows if "cost" in r]
    best = min(priced, key=lambda r: r["cost"]["core_hours"]) if priced else None
    undecidable = {t: sorted(set(MODELS) - set(qs) - {t}) for t, qs in pairs.items()}
    return {"truth": truth_mode, "note": note, "reference_model": ref,
            "truths": {m: list(map(float, th)) for m, th in truths.items()},
            "decided": {t: sorted(qs) for t, qs in pairs.items()}, "undecidable": undecidable,
            "target_delta_aic": target, "prob": prob, "sims": sims, "R_max": R_max,
            "cost": {"R": data.cost_R, "core_s_per_avalanche": data.core_s_per_avalanche},
            "designs": rows, "cheapest": best, "preset": data.preset}


def parse_question(text: str) -> tuple[str, str]:
    """'TRUTH:RIVAL' -> (truth, rival), both model names."""
    truth, sep, rival = text.partition(":")
    if not sep or truth not in MODELS or rival not in MODELS or truth == rival:
        raise DesignError(f"--question {text!r}: give TRUTH:RIVAL, two different models of {', '.join(MODELS)}")
    return truth, rival


def price_questions(data: Data, truth_mode: str, questions, target: float, prob: float, R_max: float,
                    sims: int, n_max: float = 1e6) -> dict:
    """One question at a time, on the grid to the paper's R = 4.5 and to R_max: the N per R (and its
    core-hours) with which TRUTH beats RIVAL alone by ΔAIC ≥ target with probability ≥ prob."""
    _need_cost(data)
    truths, ref, truth_mode, note = truths_and_reference(data, truth_mode)
    grids = [d for d in designs(data, R_max) if d.family == "grid" and (np.isclose(d.R_hi, PAPER_R[-1])
                                                                         or np.isclose(d.R_hi, R_max))]
    rows = []
    for t, q in questions:
        for d in grids:
            req = required_N(truths, d, target, prob, sims, n_max, {t: [q]})
            row = {"truth": t, "rival": q, "R_hi": d.R_hi, **req}
            if req["N"] is not None:
                row["core_hours"] = cost_of(d, req["N"], data, truths[ref], ref)["core_hours"]
            rows.append(row)
    return {"truth": truth_mode, "note": note, "reference_model": ref,
            "truths": {m: list(map(float, th)) for m, th in truths.items()}, "target_delta_aic": target, "prob": prob, "sims": sims,
            "cost": {"R": data.cost_R, "core_s_per_avalanche": data.core_s_per_avalanche}, "questions": rows}


# ---------------------------------------------------------------- avalanches added at chosen R only

AT_N = (25, 50, 100, 200, 400)  # non-null avalanches added at each chosen R, the ladder `design_at` prices
# the questions past the paper's range (truth, rivals): does the power law beat the laws that never
# diverge, and does either of them beat the power law
AT_QUESTIONS = (("power_law", ("exp_R2", "exponential")), ("exp_R2", ("power_law",)), ("exponential", ("power_law",)))


def design_at(data: Data, at, target: float, sims: int, ns=AT_N, seed: int = 11) -> dict:
    """The price of adding N non-null avalanches at each R of `at` alone, for each N of `ns`: with the
    maximum-likelihood fits of the data as truths, the probability that each truth of AT_QUESTIONS beats
    its rivals by ΔAIC ≥ target, and, should the power law lose (exp_R2 the truth), the one-sided 95 %
    lower bound on R_c [d_ave] that the data then give (models.rc_lower_bound: median over the
    simulations, and half the 16-84 % range as its spread).  Cost as `cost_of`."""
    _need_cost(data)
    at = np.round(np.asarray(sorted(at), dtype=float), 2)
    if (at <= PAPER_R[-1]).any():
        raise DesignError(f"--at {', '.join(f'{r:g}' for r in at)}: give R past the paper's {PAPER_R[-1]:g}")
    truths, ref, truth_mode, note = truths_and_reference(data, "data")
    if truth_mode != "data":
        raise DesignError(f"--at needs data at 3 or more R to fit the models ({note})")
    R = np.unique(np.r_[data.R, at])
    base = np.array([data.n[data.at(r)] if data.at(r) is not None else 0.0 for r in R])
    d = Design("at", float(at.max()), R, base, np.isin(np.round(R, 2), at).astype(float))
    rng = np.random.default_rng(seed)
    rows = []
    for N in ns:
        n = d.counts(N)
        won = {}
        for t, rivals in AT_QUESTIONS:
            p = decision_probability(truths, t, d.R, n, target, sims, seed, list(rivals))
            won.update({f"{t} beats {q}": v for q, v in p["per_rival"].items()})
        keep = n > 0
        mu = curve("exp_R2", truths["exp_R2"], d.R)[keep]
        bounds = []
        for S in simulate_sums(rng, n[keep], mu, sims):
            theta, _ = fit_suff("power_law", d.R[keep], n[keep], S, truths["power_law"])
            bounds.append(rc_lower_bound(d.R[keep], n[keep], S, theta, polish=False)["bound"])
        lo, med, hi = np.percentile(bounds, [16, 50, 84])
        rows.append({"N": int(N), "won": won, "won_err": binomial_error(0.5, sims),
                     "rc_bound_if_exp_R2": float(med), "rc_bound_spread": float((hi - lo) / 2),
                     "cost": cost_of(d, N, data, truths[ref], ref)})
    return {"at": [float(r) for r in at], "truths": {m: list(map(float, th)) for m, th in truths.items()},
            "reference_model": ref, "target_delta_aic": target, "sims": sims, "rows": rows, "preset": data.preset,
            "cost": {"R": data.cost_R, "core_s_per_avalanche": data.core_s_per_avalanche}}


def chosen_at(res: dict, prob: float) -> dict | None:
    """The smallest N of a `design_at` ladder with which every question is decided with probability ≥ prob."""
    return next((r for r in res["rows"] if min(r["won"].values()) >= prob), None)


def at_text(res: dict, prob: float) -> str:
    keys = list(res["rows"][0]["won"]) if res["rows"] else []
    lines = [f"N non-null avalanches added at each of R = {', '.join(f'{r:g}' for r in res['at'])} alone; "
             f"truths: the data's maximum-likelihood fits; ΔAIC ≥ {res['target_delta_aic']:g}; "
             f"{res['sims']} simulations per N (P ± {res['rows'][0]['won_err'] if res['rows'] else 0:.2f} at most); "
             f"cost scaled with ⟨s⟩ of {res['reference_model']}", "",
             "   N  core-h  " + "  ".join(f"P({k})" for k in keys) + "  R_c bound if exp_R2"]
    for r in res["rows"]:
        lines.append(f"{r['N']:>4}  {r['cost']['core_hours']:>6.1f}  "
                     + "  ".join(f"{r['won'][k]:>{len(k) + 3}.2f}" for k in keys)
                     + f"  {r['rc_bound_if_exp_R2']:.2f} ± {r['rc_bound_spread']:.2f}")
    best = chosen_at(res, prob)
    if best is None:
        lines += ["", f"no N of the ladder decides every question with probability ≥ {prob:g}"]
    else:
        lines += ["", f"chosen: N = {best['N']} (every question decided with probability ≥ {prob:g}), "
                      f"{best['cost']['core_hours']:.1f} core-hours; as a campaign plan:",
                  plan_yaml({"family": "at", "R_hi": max(res["at"]), "cost": best["cost"]}, res["preset"]).rstrip()]
    return "\n".join(lines)


def truth_line(res: dict) -> str:
    return f"truths: {res['truth']}" + (f" ({res['note']})" if res["note"] else "")


def questions_text(res: dict) -> str:
    lines = [f"{truth_line(res)}; cost scaled with ⟨s⟩ of {res['reference_model']}",
             f"each truth against one rival: ΔAIC ≥ {res['target_delta_aic']:g} with probability ≥ {res['prob']:g} "
             f"({res['sims']} simulations per point)", "",
             "truth        rival        R_hi  N per R (non-null)  core-hours  P"]
    for r in res["questions"]:
        head = f"{r['truth']:<12} {r['rival']:<12} {r['R_hi']:<5.2f}"
        if r["N"] is None:
            lines.append(f"{head} {r['reason']}")
        else:
            lines.append(f"{head} {r['N']:>19.0f}  {r['core_hours']:>10.4g}  "
                         f"{r['worst_probability']:.2f} ± {r['worst_probability_err']:.2f}")
    return "\n".join(lines)


def plan_yaml(best: dict, name: str = "design") -> str:
    """The design as an entry of config.yaml's campaign.plans (named by the preset it prices)."""
    c = best["cost"]
    return (f"    {name}:  # postproc.stats.design: {best['family']} to R = {best['R_hi']}, "
            f"{c['core_hours']:.0f} core-h more\n"
            f"      R: [{', '.join(f'{r:g}' for r in c['R'])}]\n"
            f"      target: [{', '.join(str(t) for t in c['target_avalanches'])}]\n")


def text(res: dict) -> str:
    und = "; ".join(f"{t} vs {', '.join(q)}" for t, q in res["undecidable"].items() if q) or "none"
    lines = [truth_line(res),
             f"decision: the true model beats each rival it can be told from by ΔAIC ≥ {res['target_delta_aic']:g} "
             f"with probability ≥ {res['prob']:g} ({res['sims']} simulations per point)",
             f"undecidable by AIC (the rival contains the truth as a limit, or needs N > n-max): {und}",
             f"cost: {res['cost']['core_s_per_avalanche']} core-s per avalanche at R = {res['cost']['R']}, "
             f"scaled with ⟨s⟩ of {res['reference_model']}", "",
             "family  R_hi  N per R (non-null)  core-hours  worst P"]
    for r in res["designs"]:
        if r["N"] is None:
            lines.append(f"{r['family']:<7} {r['R_hi']:<5.2f} {r['reason']}")
        else:
            lines.append(f"{r['family']:<7} {r['R_hi']:<5.2f} {r['N']:>19.0f}  {r['cost']['core_hours']:>10.4g}"
                         f"  {r['worst_probability']:.3f} ± {r['worst_probability_err']:.3f}")
    if res["cheapest"]:
        b = res["cheapest"]
        lines += ["", f"cheapest: {b['family']} to R = {b['R_hi']}: {b['N']:.0f} more non-null avalanches at each of "
                  f"R = {', '.join(f'{r:g}' for r in b['R_added'])}; {b['cost']['core_hours']:.4g} core-hours",
                  "as a campaign plan (replace the entry of config.yaml's campaign.plans):",
                  plan_yaml(b, res["preset"]).rstrip()]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("data", nargs="+", help="ledger folders (data/<dataset>) or avalanche CSVs")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--target-delta-aic", type=float, default=10.0)
    ap.add_argument("--prob", type=float, default=0.95)
    ap.add_argument("--R-max", type=float, default=5.0)
    ap.add_argument("--truth", choices=("data", "paper"), default="data")
    ap.add_argument("--sims", type=int, default=100, help="simulated data sets per design point (binomial error 0.022 at 0.95)")
    ap.add_argument("--n-max", type=float, default=1e6,
                    help="a pair whose Asimov ΔAIC stays below the target at this N per R is undecidable")
    ap.add_argument("--cost-per-avalanche", type=float, help="core-seconds per avalanche (instead of the ledger's)")
    ap.add_argument("--cost-R", type=float, help="the R at which --cost-per-avalanche was measured")
    ap.add_argument("--plan-yaml", help="write the cheapest design as a campaign plan entry here")
    ap.add_argument("--question", action="append", default=[], metavar="TRUTH:RIVAL",
                    help="price only this pair (repeatable), on the grids to R = 4.5 and to --R-max")
    ap.add_argument("--at", type=float, nargs="+", metavar="R",
                    help="price N avalanches added at these R past the paper's alone (N of --N)")
    ap.add_argument("--N", type=int, nargs="+", default=list(AT_N), help="the ladder of N per R that --at prices")
    args = ap.parse_args(argv)
    if not 0 < args.prob < 1 or args.sims < 20:
        print("error: --prob must lie in (0, 1) and --sims be at least 20", file=sys.stderr)
        return 2
    try:
        questions = [parse_question(q) for q in args.question]
        data = load(args.data, args.cost_per_avalanche, args.cost_R)
        with np.errstate(all="ignore"):
            if args.at:
                res = design_at(data, args.at, args.target_delta_aic, args.sims, args.N)
                best = chosen_at(res, args.prob)
                if args.plan_yaml and best:
                    write_text_atomic(args.plan_yaml, plan_yaml({"family": "at", "R_hi": max(res["at"]),
                                                                 "cost": best["cost"]}, res["preset"]))
                print(json.dumps(res, indent=2, default=float) if args.json else at_text(res, args.prob))
                return 0
            if questions:
                res = price_questions(data, args.truth, questions, args.target_delta_aic, args.prob, args.R_max,
                                      args.sims, args.n_max)
                print(json.dumps(res, indent=2, default=float) if args.json else questions_text(res))
                return 0
            res = design_all(data, args.truth, args.target_delta_aic, args.prob, args.R_max, args.sims, args.n_max)
    except DesignError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if args.plan_yaml and res["cheapest"]:
        write_text_atomic(args.plan_yaml, plan_yaml(res["cheapest"], res["preset"]))
    print(json.dumps(res, indent=2, default=float) if args.json else text(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
