"""The verdict past the paper's range (postproc.pages.verdict): the committed page is what the ledger gives,
and its two statistics are checked on synthetic avalanches of known truth."""

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from postproc.stats import models

from postproc.pages import verdict

REPO = Path(__file__).resolve().parent.parent


def test_the_committed_verdict_page_is_what_the_ledger_and_the_predictions_give():
    pred = json.loads((REPO / "docs" / "predictions.json").read_text(encoding="utf-8"))
    page, fig = verdict.build(REPO / "data", pred)
    assert (REPO / "docs" / "beyond.md").read_text(encoding="utf-8") == page, \
        "docs/beyond.md is stale: run `snakemake --cores 2 docs` and commit it"
    committed = json.loads((REPO / "docs" / "beyond.json").read_text(encoding="utf-8"))
    assert committed == json.loads(json.dumps(fig["summary"])), \
        "docs/beyond.json is stale: run `snakemake --cores 2 docs` and commit it"


def _table(model, theta, Rs, per_R, seed):
    rng = np.random.default_rng(seed)
    i = np.arange(per_R)
    rows = [pd.DataFrame({"R": R, "seed": 1 + i // 50, "index": i % 50 + 1,  # runs of 50 avalanches
                          "size": rng.geometric(1.0 / float(models.curve(model, theta, [R])[0]), per_R)})
            for R in Rs]
    return pd.concat(rows, ignore_index=True)


RS = np.round(np.arange(3.4, 5.01, 0.1), 2)


def test_the_lower_bound_on_R_c_lies_below_a_true_power_laws_R_c():
    truth = (math.log(3.8e5), 6.46, 7.98)
    table = _table("power_law", truth, RS, 300, seed=1)
    fit = verdict.fits(table)["power_law"]
    b = verdict.rc_lower_bound(table, fit)
    assert not b["at_top"] and 5.0 < b["bound"] < truth[1] < fit.params["R_c"] + 3 * fit.errors["R_c"]
    assert b["bound"] < b["mle"]


def test_data_of_an_exponential_rank_it_first_and_bound_R_c_only_from_below():
    truth = (-7.01, 3.187)
    table = _table("exponential", truth, RS, 300, seed=2)
    fitted = verdict.fits(table)
    rank = verdict.ranking_wrong(table, fitted, n_boot=20)
    assert rank["best"] == "exponential" and rank["replicates"] == 20 and len(rank["rc_draws"]) == 20
    assert fitted["exp_R2"].aic - fitted["exponential"].aic > 10
    b = verdict.rc_lower_bound(table, fitted["power_law"])
    assert not b["at_top"] and b["bound"] > 6.0  # no divergence in the data: a bound far above their R


def test_few_data_bound_R_c_between_their_largest_R_and_the_fit():
    truth = (math.log(3.8e5), 6.46, 7.98)
    table = _table("power_law", truth, np.round(np.arange(3.4, 3.71, 0.1), 2), 30, seed=3)
    b = verdict.rc_lower_bound(table, verdict.fits(table)["power_law"])
    assert 3.7 < b["bound"] <= b["mle"]


def test_the_answer_names_the_nearest_prediction_first_and_what_the_aic_rules_out():
    """A measurement exactly at exp_R2's frozen prediction, and fits whose AICs are known: the answer puts
    exp_R2 first at 0σ, rules out the model 12 above, and does not tell apart the one 1 above."""
    band = lambda m: {"mean": m, "bands": {"68": [0.9 * m, 1.1 * m]}}  # noqa: E731
    pred = {"physics_hash": "h", "fit_range": [3.4, 4.5], "avalanches": {"3.40": 600, "4.50": 300},
            "models": {"power_law": {"at": {"4.75": band(5000.0)}}, "exponential": {"at": {"4.75": band(3000.0)}},
                       "exp_R2": {"at": {"4.75": band(4000.0)}}, "essential": {"at": {"4.75": band(4500.0)}}}}
    meas = {"4.75": {"n": 160, "runs": 4, "mean": 4000.0, "sem": 300.0, "enough": True},
            "5.00": {"n": 20, "runs": 1, "mean": 9000.0, "sem": 2000.0, "enough": False}}
    fit = lambda aic: type("Fit", (), {"aic": aic})()  # noqa: E731
    fitted = {"power_law": fit(101.0), "exponential": fit(112.0), "exp_R2": fit(100.0), "essential": fit(104.0)}
    s = verdict.summary(pred, meas, fitted, {"bound": 6.6, "at_top": False, "mle": 7.3}, 3.4, 5.0, ["d"])
    text = " ".join(verdict.answer(s))
    assert "give ⟨s⟩ = 4000 ± 300, 0.0σ from `exp_R2`'s frozen prediction; `essential`'s is" in text
    assert "`exponential`'s is +2.4σ." in text
    assert "At R = 5.00, 20 avalanches in 1 run are too few for a σ" in text
    assert "Over R = 3.40–5.00, by maximum likelihood, `exp_R2` ranks first by AIC, and `power_law` is +1.0, `essential` is +4.0 and `exponential` is +12.0." in text
    assert text.startswith("The data do not decide whether ⟨s⟩ diverges at a finite R_c: `power_law` and `exp_R2` differ by 1.0")
    assert "A ΔAIC over 10 rules out `exponential`." in text
    assert "A ΔAIC under 2 does not tell `power_law` apart from `exp_R2`." in text
    assert ("in AIC. If ⟨s⟩ diverges as a power law, its fit over R = 3.40–5.00 puts R_c ≥ 6.60 (one-sided 95 %, "
            "profile likelihood). At R = 4.75") in text


def test_the_answer_says_a_divergence_is_decided_only_beyond_the_aic_that_decides_it():
    four = lambda pl, e2: {"power_law": pl, "essential": pl + 3, "exp_R2": e2, "exponential": e2 + 20}  # noqa: E731
    assert verdict.divergence_text(four(100.0, 115.0)) == "The data favour a finite R_c: `power_law` leads `exp_R2` by 15.0 in AIC."
    assert verdict.divergence_text(four(105.0, 100.0)) == ("The data favour no finite R_c: `exp_R2` leads `power_law` "
                                                         "by 5.0 in AIC, short of the 10 that would decide it.")
    assert verdict.divergence_text(four(100.0, 101.5)).startswith("The data do not decide")


def test_the_readmes_brief_tables_each_measured_R_against_every_model_and_marks_what_is_too_early():
    """A summary with one R measured and one too early: the brief gives the models, the divergence and the
    bound in short sentences, then a column per measured R with ⟨s⟩ and every model's σ."""
    s = {"at": {"4.75": {"n": 200, "runs": 4, "mean": 4300.0, "sem": 290.0,
                         "sigmas": {"power_law": -1.2, "exponential": 3.0, "exp_R2": 0.2, "essential": -1.1}},
                "5.00": {"n": 20, "runs": 1, "mean": 9000.0, "sem": 2000.0, "sigmas": None}},
         "aic": {"power_law": 100.1, "essential": 100.0, "exp_R2": 101.2, "exponential": 138.4},
         "rc_bound": "6.53", "rc_at_top": False, "datasets": ["published"], "fit_range": [3.4, 4.5],
         "fit_avalanches": 3925, "low": 3.4, "top": 5.0}
    lines = verdict.brief(s, "docs/beyond.md")
    head, _, text, _ = lines[:4]
    assert "each model was fitted to the 3925 avalanches of `published`'s physics at R = 3.40–4.50, and its ⟨s⟩ frozen" in head
    assert "([beyond.md](docs/beyond.md))." in head
    assert "the 68 % band on our side. The models are `power_law` s0/(R_c − R)^γ, " in head
    assert "`essential` and `exp_R2` differ by 1.2 in AIC." in text
    assert text.startswith("The data do not decide whether ⟨s⟩ diverges at a finite R_c: `essential` and `exp_R2`")
    assert text.endswith("in AIC. If ⟨s⟩ diverges as a power law, its fit over R = 3.40–5.00 puts R_c ≥ 6.53 "
                         "(one-sided 95 %).")
    assert max(len(x.split()) for x in (head + " " + text).split(". ")) < 40
    assert lines[4:] == ["|  | R = 4.75 | R = 5.00 |", "|---|---|---|",
                         "| measured ⟨s⟩ (avalanches) | 4300 ± 290 (200) | 9000 ± 2000 (20) |",
                         "| `power_law` | -1.2σ | too few |", "| `exponential` | +3.0σ | too few |",
                         "| `exp_R2` | +0.2σ | too few |", "| `essential` | -1.1σ | too few |"]


def test_a_bound_at_the_top_of_the_range_is_said_to_be_none():
    s = {"low": 3.4, "top": 5.25, "rc_bound": "none above R = 5.25", "rc_at_top": True}
    assert verdict.bound_text(s, "one-sided 95 %") == ("If ⟨s⟩ diverges as a power law, its fit over R = 3.40–5.25 "
                                                      "does not bound R_c above R = 5.25 (one-sided 95 %).")
    assert verdict.bound_text(dict(s, rc_bound="6.90", rc_at_top=False), "x").endswith("puts R_c ≥ 6.90 (x).")


def test_the_brief_before_any_R_is_measured_gives_the_divergence_without_a_table():
    s = {"at": {}, "aic": {"power_law": 100.1, "essential": 100.0, "exp_R2": 101.2, "exponential": 138.4},
         "rc_bound": "6.53", "rc_at_top": False, "datasets": ["published"], "fit_range": [3.4, 4.5],
         "fit_avalanches": 3925, "low": 3.4, "top": 4.5}
    lines = verdict.brief(s, "docs/beyond.md")
    assert len(lines) == 3 and lines[2].startswith("The data do not decide") and not any(x.startswith("|") for x in lines)
    assert verdict.brief(dict(s, aic={}, rc_bound=None), "docs/beyond.md") == lines[:1]


def test_the_conservation_table_sums_the_measured_runs_and_counts_the_unmeasured():
    """Two runs measured at R = 5.00 and one older run without the measurement: the row counts three runs,
    two measured, sums their jams and problems, and gives the larger of the two longest avalanches."""
    c = lambda jams, exits, sig, spread, problems: {"jams": jams, "disks": [2000], "fill_height_spread_d": spread,  # noqa: E731
                                                    "longest_flow": {"exits": exits, "seconds": 1.0, "sigmas": sig},
                                                    "problems": problems}
    recs = [{"R": 5.0, "conservation": c(30, 44860, -0.4, 0.58, [])},
            {"R": 5.0, "conservation": c(32, 120052, -0.6, 0.65, ["seg002: lost a disk"])}, {"R": 5.0}]
    lines = verdict.conservation_table(recs, ["4.75", "5.00"])
    assert lines[0] == "## The silo through the largest avalanches"
    assert "|  | R = 5.00 |" in lines  # no column for an R without runs
    for row in ("| runs | 3 |", "| runs measured | 2 |", "| jams | 62 |", "| disks in each jam | 2000 |",
                "| largest avalanche (exits) | 120052 |", "| its flow, second half against first | -0.6σ |",
                "| fill height's largest spread (d_ave) | 0.65 |", "| problems | 1 |"):
        assert row in lines, (row, lines)
    assert verdict.conservation_table([], ["5.00"]) == []


def test_the_committed_runs_past_the_papers_range_kept_every_disk_through_avalanches_of_over_1e4():
    """The check of re-injection over the committed runs past R = 4.5: every run measured kept its disks,
    its fill and a steady flow, and the runs at R = 5 hold an avalanche of more than 10^4 disks."""
    pred = json.loads((REPO / "docs" / "predictions.json").read_text(encoding="utf-8"))
    from postproc.storage.ledger import datasets_of_physics, load
    _, records = load(datasets_of_physics(REPO / "data", pred["physics_hash"]))
    past = [r["conservation"] for r in records if float(r["R"]) > 4.5 and "conservation" in r]
    assert past and all(c["problems"] == [] and len(c["disks"]) == 1 for c in past), past
    at5 = [r["conservation"]["longest_flow"]["exits"] for r in records
           if abs(float(r["R"]) - 5.0) < 1e-6 and "conservation" in r]
    assert max(at5) > 10_000
