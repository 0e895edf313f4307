"""The price of a decision (postproc.stats.design): its predicted counts, simulated with the production
fit, give the decision it promised; its paper truths are the paper's."""

import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from postproc.stats import design as D
from postproc.stats import models as M

from conftest import REPO

RS = np.round(np.arange(3.4, 4.55, 0.1), 2)


def one_R_table(path, mean=47.0, n=400, seed=1):
    sizes = np.random.default_rng(seed).geometric(1 / mean, n)
    sizes[::25] = 0  # some nulls
    pd.DataFrame({"R": 3.6, "seed": 1, "index": np.arange(1, n + 1), "size": sizes}).to_csv(path, index=False)
    return path


def test_the_paper_truths_are_the_paper_s_power_law_and_its_closest_rivals(tmp_path):
    data = D.load([one_R_table(tmp_path / "a.csv")], cost=4.7)
    tr = D.truths_from_paper(data)
    assert tr["power_law"][1:] == pytest.approx([6.7, 8.16])
    mu = np.exp(M.log_mu("power_law", [3.6], tr["power_law"]))[0]
    assert mu == pytest.approx(data.S[0] / data.n[0], rel=1e-12)  # through the measured ⟨s⟩
    # the exponential closest to the paper's power law on its range has the paper's own base-10 R_0
    assert math.log(10) / tr["exponential"][1] == pytest.approx(0.768, abs=0.01)
    for m in M.MODELS:  # every rival imitates it within 11 % on the paper's range (the exponential: 10.2 %)
        ratio = np.exp(M.log_mu(m, RS, tr[m]) - M.log_mu("power_law", RS, tr["power_law"]))
        assert np.all(np.abs(ratio - 1) < 0.11), m


def test_an_exponential_cannot_be_told_from_a_far_divergence():
    """An exponential truth is a limit of the power law and of the essential singularity: those
    pairs are never asked to be decided, the rest are."""
    data = D.Data(RS, np.full(len(RS), 200.0), 200.0 * np.exp(0.8 * RS), np.full(len(RS), 220.0), np.full(len(RS), 0.1))
    truths = {"power_law": np.array([13.0, 6.7, 8.16]), "exponential": np.array([0.0, 3.0]),
              "exp_R2": np.array([-1.1, 0.38]), "essential": np.array([-11.4, 88.0, 9.4])}
    d = [x for x in D.designs(data, 4.5) if x.family == "grid"][0]
    pairs = D.decidable_pairs(truths, d, 10.0, 1e6)
    assert "power_law" not in pairs["exponential"] and "essential" not in pairs["exponential"]
    assert "exp_R2" in pairs["exponential"] and "exponential" in pairs["power_law"]


def production_fraction(truth, theta, rival, counts, target, replicas, seed):
    """The fraction of full avalanche tables made by `truth` in which the production fit
    (models.fit_mle, L-BFGS-B on the analytic gradient) prefers it to `rival` by ΔAIC ≥ target."""
    rng = np.random.default_rng(seed)
    hits = 0
    for _ in range(replicas):
        rows = [(r, rng.geometric(1.0 / float(np.exp(M.log_mu(truth, [r], theta[truth]))[0]), int(n)))
                for r, n in zip(RS, counts)]
        R_each = np.concatenate([np.full(len(s), r) for r, s in rows])
        sizes = np.concatenate([s for _, s in rows])
        ft = M.fit_mle(truth, R_each, sizes, theta0=theta[truth], polish=False)
        fq = M.fit_mle(rival, R_each, sizes, theta0=theta[rival], polish=False)
        hits += fq.aic - ft.aic >= target
    return hits / replicas


def test_the_predicted_count_when_simulated_gives_the_decision_it_promised():
    """exp_R2 against the exponential, on the paper's grid, with the paper's truths: the design's N
    makes each win by ΔAIC ≥ 6 in ≥ 95 % of 120 full simulated tables fitted the production way
    (binomial s.d. 2 %: pass above 90 %), and a third of it does not (below 90 %)."""
    data = D.Data(np.array([3.6]), np.array([380.0]), np.array([380.0 * 46.0]), np.array([400.0]), np.array([0.05]),
                  3.6, 4.7)
    truths = D.truths_from_paper(data)
    d = [x for x in D.designs(D.Data(RS, np.zeros(len(RS)), np.zeros(len(RS)), np.zeros(len(RS)), np.zeros(len(RS))), 4.5)
         if x.family == "grid"][0]
    pairs = {"exp_R2": {"exponential"}, "exponential": {"exp_R2"}}
    res = D.required_N(truths, d, 6.0, 0.95, 120, 1e6, pairs)
    N = res["N"]
    assert N is not None and res["worst_probability"] >= 0.95
    counts = d.counts(N)
    with np.errstate(all="ignore"):
        for truth, rival in (("exp_R2", "exponential"), ("exponential", "exp_R2")):
            assert production_fraction(truth, truths, rival, counts, 6.0, 120, seed=11) > 0.90, truth
        assert production_fraction("exp_R2", truths, "exponential", d.counts(N / 3), 6.0, 120, seed=12) < 0.90


def test_the_command_prices_a_ledger_and_refuses_what_it_cannot_price(tmp_path):
    table = one_R_table(tmp_path / "a.csv")
    out = subprocess.run([sys.executable, "-m", "postproc.stats.design", str(table)], cwd=REPO, capture_output=True, text=True)
    assert out.returncode == 1 and "no cost" in out.stderr
    out = subprocess.run([sys.executable, "-m", "postproc.stats.design", str(tmp_path / "missing.csv")], cwd=REPO,
                         capture_output=True, text=True)
    assert out.returncode == 1 and "missing.csv" in out.stderr


def test_the_cheapest_design_is_a_plan_the_campaign_takes():
    import yaml

    from campaign.plan import load_plan
    from settings.config import read_raw

    best = {"family": "grid", "R_hi": 4.5, "cost": {"core_hours": 12.0, "R": [3.4, 3.5, 4.5],
                                                     "target_avalanches": [1200, 900, 700]}}
    raw = read_raw(REPO / "config.yaml")
    raw["campaign"]["plans"]["fast"] = yaml.safe_load(D.plan_yaml(best, "fast"))["fast"]
    plan, _ = load_plan(raw, "fast")
    assert plan.target == {"3.40": 1200, "3.50": 900, "4.50": 700}


def test_a_question_prices_one_pair_and_a_wider_range_needs_fewer_avalanches_per_R(tmp_path):
    """`--question exp_R2:exponential` on six R of exp_R2 data (our ledger's shape): an N per R on the
    grid to 4.5 and to 5.0, the wider range needing fewer; a bad pair is refused by name."""
    rng = np.random.default_rng(5)
    R6 = np.round(np.arange(3.4, 3.95, 0.1), 2)
    rows = [pd.DataFrame({"R": r, "seed": 1, "index": np.arange(1, 301),
                          "size": rng.geometric(1 / float(np.exp(-0.14 + 0.3126 * r * r)), 300)}) for r in R6]
    table = tmp_path / "six.csv"
    pd.concat(rows).to_csv(table, index=False)
    cmd = [sys.executable, "-m", "postproc.stats.design", str(table), "--cost-per-avalanche", "3.8", "--cost-R", "3.6",
           "--sims", "40", "--json", "--question", "exp_R2:exponential"]
    out = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    import json

    res = json.loads(out.stdout)
    by_hi = {q["R_hi"]: q for q in res["questions"]}
    assert set(by_hi) == {4.5, 5.0} and all(q["truth"] == "exp_R2" and q["rival"] == "exponential" for q in by_hi.values())
    assert 0 < by_hi[5.0]["N"] < by_hi[4.5]["N"] and by_hi[5.0]["worst_probability"] >= 0.9
    assert by_hi[4.5]["core_hours"] > 0
    assert all(list(q["asimov_median_N"]) == ["exp_R2 vs exponential"] for q in by_hi.values())  # that pair, that way
    bad = subprocess.run(cmd[:-1] + ["exp_R2:gaussian"], cwd=REPO, capture_output=True, text=True)
    assert bad.returncode == 1 and "exp_R2:gaussian" in bad.stderr


def test_a_question_on_fewer_than_three_R_takes_the_paper_truths_as_the_whole_design_does(tmp_path):
    """One R cannot fit the models: `--question` falls back to the paper's truths (through the measured
    ⟨s⟩) and says so, as the design of every pair does, instead of stopping."""
    table = one_R_table(tmp_path / "a.csv")
    cmd = [sys.executable, "-m", "postproc.stats.design", str(table), "--cost-per-avalanche", "3.8", "--cost-R", "3.6",
           "--sims", "20", "--question", "power_law:exponential"]
    out = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("truths: paper (the data have 1 value(s) of R"), out.stdout
    res = D.price_questions(D.load([table], cost=3.8, cost_R=3.6), "data", [("power_law", "exponential")],
                            10.0, 0.95, 5.0, 20)
    assert res["truth"] == "paper" and res["truths"]["power_law"][1:] == pytest.approx([6.7, 8.16])


def test_avalanches_at_chosen_R_past_the_papers_tell_a_power_law_from_the_laws_that_never_diverge(tmp_path):
    """Synthetic data of known truth: means of a power law with R_c = 6.5 over the paper's 12 R.  Added at
    R = 4.75 and 5.0 alone, more avalanches make the power law beat exp_R2 and the exponential more often,
    and the R_c bound should exp_R2 be the truth lies above the largest R; the cost grows with N."""
    from postproc.stats import design as D
    from postproc.stats.models import curve

    R = np.round(np.arange(3.4, 4.55, 0.1), 2)
    mu = curve("power_law", [np.log(2.0e7), 6.5, 8.0], R)
    n = np.full(len(R), 300.0)
    data = D.Data(R=R, n=n, S=n * mu, total=n / 0.9, null_prob=np.full(len(R), 0.1), cost_R=4.0,
                  core_s_per_avalanche=10.0, preset="synthetic")
    with np.errstate(all="ignore"):
        res = D.design_at(data, [4.75, 5.0], 10.0, 10, ns=(10, 400))
    few, many = res["rows"]
    assert set(few["won"]) == {"power_law beats exp_R2", "power_law beats exponential", "exp_R2 beats power_law",
                               "exponential beats power_law"}
    assert many["won"]["power_law beats exponential"] >= few["won"]["power_law beats exponential"]
    assert many["won"]["power_law beats exp_R2"] > few["won"]["power_law beats exp_R2"]
    assert many["won"]["power_law beats exponential"] >= 0.9
    assert many["rc_bound_if_exp_R2"] > 5.0 and many["rc_bound_spread"] >= 0
    assert many["cost"]["core_hours"] > few["cost"]["core_hours"] > 0
    added = dict(zip(many["cost"]["R"], many["cost"]["added_avalanches"]))
    assert added[4.75] > 0 and added[5.0] > 0 and added[4.0] == 0  # only at the chosen R
    assert D.chosen_at(res, 0.0) is few and D.chosen_at(res, 1.01) is None
    with pytest.raises(D.DesignError, match="past the paper's"):
        D.design_at(data, [4.4, 5.0], 10.0, 20)
