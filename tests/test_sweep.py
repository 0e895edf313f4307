"""The Snakemake sweep end to end on the tiny preset, with the real Snakemake and LIGGGHTS."""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

import pytest
import yaml

from conftest import REPO, TINY_CONFIG, copy_project, snakemake_cmd
from conftest import snakemake as run_snakemake

FIGURES = ["histogram.png", "cumulative.png", "collapse.png", "mean_vs_R.png", "models.png", "jammed.png"]


def snakemake(workdir, *args, check=True):
    return run_snakemake(workdir, "--cores", "2", *args, check=check)


def planned_rules(out):
    """Rule names of a dry run's job table."""
    table = re.findall(r"^(\w+)\s+(\d+)$", out.stdout, re.M)
    return {name for name, _ in table if name != "total"}


def test_sweep_leaves_figures_tables_and_fits(sweep):
    out = sweep / "results" / "tiny"
    for name in FIGURES:
        assert (out / "figures" / name).stat().st_size > 10_000
    fits = json.loads((out / "fits.json").read_text())
    assert [r["R"] for r in fits["per_R"]] == [2.6, 2.8, 3.0]
    assert all(r["n"] == 4 for r in fits["per_R"])
    assert "params" in fits["models"]["exponential"]["wls"] and "fits" not in fits
    table = (out / "avalanches.csv").read_text().splitlines()
    assert table[0] == "R,seed,index,size,start,end,null" and len(table) == 1 + 3 * 4
    report = (out / "report.md").read_text()
    assert "| 2.80 | 4 | 1 |" in report and "![jammed.png](figures/jammed.png)" in report
    for R in ("2.60", "2.80", "3.00"):
        for seg in ("000", "001"):
            assert (sweep / "benchmarks" / "simulate" / "tiny" / f"R{R}_seed1_seg{seg}.tsv").exists()
        assert "avalanche 4 of 4" in (sweep / "logs" / "simulate" / "tiny" / f"R{R}_seed1_seg001.log").read_text()
        assert "segment 1 resumes" in (sweep / "logs" / "simulate" / "tiny" / f"R{R}_seed1_seg001.log").read_text()


def test_a_finished_sweep_has_nothing_to_do(sweep):
    out = snakemake(sweep, "-n")
    assert "Nothing to be done" in out.stdout + out.stderr


def test_changing_an_analysis_parameter_reruns_only_what_depends_on_it(sweep):
    cfg = yaml.safe_load((sweep / "config.yaml").read_text())
    cfg["analysis"]["histogram_bin"] = 2
    alt = sweep / "alt.yaml"
    alt.write_text(yaml.safe_dump(cfg))
    assert planned_rules(snakemake(sweep, "-n", "--configfile", str(alt))) == {"figures", "report", "all"}
    cfg["presets"]["tiny"]["protocol"]["max_time"] = 31.0
    alt.write_text(yaml.safe_dump(cfg))
    rules = planned_rules(snakemake(sweep, "-n", "--configfile", str(alt)))
    assert {"render", "simulate"} <= rules


def test_a_typo_in_the_config_stops_the_sweep_with_its_name(tmp_path):
    cfg = yaml.safe_load(TINY_CONFIG.read_text())
    cfg["protocol"]["tap_amplitud"] = 0.6
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(cfg))
    out = snakemake(tmp_path, "-n", check=False)
    assert out.returncode != 0
    assert "tap_amplitud" in out.stdout + out.stderr
    assert not (tmp_path / "results").exists()


def test_snakefile_lint_is_clean(tmp_path):
    shutil.copy(REPO / "config.yaml", tmp_path / "config.yaml")
    out = snakemake(tmp_path, "--lint", check=False)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "Congratulations" in out.stdout + out.stderr


def test_a_sweep_killed_in_its_second_segment_resumes_without_losing_or_repeating(sweep, tmp_path):
    """kill -9 the whole sweep (Snakemake and LIGGGHTS) while a second segment runs, rerun it:
    the avalanche table equals the uninterrupted sweep's, row for row."""
    work = tmp_path / "killed"
    work.mkdir()
    shutil.copy(TINY_CONFIG, work / "config.yaml")
    cmd, env = snakemake_cmd("--cores", "1")
    proc = subprocess.Popen(cmd, cwd=work, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    runs = work / "results" / "tiny" / "runs"
    deadline = time.time() + 120
    while time.time() < deadline and not list(runs.glob("R*/seed*/seg001.partial")):
        time.sleep(0.05)
    assert list(runs.glob("R*/seed*/seg001.partial")), "no second segment started"
    os.killpg(proc.pid, signal.SIGKILL)  # at once: the second segment is certainly half-written
    proc.wait()
    assert not (work / "results" / "tiny" / "avalanches.csv").exists()
    out = snakemake(work)
    log = "".join(p.read_text() for p in (work / "logs" / "simulate" / "tiny").glob("*seg001.log"))
    assert (work / "results" / "tiny" / "avalanches.csv").read_text() == \
        (sweep / "results" / "tiny" / "avalanches.csv").read_text()
    assert not list(runs.glob("R*/seed*/*.partial"))
    assert "found a partly written segment" in log and "it is redone from its start" in log, out.stdout
    assert "segment 1 resumes" in log


def test_a_nested_override_on_the_command_line_works(tmp_path):
    """Snakemake hands nested --config values over as strings; they are coerced by the schema."""
    shutil.copy(REPO / "config.yaml", tmp_path / "config.yaml")
    out = snakemake(tmp_path, "-n", "--config", "preset=paper", "sweep={R: [3.6], seeds: [7]}", "disks={n: 1000}")
    assert "results/paper/decks/R3.60/seed7" in out.stdout and planned_rules(out) >= {"render", "simulate"}
    assert "R3.40" not in out.stdout
    out = snakemake(tmp_path, "-n", "--config", "disks={n: many}", check=False)
    assert out.returncode != 0 and "disks.n = 'many' is not integer" in out.stdout + out.stderr


def test_an_edit_the_preset_shadows_is_said(sweep, tmp_path):
    cfg = yaml.safe_load(TINY_CONFIG.read_text())
    cfg["silo"]["width"] = 6.0  # the tiny preset sets 4.0: this edit does nothing, and the user is told
    alt = tmp_path / "alt.yaml"
    alt.write_text(yaml.safe_dump(cfg))
    out = snakemake(sweep, "-n", "--configfile", str(alt))
    assert "note: preset 'tiny' sets silo.width = 4.0; the top-level 6.0 is not used" in out.stderr


@pytest.mark.parametrize("override,key", [("silo={width: 1.0}", "silo.width"),
                                          ("time={dt_over_tcoll: 0.2}", "time.dt_over_tcoll")])
def test_the_dry_run_refuses_impossible_physics_by_key(tmp_path, override, key):
    shutil.copy(TINY_CONFIG, tmp_path / "config.yaml")
    cfg = yaml.safe_load(TINY_CONFIG.read_text())
    cfg["presets"]["tiny"] = {k: v for k, v in cfg["presets"]["tiny"].items() if k not in ("silo", "time")}
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(cfg))
    out = snakemake(tmp_path, "-n", "--config", override, check=False)
    assert out.returncode != 0 and key in out.stdout + out.stderr
    assert not (tmp_path / "results").exists()


def test_a_changed_template_re_renders_and_an_unchanged_one_does_not(sweep, tmp_path):
    work = copy_project(tmp_path / "project")
    for name in ("config.yaml", "results", ".snakemake"):
        src = sweep / name
        (shutil.copytree if src.is_dir() else shutil.copy)(src, work / name, **({"symlinks": True} if src.is_dir() else {}))
    env = dict(os.environ, PYTHONPATH=str(work))

    def plan():
        out = subprocess.run([sys.executable, "-m", "snakemake", "-n"], cwd=work, env=env, capture_output=True, text=True)
        assert out.returncode == 0, out.stdout + out.stderr
        return planned_rules(out)

    # the copy's Python files are written anew, after the sweep's outputs: the analysis, which depends on
    # the code it runs, is planned again; the decks depend on what they render (the render rule's code
    # version), and are not
    assert plan() == {"fit", "figures", "report", "all"}
    inject = work / "templates" / "inject.in.j2"
    inject.write_text(inject.read_text() + "# an edit\n")
    assert {"render", "simulate"} <= plan()


def test_a_target_is_made_with_its_own_presets_physics(tmp_path):
    """Under the default preset (quick: N = 300), results/paper/... renders the paper's N = 2000 disks,
    and a target whose preset config.yaml does not define is refused with that preset's name."""
    shutil.copy(REPO / "config.yaml", tmp_path / "config.yaml")
    assert yaml.safe_load((tmp_path / "config.yaml").read_text())["preset"] == "quick"
    snakemake(tmp_path, "results/paper/decks/R3.60/seed1")
    params = json.loads((tmp_path / "results/paper/decks/R3.60/seed1/params.json").read_text())
    assert params["n"] == 2000 and params["width"] == 15.0
    out = snakemake(tmp_path, "-n", "results/nosuch/decks/R3.60/seed1", check=False)
    assert out.returncode != 0 and "preset 'nosuch'" in out.stdout + out.stderr
    assert not (tmp_path / "results" / "nosuch").exists()


def test_a_ledger_analysed_under_another_default_takes_its_own_presets_settings(tmp_path):
    """The ledger's analysis reads the bootstrap of the preset its dataset.json records."""
    cfg = yaml.safe_load((REPO / "config.yaml").read_text())
    cfg["presets"]["fast14"].setdefault("analysis", {})["bootstrap"] = 7
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(cfg))
    shutil.copytree(REPO / "data" / "fast14", tmp_path / "data" / "fast14")
    out = snakemake(tmp_path, "-n", "-p", "results/ledger/fast14/fits.json")
    assert "--bootstrap 7 " in out.stdout


def test_another_engine_sweeps_into_its_own_results(tmp_path):
    """--config engine=lammps runs the same preset in LAMMPS under results/<preset>@lammps/, beside (never
    over) LIGGGHTS' results/<preset>/; each deck's params say its engine."""
    shutil.copy(TINY_CONFIG, tmp_path / "config.yaml")
    lammps = snakemake(tmp_path, "-n", "--config", "engine=lammps")
    assert "results/tiny@lammps/report.md" in lammps.stdout and "results/tiny/" not in lammps.stdout
    liggghts = snakemake(tmp_path, "-n")
    assert "results/tiny/report.md" in liggghts.stdout and "@lammps" not in liggghts.stdout
    out = snakemake(tmp_path, "results/tiny@lammps/decks/R2.60/seed1")
    params = json.loads((tmp_path / "results/tiny@lammps/decks/R2.60/seed1/params.json").read_text())
    assert params["engine"] == "lammps" and "nve/sphere disc" in (tmp_path / "results/tiny@lammps/decks/R2.60/seed1/in.silo").read_text()
    assert out.returncode == 0


def test_the_install_step_asks_for_lammps_only_when_a_config_does(tmp_path):
    from settings.engines import requested
    assert requested("sweep", []) == {"liggghts"}
    for args in (["--config", "engine=lammps", "-n"], ["-C", "engine=lammps"], ["--config=engine=lammps"],
                 ["--config", "preset=fast14_lammps"], ["--config", "engine=liggghts", "preset=fast14_lammps"]):
        assert requested("sweep", args) == {"lammps"}, args
    assert "lammps" in requested("sweep", ["results/quick@lammps/report.md"])
    (tmp_path / "over.yaml").write_text("engine: lammps\n")
    assert requested("sweep", ["--configfile", str(tmp_path / "over.yaml")]) == {"lammps"}
    assert requested("campaign", ["--hours", "1", "--preset", "fast14", "fast14_lammps"]) == {"liggghts", "lammps"}
    assert requested("campaign", ["--preset=fast14_lammps"]) == {"lammps"}
    assert requested("campaign", ["--hours", "1"]) == {"liggghts"}  # the campaign's own preset, fast14
    assert requested("campaign", ["--preset", "fast14", "--", "--config", "engine=lammps"]) == {"liggghts"}  # Snakemake's


def test_a_results_folder_names_its_engine_and_refuses_the_other():
    from settings.config import ConfigError, read_raw, target_config, target_name
    raw = read_raw()
    assert target_config(raw, "quick@lammps")["engine"] == "lammps" and target_config(raw, "quick")["engine"] == "liggghts"
    assert target_name(target_config(raw, "fast14_lammps@lammps")) == "fast14_lammps@lammps"
    with pytest.raises(ConfigError, match="its folder is results/fast14_lammps@lammps/"):
        target_config(raw, "fast14_lammps")
    with pytest.raises(ConfigError, match="its folder is results/quick@lammps/"):
        target_config(dict(raw, engine="lammps"), "quick")
    with pytest.raises(ConfigError, match="unknown engine 'lamps'"):
        target_config(raw, "quick@lamps")
