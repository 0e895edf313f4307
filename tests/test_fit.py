import json
import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from postproc.stats.models import MODELS, fit_wls, paper_shape
from postproc.stats.statistics import cumulative, histogram, per_R

from conftest import REPO


def noisy(model, R, rel, seed):
    rng = np.random.default_rng(seed)
    s = model(R)
    sigma = rel * s
    return s + rng.normal(0, sigma), sigma


def test_power_law_parameters_are_recovered():
    R = np.arange(3.4, 4.55, 0.1)
    s, sigma = noisy(lambda r: 1e5 / (6.7 - r) ** 8.16, R, 0.03, 1)
    fit = fit_wls("power_law", R, s, sigma)
    assert abs(fit.params["R_c"] - 6.7) < 3 * fit.errors["R_c"]
    assert abs(fit.params["gamma"] - 8.16) < 3 * fit.errors["gamma"]
    assert fit.dof == len(R) - 3 and 0.2 < fit.chi2_dof < 3


def test_exact_power_law_gives_zero_chi2():
    R = np.array([2.6, 2.8, 3.0, 3.2, 3.4])
    s = 40.0 / (4.0 - R) ** 2.0
    fit = fit_wls("power_law", R, s, 0.05 * s)
    assert fit.params["R_c"] == pytest.approx(4.0, rel=1e-4)
    assert fit.params["gamma"] == pytest.approx(2.0, rel=1e-3)
    assert fit.chi2 < 1e-6


def test_exponential_parameters_are_recovered():
    R = np.arange(3.4, 4.55, 0.1)
    s, sigma = noisy(lambda r: 2e-2 * 10 ** (r / 0.768), R, 0.03, 2)  # the paper's base-10 exponential
    fit = fit_wls("exponential", R, s, sigma)
    assert abs(fit.params["R_0_10"] - 0.768) < 3 * fit.errors["R_0_10"]
    assert fit.params["R_0"] == pytest.approx(fit.params["R_0_10"] / np.log(10))
    assert fit.errors["R_0_10"] < 0.05


def test_exponential_data_drive_the_power_law_to_its_bound():
    R = np.array([2.6, 2.8, 3.0, 3.2, 3.4])
    s = 0.05 * np.exp(R / 0.33)
    fit = fit_wls("power_law", R, s, 0.05 * s)
    assert fit.at_bound
    near = fit_wls("power_law", R, 40.0 / (4.0 - R) ** 2.0, 0.05 * 40.0 / (4.0 - R) ** 2.0)
    assert not near.at_bound


def test_too_few_points():
    with pytest.raises(ValueError, match="3 parameters; 2 usable"):
        fit_wls("power_law", [3.4, 3.5], [10.0, 12.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="3 parameters; 2 usable"):  # an R without a standard error is not usable
        fit_wls("power_law", [3.4, 3.5, 3.6], [10.0, 12.0, 14.0], [1.0, 1.0, np.nan])


def test_statistics_of_a_known_table():
    tab = pd.DataFrame({"R": [3.4] * 5 + [3.6] * 3, "seed": 1, "index": range(8),
                        "size": [0, 2, 4, 0, 6, 10, 20, 30], "start": 0.0, "end": 1.0})
    tab["null"] = tab["size"] == 0
    st = per_R(tab).set_index("R")
    assert st.loc[3.4, "null_prob"] == pytest.approx(0.4)
    assert st.loc[3.4, "mean"] == pytest.approx(4.0)
    assert st.loc[3.4, "sem"] == pytest.approx(2.0 / np.sqrt(3))
    assert st.loc[3.4, "mean_all"] == pytest.approx(2.4)
    assert st.loc[3.6, "mean"] == pytest.approx(20.0)


def test_cumulative_and_histogram():
    s, w = cumulative([0, 1, 1, 2, 5])
    assert list(s) == [1, 2, 5] and list(w) == [1.0, 0.5, 0.25]
    edges, counts = histogram([0, 1, 4, 5, 9], 4)
    assert list(edges) == [1, 5, 9] and list(counts) == [2, 1, 1]


def power_law_table(path):
    """Geometric avalanches with ⟨s⟩ = 40/(4 − R)², 400 at each of five R, written to path."""
    rng = np.random.default_rng(3)
    rows = []
    for R in (2.6, 2.8, 3.0, 3.2, 3.4):
        mean = 40.0 / (4.0 - R) ** 2
        for i, s in enumerate(rng.geometric(1 / mean, 400)):
            rows.append((R, 1, i + 1, int(s), 0.0, 1.0, False))
    pd.DataFrame(rows, columns=["R", "seed", "index", "size", "start", "end", "null"]).to_csv(path, index=False)
    return path


def test_fit_cli_json(tmp_path):
    path = power_law_table(tmp_path / "a.csv")
    out = subprocess.run([sys.executable, "-m", "postproc.stats.fit", str(path), "--json"], cwd=REPO,
                         capture_output=True, text=True, check=True)
    res = json.loads(out.stdout)
    assert {"R", "mean", "sem", "n", "null_prob"} <= set(res["per_R"][0])
    pl = res["models"]["power_law"]["wls"]
    assert set(pl["params"]) == {"s0", "R_c", "gamma", "ln_s0"} == set(pl["errors"])
    assert abs(pl["params"]["R_c"] - 4.0) < 4 * pl["errors"]["R_c"]
    ex = res["models"]["exponential"]["wls"]
    assert set(ex["params"]) == {"s0", "ln_s0", "R_0", "R_0_10"} == set(ex["errors"])
    assert res["paper"]["power_law"]["R_c"] == 6.7


def test_fits_json_has_one_entry_per_model_and_no_second_copy(tmp_path):
    """--out-json: the models' results once (their wls and mle fits), no `fits` beside them; each
    weighted fit carries what the reports and docs/results.md read; the bootstrap and P(wrong) when asked."""
    path = power_law_table(tmp_path / "a.csv")
    subprocess.run([sys.executable, "-m", "postproc.stats.fit", str(path), "--out-json", str(tmp_path / "fits.json"),
                    "--bootstrap", "3", "--lr-sims", "2"], cwd=REPO, capture_output=True, text=True, check=True)
    res = json.loads((tmp_path / "fits.json").read_text())
    assert set(res) == {"per_R", "paper", "paper_shape", "models", "ranking", "geometric_gof", "small_s", "p_wrong"}
    assert list(res["models"]) == list(MODELS)
    for m, entry in res["models"].items():
        assert set(entry) == {"wls", "mle", "bootstrap_intervals"}, m
        for method in ("wls", "mle"):
            fit = entry[method]
            assert fit["model"] == m and fit["method"] == method
            assert {"params", "errors", "chi2", "dof", "chi2_dof", "n", "at_bound", "aic"} <= set(fit), (m, method)
            assert fit["dof"] == 5 - len(fit["extra"]["theta"])
            assert fit["chi2_dof"] == pytest.approx(fit["chi2"] / fit["dof"])
        assert len(entry["wls"]["extra"]["covariance"]) == len(entry["wls"]["extra"]["theta"])
    assert [set(r) for r in res["ranking"]] == [{"model", "aic", "delta_aic"}] * 4
    assert {r["model"]: r["aic"] for r in res["ranking"]} == {m: e["mle"]["aic"] for m, e in res["models"].items()}
    assert {"s0", "s0_err", "chi2", "dof", "chi2_dof", "p_value"} <= set(res["paper_shape"])


def test_the_summary_report_and_figure_read_the_one_set_of_results(tmp_path):
    """The text summary, the Markdown report and Fig. 4 show the models' weighted fits (the paper's
    two) and the ranking's maximum-likelihood parameters."""
    import matplotlib.pyplot as plt

    from postproc.pages.figures import plot_mean_vs_R
    from postproc.stats.fit import analyse, text_summary
    from postproc.pages.report import render

    table = pd.read_csv(power_law_table(tmp_path / "a.csv"))
    res = analyse(table)
    pl, ex = res["models"]["power_law"]["wls"], res["models"]["exponential"]["wls"]
    best = res["models"][res["ranking"][0]["model"]]["mle"]
    summary, report = text_summary(res), render(res, "test", "figures")
    r_c = f"{pl['params']['R_c']:.4g} ± {pl['errors']['R_c']:.2g}"
    assert re.search(rf"^power law R_c +{re.escape(r_c)} ", summary, re.M) and f"| power law R_c | {r_c} |" in report
    assert f"{ex['params']['R_0_10']:.4g} ± {ex['errors']['R_0_10']:.2g}" in summary
    assert f"| exponential χ²/dof | {ex['chi2_dof']:.3g} |" in report
    key = next(k for k in best["params"] if k not in ("ln_s0", "s0"))
    assert f"{key} = {best['params'][key]:.4g}" in summary and f"{key} = {best['params'][key]:.4g}" in report
    fig, ax = plt.subplots()
    plot_mean_vs_R(ax, per_R(table), res)
    line = next(li for li in ax.lines if li.get_label().startswith("power law"))
    x, y = line.get_data()
    p = pl["params"]
    assert np.allclose(y, p["s0"] / (p["R_c"] - x) ** p["gamma"], rtol=1e-9)
    assert line.get_label().endswith(f"χ²/dof = {pl['chi2_dof']:.2f}")
    plt.close(fig)


def test_a_fit_without_dof_says_so_in_the_legend():
    from postproc.pages.figures import fit_quality
    assert fit_quality({"chi2_dof": float("nan"), "dof": 0, "n": 3}) == "no dof (3 points)"
    assert fit_quality({"chi2_dof": 1.234, "dof": 9, "n": 12}) == "χ²/dof = 1.23"


def test_fit_cli_refuses_a_foreign_table(tmp_path):
    path = tmp_path / "x.csv"
    path.write_text("a,b\n1,2\n")
    out = subprocess.run([sys.executable, "-m", "postproc.stats.fit", str(path)], cwd=REPO, capture_output=True, text=True)
    assert out.returncode == 1 and "lacks column(s) R, seed, index, size" in out.stderr


def test_the_papers_two_fits_agree_only_in_base_10():
    """The paper's power law grows ⟨s⟩ (3.3/2.2)^8.16 ≈ 27x from R = 3.4 to 4.5; its exponential with
    R_0 = 0.768 does the same only as 10^(R/R_0). The summary sets our base-10 R_0 beside 0.768."""
    from postproc.stats.fit import PAPER, analyse, text_summary
    growth = ((6.7 - 3.4) / (6.7 - 4.5)) ** 8.16
    assert growth == pytest.approx(10 ** (1.1 / PAPER["exponential"]["R_0_10"]), rel=0.05)
    assert growth > 5 * np.exp(1.1 / 0.768)
    R = np.repeat(np.arange(3.4, 4.55, 0.1), 400)
    rng = np.random.default_rng(3)
    sizes = rng.geometric(1.0 / (2.0 * 10 ** ((R - 3.4) / 0.768)))
    table = pd.DataFrame({"R": R, "seed": 1, "index": np.arange(len(R)), "size": sizes})
    res = analyse(table)
    assert res["models"]["exponential"]["wls"]["params"]["R_0_10"] == pytest.approx(0.768, rel=0.05)
    assert "exponential R_0, base 10" in text_summary(res)


GOOD = "R,seed,index,size,start,end,null\n3.6,1,1,5,0.1,0.2,False\n3.6,1,2,0,0.2,0.3,True\n3.7,1,1,9,0.1,0.4,False\n"


def fit_cli(tmp_path, text, name="t.csv"):
    path = tmp_path / name
    path.write_text(text)
    out = subprocess.run([sys.executable, "-m", "postproc.stats.fit", str(path)], cwd=REPO, capture_output=True, text=True)
    return path, out


@pytest.mark.parametrize("bad,message", [
    (GOOD.replace("3.6,1,2,0", "abc,1,2,0"), "line 3: R = 'abc' is not a number"),
    (GOOD.replace("3.6,1,2,0", "3.6,1,1,0"), "line 3: avalanche R = 3.6, seed = 1, index = 1 is also at"),
    (GOOD.replace("0,0.2,0.3,True", "0,0.2,0.3,False"), "line 3: null = 'False' with size = 0"),
    (GOOD.replace("3.7,1,1,9", "3.7,1,1,-2"), "line 4: size = '-2' is not a non-negative integer"),
    (GOOD.replace("3.7,1,1,9", "3.7,1.5,1,9"), "line 4: seed = '1.5' is not a non-negative integer"),
    (GOOD.replace("0,0.2,0.3,True", "0,0.2"), "line 3: 5 fields, its header has 7"),
    (GOOD[:-len("0.4,False\n")] + "0.4,False", "line 4: no end of line after it"),  # every value still parses
    (GOOD + "\n", "line 5: an empty line"),
    (GOOD.replace("0.4,False", "0.4,False,7"), "line 4: 8 fields, its header has 7"),
])
def test_malformed_tables_are_refused_with_file_and_line(tmp_path, bad, message):
    path, out = fit_cli(tmp_path, bad)
    assert out.returncode == 1 and "Traceback" not in out.stderr
    assert f"{path}, {message}" in out.stderr


def test_a_file_of_nul_bytes_is_refused_by_name(tmp_path):
    path, out = fit_cli(tmp_path, "R,seed,index,size\n" + "\0" * 200_000 + "\n")  # what a crash can leave
    assert out.returncode == 1 and "Traceback" not in out.stderr
    assert f"{path}: not an avalanche table" in out.stderr


def test_the_fit_asks_only_for_the_columns_it_uses(tmp_path):
    _, out = fit_cli(tmp_path, "R,seed,index,size\n3.6,1,1,5\n3.6,1,2,0\n3.7,1,1,9\n3.7,1,2,4\n")
    assert out.returncode == 0, out.stderr
    _, out = fit_cli(tmp_path, "R,seed,size\n3.6,1,5\n")
    assert out.returncode == 1 and "lacks column(s) index" in out.stderr


def test_the_papers_shape_holds_for_its_own_law_and_fails_for_a_steeper_one():
    """The paper's power law with only s0 free: its own curve (any scale) passes with χ²/dof near 1 and
    s0 within its error; an exponential twice as steep as the paper's fails it by far."""
    R = np.arange(3.4, 4.55, 0.1)
    rng = np.random.default_rng(5)
    hits, chis = 0, []
    for _ in range(200):
        true = 123.0 / (6.7 - R) ** 8.16
        sem = np.linspace(0.02, 0.3, len(R)) * true  # unequal errors: the weights matter
        ps = paper_shape(R, true + rng.normal(0, sem), sem)
        hits += abs(ps["s0"] - 123.0) < 1.96 * ps["s0_err"]
        chis.append(ps["chi2_dof"])
    assert ps["dof"] == len(R) - 1
    assert 0.85 < np.mean(chis) < 1.15 and 180 <= hits <= 198  # 95 % coverage of s0, χ²/dof mean 1
    steep = 10 ** ((R - 3.4) / 0.384)
    ps = paper_shape(R, steep, 0.05 * steep)
    assert ps["chi2_dof"] > 20 and ps["p_value"] < 1e-6
    assert paper_shape([3.6], [50.0], [2.0])["dof"] == 0  # one R: the scale only, no test of the shape


def test_the_fit_table_is_one_table_in_text_and_in_markdown():
    """postproc.stats.fittable: the same cells in the text summary and the report, an error and its value kept
    apart in each, and a fit that failed or hit its bound said in its row."""
    from postproc.stats import fittable
    from postproc.stats.fit import PAPER

    pl = {"params": {"R_c": 6.51234, "gamma": 8.0}, "errors": {"R_c": 0.0321, "gamma": float("nan")},
          "chi2_dof": 1.23456, "at_bound": True}
    rows = fittable.rows({"power_law": {"wls": pl}, "exponential": {"wls": {"error": "no fit"}}}, PAPER)
    pp = PAPER["power_law"]
    assert rows[:3] == [("power law R_c", "6.512 ± 0.032", f"{pp['R_c']} ± {pp['R_c_err']}"),
                        ("power law γ", "8 ± n/a", f"{pp['gamma']} ± {pp['gamma_err']}"),
                        ("power law χ²/dof", "1.23", f"{pp['chi2_dof']}")]
    assert rows[3][0] == "power law" and "bound" in rows[3][1] and rows[4] == ("exponential", "no fit", "")
    md, text = fittable.markdown(rows), fittable.text(rows)
    assert md[0] == f"| power law R_c | 6.512 ± 0.032 | {pp['R_c']} ± {pp['R_c_err']} |"
    assert text[0].split() == ["fit", "this", "run", "paper"] and len(text) == len(rows) + 1
    col = text[0].index("this run")
    assert all(line[col:].startswith(ours) for line, (_, ours, _) in zip(text[1:], rows))
    col = text[0].index("paper")
    assert all(line[col:] == theirs for line, (_, _, theirs) in zip(text[1:], rows) if theirs)
