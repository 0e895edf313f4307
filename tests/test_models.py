"""The four models of ⟨s⟩(R), fitted by weighted means and by maximum likelihood, on synthetic
avalanches of known truth (geometric sizes)."""

import math
import numpy as np
import pandas as pd
import pytest

from postproc.stats import models as M
from postproc.stats.statistics import per_R

RS = np.round(np.arange(3.4, 4.55, 0.1), 2)
TRUTH = {  # ⟨s⟩(3.4) = 20 for each
    "power_law": {"R_c": 6.7, "gamma": 8.16},
    "exponential": {"R_0_10": 0.768},
    "exp_R2": {"a": 0.5},
    "essential": {"b": 7.0, "R_c": 6.0},
}
THETA = {"power_law": (np.log(20.0) + 8.16 * np.log(3.3), 6.7, 8.16),
         "exponential": (np.log(20.0) - 3.4 * np.log(10) / 0.768, np.log(10) / 0.768),
         "exp_R2": (np.log(20.0) - 0.5 * 3.4**2, 0.5),
         "essential": (np.log(20.0) - 7.0 / (6.0 - 3.4), 7.0, 6.0)}


def synthetic(model, n_per_R, seed, Rs=RS):
    rng = np.random.default_rng(seed)
    mu = np.exp(M.log_mu(model, Rs, THETA[model]))
    rows = [(r, 1 + i // 200, i + 1, int(s)) for r, m in zip(Rs, mu) for i, s in enumerate(rng.geometric(1 / m, n_per_R))]
    return pd.DataFrame(rows, columns=["R", "seed", "index", "size"])


@pytest.fixture(scope="module")
def results():
    out = {}
    with np.errstate(all="ignore"):
        for k, model in enumerate(TRUTH):
            tab = synthetic(model, 1500, seed=10 + k)
            out[model] = M.compare(tab, per_R(tab))
    return out


@pytest.mark.parametrize("model", list(TRUTH))
def test_each_model_recovers_its_parameters_within_its_errors(results, model):
    for method in ("mle", "wls"):
        fit = results[model]["models"][model][method]
        for name, true in TRUTH[model].items():
            assert abs(fit["params"][name] - true) < 3.5 * fit["errors"][name], (method, name, fit["params"], fit["errors"])


@pytest.mark.parametrize("model", ["exponential", "exp_R2", "essential"])
def test_with_enough_data_the_ranking_picks_the_model_that_made_it(results, model):
    assert results[model]["ranking"][0]["model"] == model


def test_a_power_law_is_among_the_best_but_this_range_of_R_cannot_single_it_out(results):
    """18 000 avalanches from the paper's own power law: the essential singularity fits them as well
    (ΔAIC < 2), the exponential and exp_R2 do not: what the design of more data must break."""
    rank = {r["model"]: r["delta_aic"] for r in results["power_law"]["ranking"]}
    assert rank["power_law"] < 2 and rank["exponential"] > 10


def test_the_interface_gives_every_model_its_numbers(results):
    """Each model once, with its two fits and nothing else; the ranking is by the MLE's AIC."""
    res = results["exponential"]
    assert set(res["models"]) == set(M.MODELS)
    for m in M.MODELS:
        assert set(res["models"][m]) == {"wls", "mle"}, m
        for method in ("wls", "mle"):
            for key in ("params", "errors", "chi2", "dof", "chi2_dof", "log_likelihood", "aic", "bic", "n", "at_bound"):
                assert key in res["models"][m][method], (m, method, key)
    assert [r["delta_aic"] for r in res["ranking"]][0] == 0
    assert all(b["delta_aic"] >= a["delta_aic"] for a, b in zip(res["ranking"], res["ranking"][1:]))
    assert [r["aic"] for r in res["ranking"]] == sorted(res["models"][m]["mle"]["aic"] for m in M.MODELS)


def test_the_curve_is_the_closed_form_of_each_model():
    """curve(model, fit, R) from θ, from reported parameters and from a fit: s0/(R_c − R)^γ and
    s0·10^(R/R_0_10) = s0·e^(R/R_0) for the paper's two, and the two others from their formulas."""
    R = np.linspace(3.0, 4.6, 17)
    s0, Rc, gamma, R0_10 = 123.0, 6.7, 8.16, 0.768
    power = s0 / (Rc - R) ** gamma
    expo = s0 * 10 ** (R / R0_10)
    assert np.allclose(M.curve("power_law", {"s0": s0, "R_c": Rc, "gamma": gamma}, R), power, rtol=1e-12)
    assert np.allclose(M.curve("power_law", (np.log(s0), Rc, gamma), R), power, rtol=1e-12)
    assert np.allclose(M.curve("exponential", {"s0": s0, "R_0_10": R0_10}, R), expo, rtol=1e-12)
    assert np.allclose(M.curve("exponential", {"s0": s0, "R_0": R0_10 / np.log(10)}, R), expo, rtol=1e-12)
    assert np.allclose(M.curve("exp_R2", (np.log(s0), 0.5), R), s0 * np.exp(0.5 * R**2), rtol=1e-12)
    assert np.allclose(M.curve("essential", {"ln_s0": np.log(s0), "b": 7.0, "R_c": 6.0}, R),
                       s0 * np.exp(7.0 / (6.0 - R)), rtol=1e-12)
    fit = M.fit_wls("exponential", R, expo, 0.01 * expo)  # exact data: the fit is the closed form
    for f in (fit, fit.to_dict(), {"params": fit.params}):
        assert np.allclose(M.curve("exponential", f, R), expo, rtol=1e-6)


def test_the_paper_shape_is_the_papers_law_through_the_means():
    """On means exactly s0 times the paper's law, paper_shape gives that s0 and χ² = 0; its curve
    is the paper's power law at that s0."""
    R = M.paper.R_RANGE
    mean = 42.0 / (6.7 - R) ** 8.16
    ps = M.paper_shape(R, mean, 0.05 * mean)
    assert ps["s0"] == pytest.approx(42.0, rel=1e-12) and ps["chi2"] == pytest.approx(0.0, abs=1e-18)
    assert np.allclose(M.curve("power_law", ps, R), mean, rtol=1e-12)
    assert ps["dof"] == len(R) - 1 and ps["p_value"] == pytest.approx(1.0)


def test_the_geometric_test_accepts_geometric_sizes_and_rejects_others():
    rng = np.random.default_rng(5)
    assert M.geometric_gof(rng.geometric(1 / 30, 2000))["p_value"] > 0.01
    assert M.geometric_gof(rng.poisson(30, 2000) + 1)["p_value"] < 1e-6


def test_the_small_avalanches_are_counted_against_the_geometric_law(results):
    """Geometric sizes give as many small avalanches as the law (within 3σ, here 12 R pooled); a dip,
    half of the avalanches with s <= 4 taken away at R = 3.6 only, is found there and not elsewhere."""
    small = results["exponential"]["small_s"]
    assert abs(small["all"]["sigmas"]) < 3 and abs(small["all"]["ratio"] - 1) < 3 * small["all"]["ratio_err"]
    assert small["per_R"]["3.40"]["cut"] in (1, 2) and small["per_R"]["4.50"]["cut"] > 20   # ⟨s⟩ 20 and ~570
    rng = np.random.default_rng(7)
    geo = rng.geometric(1 / 40, 3000)
    dip = geo[(geo > 4) | (rng.random(len(geo)) < 0.5)]
    d = M.small_s_summary({"3.60": M.small_s(dip), "3.70": M.small_s(geo)})
    assert d["per_R"]["3.60"]["ratio"] < 0.7 and d["per_R"]["3.60"]["sigmas"] < -4
    assert abs(d["per_R"]["3.70"]["sigmas"]) < 3
    assert d["all"]["observed"] == d["per_R"]["3.60"]["observed"] + d["per_R"]["3.70"]["observed"]
    from postproc.pages.report import distribution_section
    text = "\n".join(distribution_section(results["exponential"]))
    assert "| 3.60 | " in text and "| all | 18" in text and "Figs. 1–3" in text


def test_block_bootstrap_intervals_cover_the_truth_in_about_95_percent_of_replicas():
    """60 small replicas (6 R x 150 avalanches of one run each, exponential truth), 25 bootstrap
    draws each, blocks of 5 avalanches: the 95 % interval of R_0_10 holds 0.768 in 52-60 of them
    (57 expected, binomial s.d. 1.7)."""
    hits, n_rep = 0, 60
    with np.errstate(all="ignore"):
        for k in range(n_rep):
            tab = synthetic("exponential", 150, seed=1000 + k, Rs=RS[::2]).assign(seed=1)
            nz = tab[tab["size"] > 0]
            fit = M.fit_mle("exponential", nz["R"], nz["size"]).to_dict()
            iv = M.bootstrap_intervals(tab, {"exponential": fit}, n_boot=25, seed=k, block=5)["exponential"]["interval"]["R_0_10"]
            hits += iv[0] <= 0.768 <= iv[1]
    assert 52 <= hits <= 60, hits


def test_the_probability_that_the_preferred_model_is_wrong():
    """exp_R2 data, 600 avalanches per R: preferred, and the exponential's chance of having made such
    data is small; with 30 avalanches per R some rival keeps a large chance."""
    with np.errstate(all="ignore"):
        big = synthetic("exp_R2", 600, seed=7, Rs=RS[::2])
        res = M.compare(big, per_R(big), n_lr=15)
        assert res["p_wrong"]["best"] == "exp_R2"
        assert res["p_wrong"]["against"]["exponential"]["p_wrong"] < 0.1
        small = synthetic("exp_R2", 30, seed=8, Rs=RS[::2])
        res = M.compare(small, per_R(small), n_lr=15)
        assert np.nanmax([v["p_wrong"] for v in res["p_wrong"]["against"].values()]) > 0.2


def test_the_bootstrap_band_of_each_curve_brackets_its_fit_and_the_figure_draws_it(tmp_path):
    """30 block-bootstrap replicates of 300 exponential avalanches per R: each model's 95 % band
    holds its own MLE curve over the data's R, and the models figure is drawn from the fits."""
    import matplotlib.pyplot as plt

    from postproc.pages.figures import model_band, plot_models

    tab = synthetic("exponential", 300, seed=3)
    stats = per_R(tab)
    with np.errstate(all="ignore"):
        res = M.compare(tab, stats, n_boot=30)
    grid = np.linspace(RS.min(), RS.max(), 50)
    for m in M.MODELS:
        draws = res["models"][m]["bootstrap_intervals"]["theta_draws"]
        assert len(draws) >= 25
        lo, hi = model_band(m, draws, grid)
        mu = np.exp(M.log_mu(m, grid, res["models"][m]["mle"]["extra"]["theta"]))
        assert np.all(lo <= mu * 1.001) and np.all(mu <= hi * 1.001) and np.all(hi > lo), m
    assert model_band("exponential", draws[:5], grid) is None  # too few draws for a band
    res["ranking"] = M.compare(tab, stats)["ranking"]
    fig, axes = plt.subplots(1, 3)
    plot_models(axes, stats, res)
    assert len(axes[0].collections) >= 4 and len(axes[1].lines) >= 4  # four bands, four residual series
    fig.savefig(tmp_path / "models.png")
    plt.close(fig)


def test_the_crossing_of_a_power_law_is_found_with_its_error():
    from postproc.stats.models import crossing_of_power_law
    x = np.array([0.25, 0.5, 1.0])
    y = 13.0 * x ** -0.6                        # exact: y = 19 at x = (19/13)^(-1/0.6)
    out = crossing_of_power_law(x, y, [0.05, 0.05, 0.05], 19.0, 0.0)
    assert out["x"] == pytest.approx((19.0 / 13.0) ** (-1 / 0.6), rel=1e-12) and out["slope"] == pytest.approx(-0.6)
    assert out["chi2_dof"] == pytest.approx(0.0, abs=1e-20)
    # the target's own error alone: ln x* moves by err/|b|
    alone = crossing_of_power_law(x, y, [1e-9] * 3, 19.0, 0.06)
    assert alone["err_ln"] == pytest.approx(0.06 / 0.6, rel=1e-6)
    # scatter of known size: the error covers the truth about as often as it should
    rng = np.random.default_rng(3)
    pulls = []
    for _ in range(400):
        noisy = y * np.exp(rng.normal(0, 0.07, 3))
        o = crossing_of_power_law(x, noisy, [0.07] * 3, 19.0, 0.0)
        pulls.append((math.log(o["x"]) - math.log((19.0 / 13.0) ** (-1 / 0.6))) / o["err_ln"])
    assert 0.85 < np.std(pulls) < 1.2



def test_the_binomial_crossing_finds_a_known_law_from_few_counts_and_widens_with_their_clustering():
    from postproc.stats.models import crossing_of_log_binomial
    x = np.array([0.25, 0.3, 0.325, 0.4, 0.5])
    truth = lambda x: 0.019 * (x / 0.3) ** -1.0  # noqa: E731  (0.019 at x = 0.3)
    n = np.full(5, 10 ** 8)
    exact = crossing_of_log_binomial(x, np.round(n * truth(x)), n, np.ones(5), 0.019, 0.0)
    assert exact["x"] == pytest.approx(0.3, rel=1e-4) and exact["slope"] == pytest.approx(-1.0, rel=1e-4)
    # a few nulls of 150–250 avalanches, zeros included: the fit's crossing centres on the truth and its error
    # covers it about as often as it should (least squares of ln(k/n) would have to drop every sample with a zero)
    rng = np.random.default_rng(5)
    n = np.array([150, 150, 250, 125, 200])
    lnx, pulls, zeros = [], [], 0
    for _ in range(600):
        k = rng.binomial(n, truth(x))
        if k.sum() == 0:
            continue
        zeros += (k == 0).any()
        o = crossing_of_log_binomial(x, k, n, np.ones(5), 0.019, 0.0)
        lnx.append(math.log(o["x"]))
        pulls.append((o["slope"] + 1.0) / o["slope_err"])
    assert abs(math.exp(np.median(lnx)) - 0.3) < 0.03 and zeros > 100
    assert 0.8 < np.std(pulls) < 1.2 and abs(np.mean(pulls)) < 0.15
    # clustered counts (variance φ times the binomial's) enter as k/φ of n/φ: the slope's error grows by √φ
    k = np.round(np.array([300, 300, 300, 300, 300]) * truth(x) * 10)
    one = crossing_of_log_binomial(x, k, np.full(5, 3000), np.ones(5), 0.019, 0.0)
    four = crossing_of_log_binomial(x, k, np.full(5, 3000), np.full(5, 4.0), 0.019, 0.0)
    assert four["slope"] == pytest.approx(one["slope"]) and four["x"] == pytest.approx(one["x"])
    assert one["chi2_dof"] < 1.0 and four["slope_err"] / one["slope_err"] == pytest.approx(2.0, rel=1e-6)
    for bad in ((np.full(5, 4000), np.full(5, 3000), np.ones(5)), (k, np.full(5, 3000), np.full(5, 0.5)),
                (np.zeros(5), np.full(5, 3000), np.ones(5))):
        with pytest.raises(ValueError, match="binomial crossing needs"):
            crossing_of_log_binomial(x, *bad, 0.019, 0.0)
    # counts that separate (nulls at one x only) have no maximum: an error, not a crossing
    with pytest.raises(ValueError, match="binomial crossing"):
        crossing_of_log_binomial(x, [5, 0, 0, 0, 0], np.full(5, 150), np.ones(5), 0.019, 0.0)
    # a flat line's crossing lies beyond floating point: x* is inf or 0 and nothing overflows
    flat = crossing_of_log_binomial(x[:3], [3, 3, 3], [150, 150, 150], np.ones(3), 0.0201, 0.0)
    assert flat["x"] in (math.inf, 0.0) and abs(flat["slope"]) < 1e-6
    # a point without nulls so far out that its p underflows to 0 adds nothing: the crossing is the other two's
    two = crossing_of_log_binomial([1.0, 2.0], [50, 10], [100, 100], np.ones(2), 0.2, 0.05)
    far = crossing_of_log_binomial([1.0, 2.0, 1e300], [50, 10, 0], [100, 100, 100], np.ones(3), 0.2, 0.05)
    assert far["x"] == pytest.approx(two["x"], rel=1e-9) and far["err_ln"] == pytest.approx(two["err_ln"], rel=1e-9)
    assert far["slope"] == pytest.approx(math.log(0.2) / math.log(2.0), rel=1e-9)
    assert math.isnan(far["chi2_dof"]) and math.isnan(two["chi2_dof"])  # nor is it a degree of freedom


def test_the_binomial_crossings_errors_follow_least_squares_at_large_counts_and_grow_with_overdispersion():
    from postproc.stats.models import crossing_of_log_binomial, crossing_of_power_law
    x = np.array([0.25, 0.3, 0.4, 0.5])
    n = np.full(4, 10 ** 6)
    law = 0.2 * (x / 0.3) ** -1.5
    k = np.round(n * law * np.array([1.0, 1.01, 0.99, 1.01]))  # about 5 binomial errors off the law at each x
    glm = crossing_of_log_binomial(x, k, n, np.ones(4), 0.2, 0.05)
    q = k / n
    wls = crossing_of_power_law(x, q, np.sqrt((1 - q) / (n * q)), 0.2, 0.05)
    # with many counts ln(k/n) is Gaussian with the binomial's error: the two fits, and their errors, agree
    assert glm["x"] == pytest.approx(wls["x"], rel=1e-3) and glm["err_ln"] == pytest.approx(wls["err_ln"], rel=0.02)
    assert glm["chi2_dof"] == pytest.approx(wls["chi2_dof"], rel=0.05) and glm["chi2_dof"] > 10.0
    # the scatter beyond the binomial scales the inverse Fisher information by the Pearson χ²/dof: the same
    # counts entered as k/φ of n/φ with φ large enough to leave χ²/dof below 1 give the unscaled error × √φ
    phi = 1000.0
    unscaled = crossing_of_log_binomial(x, k, n, np.full(4, phi), 0.2, 0.0)
    assert unscaled["chi2_dof"] < 1.0 and unscaled["slope"] == pytest.approx(glm["slope"], rel=1e-9)
    assert glm["slope_err"] == pytest.approx(unscaled["slope_err"] / math.sqrt(phi) * math.sqrt(glm["chi2_dof"]), rel=1e-6)
    exact = crossing_of_log_binomial(x, np.round(n * law), n, np.ones(4), 0.2, 0.0)
    assert exact["chi2_dof"] < 1.0 and exact["slope_err"] < glm["slope_err"] / 3


def test_crossings_that_agree_give_one_factor_and_crossings_that_do_not_are_told_apart():
    from postproc.stats.models import common_crossing
    same = common_crossing([0.3, 0.3, 0.3], [0.1, 0.2, 0.4])
    assert same["x"] == pytest.approx(0.3) and same["chi2"] == pytest.approx(0.0, abs=1e-20) and same["dof"] == 2
    assert same["err_ln"] == pytest.approx((1 / 0.1 ** 2 + 1 / 0.2 ** 2 + 1 / 0.4 ** 2) ** -0.5)
    # two crossings 2σ apart (ln x 0.4 apart, errors 0.1·√2 each): χ² = 4 on 1 dof, the mean's error scaled by 2
    e = 0.1 * math.sqrt(2)
    apart = common_crossing([0.3, 0.3 * math.exp(0.4)], [e, e])
    assert apart["chi2"] == pytest.approx(4.0) and apart["p"] == pytest.approx(0.0455, abs=1e-3)
    assert apart["err_ln"] == pytest.approx(0.1 * 2.0)
    assert apart["x"] == pytest.approx(0.3 * math.exp(0.2)) and list(apart["z"]) == pytest.approx([-math.sqrt(2), math.sqrt(2)])
    with pytest.raises(ValueError, match="two or more"):
        common_crossing([0.3], [0.1])



def test_a_refit_from_a_nearby_start_reaches_the_maximum_without_polish():
    """The bootstraps refit each replicate from the full fit's θ without the Nelder–Mead polish.  These
    counts and sums per R are a block-bootstrap replicate of the published physics' avalanches (R =
    3.4-4.5) on which the unscaled L-BFGS-B stopped at its start, 1.7 below the maximum of ln L."""
    Rs = np.round(np.arange(3.4, 4.51, 0.1), 2)
    n = [504, 235, 253, 272, 293, 288, 277, 284, 285, 291, 289, 297]
    S = [25652, 14214, 22034, 28860, 41727, 63158, 79552, 116561, 154809, 221060, 296900, 493788]
    start = [-0.809943, 0.40582]  # the exp_R2 fit of all the avalanches
    quick, nll_quick = M.fit_suff("exp_R2", Rs, n, S, start, polish=False)
    best, nll_best = M.fit_suff("exp_R2", Rs, n, S, start, polish=True)
    assert nll_quick == pytest.approx(nll_best, abs=1e-4)
    assert nll_quick < M.suff_nll("exp_R2", Rs, n, S)(np.array(start))[0] - 1.0
