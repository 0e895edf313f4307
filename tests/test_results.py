"""docs/results.md, its pages under docs/results/ and the README's results table are what the committed
ledger generates, and every relative link of the documentation resolves."""

import json
import math
import re
from pathlib import Path

import pandas as pd
import pytest
from scipy import stats

from postproc import pages
from postproc.base import paper
from postproc.pages import results as res
from postproc.pages import assemble
from postproc.pages import tables as T
from postproc.pages.__main__ import main as pages_main
from postproc.stats import search as S
from postproc.stats.nulls import null_probability
from settings.config import read_raw, resolve

REPO = Path(__file__).resolve().parent.parent
DOCS = [REPO / "README.md"] + sorted((REPO / "docs").glob("*.md")) + sorted((REPO / "docs" / "results").glob("*.md"))


@pytest.fixture(scope="module")
def generated():
    beyond = json.loads((REPO / "docs" / "beyond.json").read_text(encoding="utf-8"))
    return assemble.build(REPO / "data", read_raw(REPO / "config.yaml"), REPO / "docs" / "engines" / "table.csv",
                          beyond)


@pytest.mark.parametrize("name", pages.files())
def test_each_committed_results_page_is_what_the_ledger_generates(generated, name):
    page = generated[0][name]
    committed = (REPO / "docs" / name).read_text(encoding="utf-8")
    # the ledger digest binds the page to the data; the commit that last changed data/ is left out of the
    # comparison, since a checkout without history, or a landing that rewrites commits, names another
    unhashed = lambda text: re.sub(r"last data commit [^)]*\)", "last data commit …)", text)  # noqa: E731
    assert unhashed(committed) == unhashed(page), f"docs/{name} is stale: run `snakemake --cores 2 docs` and commit it"


def test_the_generator_writes_exactly_the_pages_the_docs_rule_declares(generated):
    assert sorted(generated[0]) == sorted(pages.files())
    rule = (REPO / "rules" / "ledger.smk").read_text(encoding="utf-8")
    assert "RESULTS_PAGES" in rule.split("rule docs:", 1)[1].split("rule ", 1)[0]


def test_the_readme_is_its_source_with_the_block_the_ledger_generates(generated):
    _, block, _, _ = generated
    source = (REPO / assemble.README_SOURCE).read_text(encoding="utf-8")
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    assert assemble.readme_of(source, block) == readme, \
        f"README.md is not {assemble.README_SOURCE} with the ledger's block: edit {assemble.README_SOURCE}, then run `snakemake --cores 2 docs`"


def test_the_docs_rule_declares_the_readme_and_reads_its_source():
    rule = (REPO / "rules" / "ledger.smk").read_text(encoding="utf-8").split("rule docs:", 1)[1].split("\nrule ", 1)[0]
    inputs, outputs = rule.split("output:", 1)[0], rule.split("output:", 1)[1].split("params:", 1)[0]
    assert f'"{assemble.README_SOURCE}"' in inputs and '"README.md"' in outputs


def test_a_readme_source_with_text_in_its_block_is_refused():
    with pytest.raises(ValueError, match="must be empty"):
        assemble.readme_of(f"# t\n{assemble.BEGIN}\nold table\n{assemble.END}\n", "x")
    out = assemble.readme_of(f"# t\n{assemble.BEGIN}\n{assemble.END}\nend\n", f"{assemble.BEGIN}\nnew\n{assemble.END}")
    assert out.splitlines() == [assemble.source_note(assemble.README_SOURCE), "# t", assemble.BEGIN, "new", assemble.END, "end"]


def test_a_readme_without_its_markers_is_refused():
    with pytest.raises(ValueError, match="results markers|needs one"):
        assemble.replace_block("# no markers here\n", "x")
    with pytest.raises(ValueError):
        assemble.replace_block(f"{assemble.END}\n{assemble.BEGIN}\n", "x")


def test_a_point_at_the_papers_numbers_is_within_its_errors_and_one_far_from_them_is_not():
    """Synthetic points of known truth: exactly the paper's nulls and growth deviate by 0σ; 0 nulls of
    350 at R = 4.4 (0.019 expected, about 7) deviates by more than 2σ but not infinitely."""
    g = paper.growth_target()
    exact = {"nulls": {3.4: null_probability(60, 300, 0.0), 4.4: null_probability(19, 1000, 0.0)},
             "growth": {"value": g["value"], "err_ln": 0.05}}
    t = S.targets_of(exact)
    assert abs(t["null_3.4"]["z"]) < 1e-9 and abs(t["null_4.4"]["z"]) < 1e-9 and abs(t["growth"]["z"]) < 1e-9
    none = S.targets_of({"nulls": {4.4: null_probability(0, 350, 0.0)}})["null_4.4"]
    assert -4.0 < none["z"] < -2.0
    low = S.targets_of({"nulls": {}, "growth": {"value": g["value"] / 2, "err_ln": 0.05}})["growth"]
    assert low["z"] < -5 and math.isclose(low["value"], g["value"] / 2)


def test_the_papers_targets_follow_from_its_counts():
    assert math.isclose(paper.null_target(3.4)["err"], math.sqrt(0.2 * 0.8 / 1000))
    assert math.isclose(paper.growth_target(3.4, 4.5)["value"], (3.3 / 2.2) ** 8.16)
    wide = paper.growth_from_fit_errors()
    assert wide["low"] < paper.growth_target()["value"] < wide["high"]
    with pytest.raises(ValueError, match="no null probability at R = 3.9"):
        paper.null_target(3.9)


LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


@pytest.mark.parametrize("doc", DOCS, ids=[str(d.relative_to(REPO)) for d in DOCS])
def test_every_relative_link_resolves(doc):
    broken = []
    for target in LINK.findall(doc.read_text(encoding="utf-8")):
        if re.match(r"^[a-z]+:", target) or target.startswith("#"):
            continue
        path = target.split("#", 1)[0]
        if not (doc.parent / path).exists():
            broken.append(target)
    assert not broken, f"{doc.relative_to(REPO)} links to missing files: {broken}"


def test_the_search_follows_the_base_chain_and_the_unjamming_is_named():
    raw = {"presets": {"fast14": {}, "a": {"base": "fast14"}, "b": {"base": "a"}, "c": {"base": "fast"},
                       "loop1": {"base": "loop2"}, "loop2": {"base": "loop1"}}}
    assert res.built_on(raw, "b", "fast14") and res.built_on(raw, "a", "fast14")
    assert not res.built_on(raw, "c", "fast14") and not res.built_on(raw, "fast14", "fast14")
    assert not res.built_on(raw, "loop1", "fast14")  # a cycle ends the walk
    assert S.unjamming({"protocol": {"unjam": "tap", "tap_moves": "disks"}}) == "tap (disks)"
    assert S.unjamming({"protocol": {"unjam": "local", "tap_moves": "silo"}}) == "local kick"


def synthetic(mean: float, n: int, nulls: int, R: float, seed0: int, rng) -> pd.DataFrame:
    import numpy as np
    sizes = rng.geometric(1.0 / mean, n)
    sizes[rng.choice(n, nulls, replace=False)] = 0
    return pd.DataFrame({"R": R, "seed": seed0 + np.arange(n) // 100, "index": np.arange(n) % 100, "size": sizes})


def test_the_protocols_table_sets_the_kick_against_the_tap_where_both_were_run():
    import numpy as np
    rng = np.random.default_rng(5)
    kick = pd.concat([synthetic(60.0, 400, 0, 3.6, 1, rng), synthetic(60.0, 300, 0, 4.2, 9, rng)])
    tap = pd.concat([synthetic(30.0, 800, 40, 3.6, 1, rng), synthetic(30.0, 300, 30, 3.4, 20, rng)])
    raw = read_raw()
    raw["presets"]["kick"] = {"base": "fast14", "protocol": {"unjam": "local"}}
    points = {"kick": {"R": [3.6, 4.2], "table": kick, "unjamming": "local kick", "cfg": resolve(raw, "kick")},
              "fast14": {"R": [3.4, 3.6], "table": tap, "unjamming": "tap (silo)", "cfg": resolve(raw, "fast14")}}
    rows = [r for r in res.protocols_table(points, raw, ["fast14", "kick"]) if r.startswith("| 3") or r.startswith("| 4")]
    assert len(rows) == 2 and rows[0].startswith("| 3.60 | `kick` | `fast14` | 400 | 800 |")  # the sizes, the nulls
    ratio = float(rows[0].split("|")[6].split("±")[0])
    assert ratio == pytest.approx(2.0, rel=0.15)  # the means' truth is 60 / 30
    assert rows[1].startswith("| 3.60 | `kick` | < 0.005 | 0.050 ± ")  # no nulls of 400 (its 68 % bound) against 40 of 800
    assert res.protocols_table({"fast14": points["fast14"]}, raw, ["fast14"]) == []
    assert res.engines_table(points, raw, ["fast14", "kick"]) == []  # a kick is not another engine


def test_the_engines_table_sets_a_lammps_data_set_against_its_liggghts_base():
    import numpy as np
    rng = np.random.default_rng(6)
    lmp = synthetic(30.0, 1000, 50, 3.6, 1, rng)
    lig = synthetic(30.0, 1000, 50, 3.6, 30, rng)
    raw = read_raw()
    raw["presets"]["other"] = {"base": "fast14", "engine": "lammps"}
    points = {"other": {"R": [3.6], "table": lmp, "unjamming": "tap (silo)", "cfg": resolve(raw, "other")},
              "fast14": {"R": [3.6], "table": lig, "unjamming": "tap (silo)", "cfg": resolve(raw, "fast14")}}
    rows = [r for r in res.engines_table(points, raw, ["fast14", "other"]) if r.startswith("| 3")]
    assert len(rows) == 2 and rows[0].startswith("| 3.60 | `other` | `fast14` | 1000 | 1000 |")
    ratio, sigmas = rows[0].split("|")[6].split("<br>(")
    assert abs(float(sigmas.rstrip("σ) "))) < 3 and float(ratio.split("±")[0]) == pytest.approx(1.0, abs=0.15)


def test_the_kappa_scan_takes_only_points_that_change_kappa_and_finds_the_crossing():
    raw = read_raw()
    raw["presets"]["soft_tapped"] = {"base": "fast14_kn2e6", "protocol": {"tap_moves": "disks"}}
    assert S.kappa_only(raw, "fast14_kn2e6") and S.kappa_only(raw, "fast14_kn1e6")  # guards may differ
    assert not S.kappa_only(raw, "soft_tapped") and not S.kappa_only(raw, "fast14_local")
    t = paper.growth_target()["value"]
    pts = [{"name": n, "kn": kn, "growth": {"value": t * (kn / 2e6) ** -0.6, "err_ln": 0.05}}
           for n, kn in (("fast14", 4e6), ("fast14_kn1e6", 1e6), ("fast14_kn2e6", 2e6))]
    pts.append({"name": "soft_tapped", "kn": 2e6, "growth": {"value": 99.0, "err_ln": 0.05}})  # not κ alone: left out
    kpoints = [p for p in pts if S.kappa_only(raw, p["name"])]  # the soft tap is not κ alone: left out
    assert [p["name"] for p in S.kappa_points(kpoints, raw)] == ["fast14_kn1e6", "fast14_kn2e6", "fast14"]
    k = S.kappa_scan(sorted(kpoints, key=lambda p: p["kn"]), 4e6)
    assert k["names"] == ["fast14_kn1e6", "fast14_kn2e6", "fast14"] and k["x"] == pytest.approx(0.5, rel=1e-9)
    assert "0.50 ± " in res.kappa_text(k) and S.kappa_scan(kpoints[:1], 4e6) is None


def test_met_windows_interpolate_the_deviation_in_ln_x_and_merge_touching_segments():
    # z from -4 at 0.1 to +4 at 1: |z| <= 2 on the middle half of the decade in ln x
    (w,) = S.met_windows([0.1, 1.0], [-4.0, 4.0])
    assert w == pytest.approx((0.1 * 10 ** 0.25, 0.1 * 10 ** 0.75), rel=1e-12)
    assert S.met_windows([0.1, 1.0, 10.0], [0.0, 1.0, 0.5]) == [pytest.approx((0.1, 10.0))]  # merged
    assert S.met_windows([0.1, 1.0], [3.0, 5.0]) == [] and S.met_windows([0.5], [1.9]) == [(0.5, 0.5)]
    two = S.met_windows([0.1, 1.0, 10.0], [0.0, 6.0, 0.0])  # met near both ends, not in the middle
    assert len(two) == 2 and two[0][1] == pytest.approx(0.1 * 10 ** (1 / 3)) and two[1][0] == pytest.approx(10 ** (2 / 3))
    assert S.intersect_windows([(0.1, 0.5)], [(0.4, 1.0)]) == [(0.4, 0.5)]
    assert S.intersect_windows([(0.1, 0.3)], [(0.4, 1.0)]) == []


def test_kappa_windows_intersect_the_targets_over_the_range_all_of_them_were_measured(monkeypatch):
    raw = read_raw()
    zs = {"fast14": {"null_3.4": -6.0, "growth": -4.0}, "fast14_kn2e6": {"null_3.4": -2.0, "growth": 0.0},
          "fast14_kn1e6": {"null_3.4": 0.0, "growth": 4.0}, "fast14_local": {"null_3.4": 0.0, "growth": 0.0}}
    monkeypatch.setattr(S, "targets_of", lambda p: {k: {"z": v} for k, v in zs[p["name"]].items()})
    pts = [{"name": n, "kn": kn} for n, kn in (("fast14", 4e6), ("fast14_kn2e6", 2e6), ("fast14_kn1e6", 1e6),
                                               ("fast14_local", 4e6))]
    kp = S.kappa_points(pts, raw)
    w = S.kappa_windows(kp, 4e6)
    assert w["names"] == ["fast14_kn1e6", "fast14_kn2e6", "fast14"]  # the local kick is not κ alone
    # nulls met from 0.25 to 0.5, the growth from 0.5·2^-0.5 to 0.5·2^0.5: both on 0.354-0.5
    assert w["all"] == [pytest.approx((0.5 * 2 ** -0.5, 0.5))]
    assert w["common_range"] == (0.25, 1.0)
    zs["fast14_kn2e6"]["null_3.4"] = -5.0
    zs["fast14_kn1e6"]["null_3.4"] = -3.0
    zs["fast14"]["R_0_10"] = zs["fast14_kn2e6"]["R_0_10"] = 0.0  # measured on 0.5-1 only
    zs["fast14"]["shape"] = 1.0  # measured at one κ: no window, and no say in the common range
    w = S.kappa_windows(kp, 4e6)
    assert w["common_range"] == (0.5, 1.0) and w["per_target"]["R_0_10"] == [pytest.approx((0.5, 1.0))]
    assert "shape" not in w["per_target"]
    assert w["all"] == [] and "nowhere in 0.5–1" in res.windows_text(w)
    zs.update({n: {"clustering": 1.0} for n in zs})  # no target with a deviation
    assert S.kappa_windows(kp, 4e6) is None and res.windows_text(None) == ""


def test_met_windows_refuse_repeated_x_and_deviations_that_are_not_numbers():
    with pytest.raises(ValueError, match="ascending"):
        S.met_windows([0.25, 0.3, 0.3, 0.5], [-1.0, 5.0, 1.0, -1.0])
    with pytest.raises(ValueError, match="finite"):
        S.met_windows([0.1, 0.2], [float("nan"), 1.0])


def test_kappa_chi2_sums_the_independent_targets_at_each_point_and_brackets_the_least(monkeypatch):
    raw = read_raw()
    zs = {"fast14_kn1e6": (1.0, -1.0, 3.0), "fast14_kn2e6": (-1.0, 0.5, 1.0), "fast14": (-4.0, -2.0, -3.0)}
    monkeypatch.setattr(S, "targets_of", lambda p: {**{k: {"z": v} for k, v in zip(S.INDEPENDENT, zs[p["name"]])},
                                                    "R_0_10": {"z": 9.0}})  # R_0 is left out of the χ²
    kp = S.kappa_points([{"name": n, "kn": kn} for n, kn in (("fast14", 4e6), ("fast14_kn2e6", 2e6),
                                                              ("fast14_kn1e6", 1e6))], raw)
    c = S.kappa_chi2(kp, 4e6)
    assert [r["chi2"] for r in c["points"]] == pytest.approx([11.0, 2.25, 29.0]) and c["dof"] == 3
    assert c["best"]["name"] == "fast14_kn2e6" and (c["below"], c["above"]) == (0.25, 1.0)
    assert c["best"]["p"] == pytest.approx(0.522, abs=0.001)  # χ² 2.25 on 3 dof
    assert "between its neighbours ×0.25 and ×1" in res.chi2_text(c)
    zs["fast14"] = (0.0, 0.0, 0.0)
    c = S.kappa_chi2(kp, 4e6)
    assert c["best"]["name"] == "fast14" and c["above"] is None and "may lie beyond it" in res.chi2_text(c)


def test_data_sets_of_one_kappa_enter_the_scan_as_one_pooled_point():
    import numpy as np
    raw = read_raw()
    rng = np.random.default_rng(4)
    cfg = resolve(raw, "fast14_kn1.2e6")
    small = S.point_of("fast14_kn1.2e6", pd.concat([synthetic(40, 100, 30, 3.4, 1, rng),
                                                     synthetic(400, 100, 2, 4.4, 5, rng)]), [{"core_seconds": 1.0}], cfg)
    big = S.point_of("published", pd.concat([synthetic(40, 900, 90, 3.4, 11, rng),
                                              synthetic(400, 900, 18, 4.4, 55, rng)]), [{"core_seconds": 9.0}], cfg)
    (one,) = S.kappa_points([small, big], raw)
    assert one["name"] == "fast14_kn1.2e6 + published" and one["n"] == 2000 and one["runs"] == 2
    assert one["nulls"][3.4]["nulls"] == 120 and one["nulls"][3.4]["n"] == 1000  # counts, not a mean of two p
    assert abs(S.targets_of(one)["null_3.4"]["value"] - 0.12) < 1e-12


def test_the_engines_costs_price_an_avalanche_by_the_ledgers_time_per_avalanche(tmp_path):
    """A benchmark table of known costs per simulated second, priced per avalanche with the committed
    ledgers' simulated time per avalanche at R = 3.6 (paper's and fast14's)."""
    import json

    import pandas as pd
    rows = [{"setting": res.STRAIGHTFORWARD, "preset": "paper", "core_s_per_sim_s": 100.0},
            {"setting": "LIGGGHTS fast14", "preset": "fast14", "core_s_per_sim_s": 5.0},
            {"setting": "LAMMPS fast14", "preset": "nowhere", "core_s_per_sim_s": 10.0}]
    tab = pd.DataFrame([{**r, "failed": "", "dt_over_tcoll": 0.1, "disk_steps_per_s": 1e6, "mean_s": 30.0, "sem_s": 3.0,
                         "avalanches": 6} for r in rows] + [{"setting": "broken", "failed": "blew up"}])
    tab.to_csv(tmp_path / "table.csv", index=False)
    (tmp_path / "meta.json").write_text(json.dumps({"R": 3.6, "date": "d", "machine": "m", "avalanches": 6, "jobs": 2}))
    lines = res.engine_costs(tmp_path / "table.csv", REPO / "data")
    t_paper, e_paper, n_paper = res.sim_time_per_avalanche(REPO / "data", "paper", 3.6)
    t_f14, e_f14, _ = res.sim_time_per_avalanche(REPO / "data", "fast14", 3.6)
    assert n_paper > 100 and 0.3 < t_paper < 1.5 and e_paper < 0.1 * t_paper
    row = [l for l in lines if l.startswith("| LIGGGHTS fast14 |")][1]  # the per-avalanche table
    want = 100.0 * t_paper / (5.0 * t_f14)
    assert f"| {want:.2f} ± " in row and row.endswith("| 20.00 |")
    assert f"| {5.0 * t_f14:.3g} ± " in row and "| `fast14` |" in row
    lmp = [l for l in lines if l.startswith("| LAMMPS fast14 |")][1]
    assert lmp == "| LAMMPS fast14 | – | – | – | – | 10.00 |"  # no ledger to price its avalanche
    assert any(l.startswith("| broken | failed: blew up") for l in lines)


def test_the_benchmarks_spread_is_each_settings_range_over_its_archived_runs(tmp_path):
    """Two archived runs of known costs (decks.benchmark.archive_run): each setting's range and ratio of
    extremes, and its range of speed-ups on the straightforward deck; one run alone says it is unmeasured."""
    import json

    from decks.benchmark import archive_run

    def run(day, machine, costs):
        out = tmp_path / day
        out.mkdir()
        pd.DataFrame([{"setting": n, "core_s_per_sim_s": c, "failed": ""} for n, c in costs.items()]
                     + [{"setting": "broken", "core_s_per_sim_s": "", "failed": "blew up"}]).to_csv(out / "table.csv", index=False)
        (out / "meta.json").write_text(json.dumps({"date": day, "machine": machine}))
        return out

    runs = tmp_path / "runs"
    first = archive_run(run("2026-01-01", "x86_64, 2 cores, Linux", {res.STRAIGHTFORWARD: 80.0, "fast": 4.0}), runs)
    assert first.name.startswith("2026-01-01_") and archive_run(tmp_path / "2026-01-01", runs) == first
    # the same costs remade on another day (--reuse) are the run already kept
    again = run("2026-01-03", "AMD EPYC, x86_64, 2 cores", {res.STRAIGHTFORWARD: 80.0, "fast": 4.0})
    assert archive_run(again, runs) == first and len(list(runs.iterdir())) == 1
    assert "not measured" in res.benchmark_spread(runs)
    archive_run(run("2026-01-02", "AMD EPYC, x86_64, 2 cores", {res.STRAIGHTFORWARD: 60.0, "fast": 5.0}), runs)
    text = res.benchmark_spread(runs)
    assert "2 committed runs (2026-01-01 on a CPU it did not name; 2026-01-02 on AMD EPYC)" in text, text
    assert "| fast | 4–5 | ×1.25 | 12.00–20.00 |" in text and f"| {res.STRAIGHTFORWARD} | 60–80 | ×1.33 | – |" in text, text
    assert "broken" not in text, text
    (next(runs.iterdir()) / "meta.json").unlink()
    with pytest.raises(ValueError, match="without their meta.json"):
        res.benchmark_spread(runs)


def test_the_nearest_point_needs_its_counts_at_the_null_targets_rs(monkeypatch):
    zs = {"few": 0.5, "few_small": 0.5, "many": 1.5, "partial": 0.1, "no_fits": 1.0}
    lacks = {"partial": {"growth"}, "no_fits": {"R_0_10", "shape"}}
    monkeypatch.setattr(S, "targets_of", lambda p: {k: {"z": zs[p["name"]]} for k in S.TARGETS
                                                    if k not in lacks.get(p["name"], ())})
    counts = {"few": (300, 40), "few_small": (149, 300), "many": (300, 150), "partial": (300, 300), "no_fits": (150, 150)}
    pts = [{"name": n, "nulls": {3.4: {"n": a, "err_binomial": 0.0}, 4.4: {"n": b}}} for n, (a, b) in counts.items()]
    # `few` lacks avalanches at 4.4 and `few_small` at 3.4, `partial` an independent target; `no_fits` lacks only
    # the fits of the same means, which the ranking does not use
    (first, f1), (near, f2) = S.ranked_points(pts)
    assert (first["name"], f1["chi2"]) == ("no_fits", pytest.approx(3.0))
    assert near["name"] == "many" and f2["chi2"] == pytest.approx(3 * 1.5 ** 2) and f2["dof"] == 3
    assert f2["p"] == pytest.approx(stats.chi2.sf(3 * 1.5 ** 2, 3))
    assert S.ranked_points(pts[:2]) == []
    assert "the next" not in res.nearest_text(S.ranked_points(pts[2:3]), lambda name: True)
    # the nearest point that did not run the fits says so, rather than its deviation "from any target"
    text = res.nearest_text(S.ranked_points(pts), lambda name: True)
    assert "from any target" not in text and "It did not measure R_0" in text, text
    assert "from any target is" in res.nearest_text(S.ranked_points(pts)[1:], lambda name: True)
    assert res.nearest_text([], lambda name: True).startswith("No search point has measured")


def test_the_nearest_point_is_ranked_by_the_independent_targets_not_by_its_largest_deviation(monkeypatch):
    """A point that ran every R has R_0's error halved, and so at the same R_0 a larger deviation there,
    than one that ran half of them: it is nearer where its independent targets are, whatever R_0 says."""
    zs = {"all_R": {"null_3.4": -2.0, "null_4.4": 1.1, "growth": 2.0, "R_0_10": -3.1, "shape": 2.5},
          "half_R": {"null_3.4": -0.2, "null_4.4": 1.3, "growth": 2.9, "R_0_10": -1.8, "shape": 2.5},
          "far": {"null_3.4": -4.0, "null_4.4": 0.0, "growth": 0.0, "R_0_10": 0.0, "shape": 0.0}}
    monkeypatch.setattr(S, "targets_of", lambda p: {k: {"z": v} for k, v in zs[p["name"]].items()})
    counted = {R: {"n": 300, "err_binomial": 0.0} for R in (3.4, 4.4)}  # no clustering sentence
    ranked = S.ranked_points([{"name": n, "nulls": counted} for n in ("far", "half_R", "all_R")])
    assert [(p["name"], round(f["chi2"], 2)) for p, f in ranked] == [("all_R", 9.21), ("half_R", 10.14), ("far", 16.0)]
    text = res.nearest_text(ranked, lambda name: name == "all_R")
    assert "`all_R` comes nearest" in text and "9.2 on 3 dof" in text and "The next is `half_R`, χ² 10.1" in text
    assert "is R_0, -3.1σ" in text and "It is the physics of `published`." in text
    assert "behind the data" in res.nearest_text(ranked, lambda name: False)
    zs[res.BEST] = zs["all_R"]  # the best point itself comes nearest: no sentence names it twice
    own = res.nearest_text([(dict(ranked[0][0], name=res.BEST), ranked[0][1])] + ranked[1:], lambda name: True)
    assert f"`{res.BEST}` comes nearest" in own and "It is the physics of" not in own


def _flow_points(tables: dict) -> dict:
    return {n: {"table": t, "records": [], "R": sorted(t["R"].unique())} for n, t in tables.items()}


def _fit_cells(row: str) -> tuple[float, float, float, float]:
    cells = row.split("|")
    C, C_err = (float(v) for v in cells[3].split("±"))
    k, k_err = (float(v) for v in cells[4].split("±"))
    return C, C_err, k, k_err


def test_the_flow_rates_fit_each_data_set_of_enough_hole_sizes_of_flow(monkeypatch):
    """Synthetic ledgers of known C and k: FLOW_MIN_R hole sizes of flow are fitted and both estimates
    recover the truth in the README's rows, one fewer is left out, an R whose avalanches are all null is
    left out of the fit and named, and a table the fit refuses gets the reason in place of a fit."""
    import flow_tables as FT

    n_R = res.FLOW_MIN_R
    grid = tuple(round(3.4 + 0.2 * i, 2) for i in range(n_R + 1))
    exact = FT.synthetic(R_values=grid[:n_R])
    few = FT.synthetic(R_values=grid[:n_R - 1])
    with_null_R = FT.synthetic(R_values=grid)
    with_null_R.loc[with_null_R["R"] == grid[0], "size"] = 0  # n_R of flow left, and one all null
    short = FT.synthetic(R_values=grid[:n_R])
    short["end"] = short["start"] + 0.5 * FT.PROTO.overhead  # shorter than the tap and the quiet time
    tables = {"exact": exact, "few": few, "nulls": with_null_R, "short": short}
    monkeypatch.setattr(res.B, "read_physics", lambda folders: FT.PHYSICS)
    flows = res.flow_results(_flow_points(tables), Path("data"))
    assert set(flows) == {"exact", "nulls", "short"}
    assert isinstance(flows["short"], str) and "not longer than the tap and the quiet time" in flows["short"]
    assert flows["exact"]["all_null"] == [] and flows["nulls"]["all_null"] == [(grid[0], int((with_null_R["R"] == grid[0]).sum()))]
    assert [r["R"] for r in flows["nulls"]["per_R"]] == list(grid[1:])
    lines = res.flow_summary(flows)
    counts = [r.split("|")[1:5] for r in lines if r.startswith("| `")]
    assert [c.strip() for c in counts[0]] == ["`exact`", f"{grid[0]:.1f}–{grid[n_R - 1]:.1f} ({n_R})", str(len(exact)),
                                               str(int((exact["size"] > 0).sum()))]
    fitted = {n: r for n, r in flows.items() if not isinstance(r, str)}
    rows = [r for r in T.flow_fits(fitted) if r.startswith("| `")][:4]  # the first table: C and k
    assert [(r.split("|")[1].strip(), r.split("|")[2].strip()) for r in rows] == [
        ("`exact`", "W = Σs/Στ"), ("`exact`", "W_slope"), ("`nulls`", "W = Σs/Στ"), ("`nulls`", "W_slope")]
    for row in rows[:2]:  # both estimates: no overhead is left in the synthetic durations
        C, C_err, k, k_err = _fit_cells(row)
        assert abs(C - FT.C_TRUE) < 3 * C_err and abs(k - FT.K_TRUE) < 3 * k_err, row
    text = "\n".join(lines)
    assert "`exact`: the two estimates' k differ by" in text and "They agree within 2σ" in text.split("`exact`: ")[1].split("\n")[0]
    assert f"R = {grid[0]:.2f} is left out: its" in text
    page = assemble.flow(flows)
    assert "## `few`" not in page and "## `exact`" in page
    assert any(line.startswith("No fit: ") for line in page)
    assert sum(line.startswith("## Published") for line in page) == 1  # the published values once, below every data set
    assert res.flow_summary({"short": flows["short"]}) == []


def test_a_settling_time_left_in_the_durations_is_named_as_what_raises_the_first_estimates_k(monkeypatch):
    import flow_tables as FT

    kept = FT.synthetic(R_values=(3.4, 3.6, 3.8, 4.0, 4.2, 4.4), n=400, settle=0.05)
    monkeypatch.setattr(res.B, "read_physics", lambda folders: FT.PHYSICS)
    flows = res.flow_results(_flow_points({"kept": kept}), Path("data"))
    line = res.k_text("kept", flows["kept"])
    k = res.B.k_spread(flows["kept"])
    assert k["sigmas"] > 2 and "and so raises its k" in line
    lo, hi = res.B.residual_overhead(flows["kept"])
    assert 0.03 < lo <= hi < 0.07  # the 0.05 s left in, within the intercepts' scatter
    first, slope = (_fit_cells(r) for r in T.flow_fits(flows)[2:4])
    assert first[2] > FT.K_TRUE + 3 * first[3]  # Σs/Στ's k raised by the time left in
    assert abs(slope[0] - FT.C_TRUE) < 3 * slope[1] and abs(slope[2] - FT.K_TRUE) < 3 * slope[3]  # 1/slope's is not


def test_the_published_sentence_quotes_a_bound_as_a_bound_and_counts_the_rest_by_why():
    flows = {"x": {"fit": {"k": 1.9}, "fit_slope": {"k": 1.3}}}
    text = res.published_text(flows)
    assert "k_max ∼ 3.5" in text and "Our k (1.30–1.90 over the data sets and estimates) is below that limit" in text
    none = sum(all(s[c] == res.B.NONE for c in ("C", "k")) for s in res.B.PUBLISHED)
    assert f"{none} {'has' if none == 1 else 'have'} no such law" in text and none >= 1
    assert "is not below that limit" in res.published_text({"x": {"fit": {"k": 3.6}, "fit_slope": {"k": 1.3}}})


def test_a_window_narrower_than_its_digits_is_printed_as_one_value():
    assert res._windows([(0.3201, 0.3249), (0.40, 0.57)]) == "0.32, 0.40–0.57"
    assert res._windows([]) == "nowhere"


def test_data_sets_of_one_physics_get_a_pooled_column_headed_by_what_they_are():
    import numpy as np
    raw = read_raw()
    rng = np.random.default_rng(5)
    cfg = resolve(raw, "fast14_kn1.2e6")

    def pt(name, physics, n, nulls, seed0, **flags):
        rec = {"core_seconds": 1.0, "physics_hash": physics}
        return dict(S.point_of(name, synthetic(40, n, nulls, 3.4, seed0, rng), [rec], cfg), **flags)
    a = pt("a", "h1", 100, 10, 1, best=True)
    b = pt("b", "h1", 200, 30, 5, best=True)
    c = pt("c", "h2", 100, 5, 9)
    d = pt("d", "h2", 100, 5, 13, moved_on=True, preset="was_d")
    lone = pt("lone", "h3", 100, 5, 17)
    cols = res.pooled_columns([a, c, b, d, lone])
    assert [p["name"] for p in cols] == ["a + b", "c + d"]
    assert cols[0]["nulls"][3.4]["nulls"] == 40 and cols[0]["nulls"][3.4]["n"] == 300
    assert [res.column_head(p) for p in cols] == [f"`{res.BEST}`: `a` + `b`", "`c` + `d`"]
    assert res.column_head(a) == f"`a` (`{res.BEST}`'s physics)"
    assert res.column_head(d) == "`d` (its preset `was_d` now renders other physics)"
    assert res.column_head(lone) == "`lone`"


def test_the_nearest_point_is_chosen_among_physics_not_data_sets(monkeypatch):
    """A data set of a physics whose pool misses is not named nearest for its own larger errors."""
    zs = {"a": 0.5, "b": 1.0, "a + b": 3.0, "c": 1.5}
    monkeypatch.setattr(S, "targets_of", lambda p: {k: {"z": zs[p["name"]]} for k in S.TARGETS})
    monkeypatch.setattr(S, "pooled", lambda ps: ps[0] if len(ps) == 1 else
                        {"name": " + ".join(p["name"] for p in ps), "nulls": ps[0]["nulls"]})
    counted = {3.4: {"n": 300}, 4.4: {"n": 300}}
    pts = [{"name": n, "nulls": counted, "records": [{"physics_hash": h}]} for n, h in (("a", "h1"), ("b", "h1"), ("c", "h2"))]
    assert [p["name"] for p in S.one_per_physics(pts)] == ["a + b", "c"]
    named = [(r[0][0]["name"], r[0][1]["chi2"]) for r in (S.ranked_points(S.one_per_physics(pts)), S.ranked_points(pts))]
    assert named == [("c", pytest.approx(3 * 1.5 ** 2)), ("a", pytest.approx(3 * 0.5 ** 2))]  # one chance per data set


def test_the_per_R_table_prices_each_R_by_its_runs_core_seconds_over_their_avalanches(tmp_path):
    import numpy as np
    rng = np.random.default_rng(8)
    cfg = resolve(read_raw(), "fast14")
    table = pd.concat([synthetic(40, 200, 20, 3.4, 1, rng), synthetic(400, 100, 2, 4.4, 5, rng)])
    run = {"simulated_time_s": 2.0, "avalanches": 100}
    records = [dict(run, R=3.4, core_seconds=300.0, cpu_model="AMD"), dict(run, R=3.4, core_seconds=100.0, cpu_model="Xeon"),
               dict(run, R=4.4, core_seconds=1750.0, cpu_model="AMD")]
    p = S.point_of("x", table, records, cfg)
    rows = T.per_R_counts(p)
    assert rows[2].startswith("| 3.40 | 200 | 2 | 0.100 ± ")
    costs = res.per_R_costs(p)
    assert costs[2] == "| 3.40 | 2.00 | 50–150 | AMD ×1, Xeon ×1 |" and costs[3] == "| 4.40 | 17.50 | 875 | AMD ×1 |"
    # a figure that is not there fails before any page is written
    docs = tmp_path / "docs"
    assert pages_main(["--docs", str(docs), "--figures", f"x={tmp_path / 'none'}"]) == 1 and not docs.exists()

def test_the_clustering_sensitivity_widens_the_papers_null_error_by_the_points_own_factor():
    t = paper.null_target(paper.CLUSTERING_R)
    nl = null_probability(90, 600, 0.02)  # a block-bootstrap error above the binomial one
    flat = null_probability(90, 600, 0.01)  # one below it: no narrowing
    f, zv = S.clustered_null_deviation({"nulls": {paper.CLUSTERING_R: nl}})
    assert f == pytest.approx(0.02 / nl["err_binomial"])
    assert zv == pytest.approx((0.15 - t["value"]) / math.hypot(0.02, t["err"] * f))
    assert res.clustered_text({"nulls": {paper.CLUSTERING_R: nl}}).endswith(
        f"that error would be ×{f:.2f} (this point's null error over its binomial one), and the deviation there {zv:+.1f}σ.")
    f, zv = S.clustered_null_deviation({"nulls": {paper.CLUSTERING_R: flat}})
    floor = math.sqrt(t["value"] * (1 - t["value"]) / 600)  # our error no smaller than the target's at our count
    assert f == 1.0 and zv == pytest.approx((0.15 - t["value"]) / math.hypot(max(flat["err"], floor), t["err"]))
    assert S.clustered_null_deviation({"nulls": {4.4: nl}}) is None and res.clustered_text({"nulls": {}}) == ""


def test_the_targets_table_names_each_points_wall_friction_the_disks_mu_where_the_config_gives_none():
    import numpy as np
    raw = read_raw()
    rng = np.random.default_rng(7)
    rec = {"core_seconds": 1.0, "physics_hash": "h"}
    pts = [S.point_of(n, synthetic(40, 100, 10, 3.4, 1, rng), [rec], resolve(raw, n))
           for n in ("fast14_kn2e6", "fast14_kn2e6_wmu1")]
    rows = T.settings(pts, res.column_head, resolve(raw, "fast14")["contact"]["kn"])
    assert [r.split("|")[3].strip() for r in rows[2:]] == ["not given", "0.5", "1"]


def test_a_second_knob_is_set_against_its_kappa_point_with_what_the_papers_nulls_ask_of_that_point():
    import math

    import numpy as np
    raw = read_raw()
    rng = np.random.default_rng(11)

    def pt(name, nulls, preset=None, moved_on=False):
        rec = {"core_seconds": 1.0, "physics_hash": name}
        p = S.point_of(name, synthetic(40, 200, nulls, 3.4, 1, rng), [rec], resolve(raw, preset or name))
        return dict(p, preset=preset or name, moved_on=moved_on)
    pts = {p["name"]: p for p in (
        pt("fast14", 10), pt("fast14_kn2e6", 20), pt("fast14_kn2e6_wmu1", 40), pt("published", 30), pt("old", 40, preset="fast14_kn2e6_wmu1", moved_on=True),
        pt("fast14_local", 100), pt("fast14_localspread", 100))}
    names = list(pts)
    # κ-only points, moved-on data sets, knobs on the stated physics and knobs on a base that is no κ point are not
    assert res.second_knobs(pts, raw, names) == [("fast14_kn2e6_wmu1", "contact.wall_friction", "fast14_kn2e6")]
    table = res.second_knob_table(pts, raw, names)
    assert sum(r.startswith("| 3.40 | `fast14_kn2e6_wmu1` | `fast14_kn2e6` |") for r in table) == 1
    knob = [r for r in table if r.startswith("| `fast14_kn2e6_wmu1` | `contact.wall_friction`")]
    a, b = pts["fast14_kn2e6_wmu1"]["nulls"][3.4], pts["fast14_kn2e6"]["nulls"][3.4]
    err = 2.0 * math.hypot(a["err"] / a["p"], b["err"] / b["p"])
    assert len(knob) == 1  # 4.4 was not run
    assert knob[0].startswith(f"| `fast14_kn2e6_wmu1` | `contact.wall_friction`: 1, against its default | 3.4 | ×2.00 ± {err:.2f} | ×2.00 ± ")
    # a base whose preset moved on is not set against
    moved = dict(pts, fast14_kn2e6=dict(pts["fast14_kn2e6"], moved_on=True))
    assert res.second_knobs(moved, raw, names) == [] and res.second_knob_table(moved, raw, names) == []


def test_a_null_ratio_with_no_nulls_above_is_a_bound_and_with_none_below_is_none():
    none, some = {"nulls": 0, "n": 200, "p": 0.0, "err": 0.0}, {"nulls": 20, "n": 200, "p": 0.1, "err": 0.02}
    assert res.null_ratio_cell(none, some) == f"×< {(1.0 - 0.1587 ** (1 / 200)) / 0.1:.2f}"
    assert res.null_ratio_cell(some, none) == "no ratio (0 of 200 in the base)"
    assert res.null_ratio_cell(some, some) == "×1.00 ± 0.28"


def test_the_crossings_of_kappa_alone_find_a_known_common_factor_and_tell_crossings_apart():
    raw = read_raw()
    kns = {"fast14_kn1e6": 1e6, "fast14_kn1.2e6": 1.2e6, "published": 1.3e6, "fast14_kn1.6e6": 1.6e6,
           "fast14_kn2e6": 2e6, "fast14": 4e6}
    g = paper.growth_target()["value"]

    def points(growth_at):
        out = []
        for name, kn in kns.items():
            x, n = kn / 4e6, 10 ** 7
            nulls = {R: null_probability(round(p * n), n, 0.0)
                     for R, p in ((3.4, 0.2 * (x / 0.3) ** -1.5), (4.4, 0.019 * (x / 0.3) ** -1.0))}
            out.append({"name": name, "kn": kn, "nulls": nulls, "growth": {"value": g * (x / growth_at) ** -0.5,
                                                                           "err_ln": 1e-3}})
        return S.kappa_points(out, raw)
    k = S.kappa_crossings(points(0.3), 4e6)
    assert "fast14" not in k["names"] and len(k["names"]) == 5  # only the points within ×2 of the least χ²
    assert [c["x"] for c in k["crossings"].values()] == pytest.approx([0.3] * 3, rel=1e-3)
    assert k["common"]["x"] == pytest.approx(0.3, rel=1e-3) and k["used"] == list(S.INDEPENDENT)
    assert "agree (χ² = 0.0 on 2 dof" in res.crossings_text(k) and "κ alone meets them at one factor, ×0.30" in res.crossings_text(k)
    apart = S.kappa_crossings(points(0.45), 4e6)
    assert apart["crossings"]["growth"]["x"] == pytest.approx(0.45, rel=1e-3)
    text = res.crossings_text(apart)
    assert apart["common"]["p"] < 1e-3 and "So κ alone does not meet them at one factor" in text and "a compromise" in text
    # a growth that does not change with κ, within its errors, bounds no crossing: it is left out of the common one
    flat = points(0.3)
    for p in flat:
        p["growth"] = {"value": 19.0 * (1 + 0.01 * (p["kn"] % 3e5 > 1e5)), "err_ln": 0.2}
    f = S.kappa_crossings(flat, 4e6)
    assert not f["crossings"]["growth"]["resolved"] and f["used"] == ["null_3.4", "null_4.4"]
    assert "| the growth | not bounded |" in res.crossings_text(f)


def test_a_point_without_nulls_takes_the_others_median_dispersion_and_a_target_whose_counts_separate_is_named():
    from postproc.stats.models import crossing_of_log_binomial
    xs = [0.25, 0.3, 0.4, 0.5]
    k, n = [40, 30, 20, 0], [200, 200, 200, 200]
    phis = [4.0, 2.0, 9.0]
    pts = [{"nulls": {3.4: null_probability(kk, nn, math.sqrt(f) * null_probability(kk, nn, 0.0)["err"])}}
           for kk, nn, f in zip(k[:3], n[:3], phis)] + [{"nulls": {3.4: null_probability(0, 200, 0.0)}}]
    assert S.null_counts(pts[3], "null_3.4") == (0, 200, None)
    got = S.crossing_of("null_3.4", xs, pts, 0.2, 0.0)
    want = crossing_of_log_binomial(xs, k, n, phis + [4.0], 0.2, 0.0)  # 4.0: the median of 2, 4 and 9
    assert got["slope_err"] == pytest.approx(want["slope_err"], rel=1e-9)
    assert got["slope_err"] != pytest.approx(crossing_of_log_binomial(xs, k, n, phis + [1.0], 0.2, 0.0)["slope_err"],
                                             rel=1e-3)
    # nulls at one factor only: the binomial fit has no maximum, and the target is named, not fitted
    raw = read_raw()
    kns = {"fast14_kn1e6": 1e6, "fast14_kn1.2e6": 1.2e6, "published": 1.3e6, "fast14_kn1.6e6": 1.6e6}
    g = paper.growth_target()["value"]
    out = []
    for i, (name, kn) in enumerate(kns.items()):
        x = kn / 4e6
        out.append({"name": name, "kn": kn, "growth": {"value": g * (x / 0.3) ** -0.5, "err_ln": 0.05},
                    "nulls": {3.4: null_probability(round(2000 * 0.2 * (x / 0.3) ** -1.5), 2000, 0.0),
                              4.4: null_probability(5 if i == 0 else 0, 300, 0.0)}})
    kp = S.kappa_points(out, raw)
    c = S.kappa_crossings(kp, 4e6)
    assert c["crossings"]["null_4.4"]["failed"] and not c["crossings"]["null_4.4"]["resolved"]
    assert "null_4.4" not in c["used"] and c["crossings"]["null_3.4"]["x"] == pytest.approx(0.3, rel=0.05)
    assert "| the nulls at R = 4.4 | not fitted (the binomial crossing" in res.crossings_text(c)


def test_the_crossings_bootstrap_tells_crossings_that_differ_from_crossings_that_agree(monkeypatch):
    import numpy as np
    raw = read_raw()
    g = paper.growth_target()["value"]
    kns = {"fast14_kn1e6": 1e6, "fast14_kn1.2e6": 1.2e6, "published": 1.3e6, "fast14_kn1.6e6": 1.6e6,
           "fast14_kn2e6": 2e6}

    def points(growth_at, rng):
        out = []
        for name, kn in kns.items():
            x, n = kn / 4e6, 2000
            nulls3, nulls4 = round(n * 0.2 * (x / 0.3) ** -1.5), round(n * 0.019 * (x / 0.3) ** -1.0)
            table = pd.concat([synthetic(40, n, nulls3, 3.4, 1, rng),
                               synthetic(40 * g * (x / growth_at) ** -0.5, n, nulls4, 4.4, 100, rng)])
            out.append(S.point_of(name, table, [{"core_seconds": 1.0}], resolve(raw, name)))
        return S.kappa_points(out, raw)
    rng = np.random.default_rng(21)
    same, apart = points(0.3, rng), points(0.6, rng)
    b_same = S.crossings_bootstrap(S.kappa_crossings(same, 4e6), same, 4e6, n_boot=400)
    b_apart = S.crossings_bootstrap(S.kappa_crossings(apart, 4e6), apart, 4e6, n_boot=400)
    pair = next(q for q in b_apart["pairs"] if (q["a"], q["b"]) == ("null_3.4", "growth"))
    assert pair["p"] <= 0.01 and pair["low"] < math.log(0.5) < pair["high"]  # the crossings 0.3 and 0.6
    assert all(q["p"] > 0.05 for q in b_same["pairs"])
    assert "| two-sided p |" in res.bootstrap_text(b_apart) and S.crossings_bootstrap(None, same, 4e6) is None
    # with the paper's values exact, the spread is the points' own: 2000 avalanches per R put ~5 % on a crossing
    exact = S.target_of
    monkeypatch.setattr(S, "target_of", lambda key: (exact(key)[0], 0.0))
    q = S.crossings_bootstrap(S.kappa_crossings(apart, 4e6), apart, 4e6, n_boot=400)["pairs"][0]
    assert 0.03 < q["high"] - q["low"] < 1.0


def test_the_answer_gives_the_best_points_counts_and_largest_miss_and_what_kappa_alone_gives(monkeypatch):
    raw = read_raw()
    devs = {"best": {"null_3.4": -2.5, "null_4.4": 0.5, "growth": 1.0, "R_0_10": -0.3, "shape": 0.2},
            "far": dict.fromkeys(S.TARGETS, 3.0), "part": {"null_3.4": 0.1}, "knob": {"null_3.4": -4.0}}
    monkeypatch.setattr(S, "deviations", lambda p: devs[p["tag"]])

    def pt(name, tag, per_R_n, past=()):  # past: the counts at R past the paper's, which the answer leaves out
        cfg = resolve(raw, name)
        Rs = [*paper.R_RANGE[:len(per_R_n)], *(4.75 + 0.25 * i for i in range(len(past)))]
        return {"name": name, "tag": tag, "cfg": cfg, "kn": cfg["contact"]["kn"], "n": sum(per_R_n) + sum(past),
                "per_R": pd.DataFrame({"R": Rs, "n": [*per_R_n, *past]})}
    best = pt("published", "best", [300] * 11 + [150], past=[200])
    knob = pt("fast14_kn2e6_wmu1", "knob", [300])
    pts = {"fast14_kn2e6": pt("fast14_kn2e6", "far", [300] * 3), knob["name"]: knob}
    candidates = [best, pts["fast14_kn2e6"], pt("fast14_kn4e5", "part", [300]), knob]
    apart = {"used": ["null_3.4", "growth"], "common": {"x": 0.31, "err_ln": 0.25, "p": 0.004},
             "crossings": {"null_3.4": {"x": 0.25, "err_ln": 0.1, "inside": True},
                           "growth": {"x": 0.46, "err_ln": 0.1, "inside": True}}}
    kn_paper = resolve(raw, "fast14")["contact"]["kn"]
    text = res.answer_text(best, candidates, kn_paper, apart, {"pairs": [{"p": 0.009}]})
    assert text.startswith(f"**The answer.** `{res.BEST}` is κ d_ave/(m g) ×0.325 of the paper's.")
    assert ("It has 3450 avalanches at the paper's R, 300 or more at 11 of the paper's 12 R. It is short of the campaign's bar at "
            "R = 4.5 (150), so it is not yet final.") in text
    assert "Its largest miss is the nulls at R = 3.4, -2.5σ." in text  # each deviation is in the targets' table
    assert "Of the search's 2 physics that measured all 5 targets, none meets them all." in text
    assert "They disagree (p = 0.004; the block bootstrap: p = 0.009)" in text and "compromise is ×0.31 (0.24–0.40)" in text
    assert "lies within its ±1σ: ×0.25, a mass σ π d², a diameter taken for a radius." in text
    assert "second knob" not in text  # the second knobs have their own table
    # once every R has its counts and the best point meets all five, the answer says so
    devs["best"]["null_3.4"] = -1.5
    done = pt("published", "best", [300] * 12, past=[200, 30])
    agree = dict(apart, common={"x": 0.3, "err_ln": 0.1, "p": 0.5})
    text = res.answer_text(done, [done, pts["fast14_kn2e6"]], kn_paper, agree, None)
    assert "It has 3600 avalanches at the paper's 12 R, 300 or more at each. That is the campaign's bar" in text
    assert "not yet final" not in text
    assert "It meets all 5 targets it measured within 2σ." in text and "`published` meets them all." in text
    assert "They agree (p = 0.5), at ×0.30" in text
    assert "No convention that would scale the stiffness ratio by a constant lies within its ±1σ." in text  # ×0.27–0.33
    assert res.answer_text(None, [], kn_paper, None, None).endswith("so the search has no answer.")
    # three crossings, one extrapolated, on which the χ² and the bootstrap differ: the answer leaves it open
    three = {"used": ["null_3.4", "null_4.4", "growth"], "common": {"x": 0.3, "err_ln": 0.1, "p": 0.01},
             "crossings": {"null_3.4": {"x": 0.25, "err_ln": 0.1, "inside": True},
                           "null_4.4": {"x": 0.2, "err_ln": 0.3, "inside": False},
                           "growth": {"x": 0.4, "err_ln": 0.1, "inside": True}}}
    text = " ".join(res._kappa_answer(three, {"pairs": [{"p": 0.2}, {"p": float("nan")}, {"p": 0.3}]}))
    assert "×0.20 (0.15–0.27), extrapolated and" in text and "(p = 0.01) and the block bootstrap (p = at most 0.2) differ" in text
    assert "whether one factor meets all of them is open" in text and "nan" not in text
    assert res._kappa_answer(dict(three, common=None), None) == [
        "κ alone: fewer than two of its crossings are bounded, so none are set against each other."]
    # a point that measured nothing is said to have measured nothing, not to meet 0 of 0
    devs["none"] = {}
    blank = dict(pt("published", "none", [300] * 12))
    assert "It has measured none of the targets yet." in res.answer_text(blank, [], kn_paper, None, None)


def test_the_readmes_count_row_counts_the_paper_range_only():
    """The README's 'avalanches, R = 3.4–4.5' row counts the avalanches and runs at the paper's R, not
    those past it (a run at R = 4.75 is in the ledger, not in that row)."""
    from postproc.pages import answer

    table = pd.DataFrame({"R": [3.4] * 5 + [4.75] * 3, "size": 1})
    records = [{"R": 3.4, "seed": 1}, {"R": 3.4, "seed": 2}, {"R": 4.75, "seed": 3}]
    assert answer.paper_range_count({"table": table, "records": records}) == (5, 2)
