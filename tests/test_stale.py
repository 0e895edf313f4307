"""Nothing stale: a ledger's analysis (its table, fits, figures and report) and the results page depend on
the Python code that computes them, so that editing that code plans them again, and editing code they do
not run plans nothing.  On a scratch copy of the project with a few committed data sets, whose outputs are
marked made by --touch rather than computed."""

import os
import re
import shutil
import subprocess
import sys

from conftest import REPO, copy_project

DATASET = "fast_kt1"  # a small committed data set: 2 runs at one R
TARGET = f"results/ledger/{DATASET}/report.md"


def project(tmp_path, *datasets):
    work = copy_project(tmp_path / "project")
    for name in datasets:
        shutil.copytree(REPO / "data" / name, work / "data" / name)
    return work


def snakemake(work, target, *args) -> str:
    """The output of Snakemake on a target in the copy, with the copy's own Snakefile and code."""
    env = dict(os.environ, PYTHONPATH=str(work), PATH=f"{os.path.dirname(sys.executable)}:{os.environ['PATH']}")
    out = subprocess.run([sys.executable, "-m", "snakemake", "--cores", "1", *args, target], cwd=work, env=env,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


def planned(work, target=TARGET) -> dict[str, int]:
    """Rule -> jobs of a dry run of the target."""
    table = re.findall(r"^(\w+)\s+(\d+)$", snakemake(work, target, "-n"), re.M)
    return {name: int(n) for name, n in table if name != "total"}


def made(work, target=TARGET):
    """Every output of the target's jobs exists (empty where it did not) and is marked made (--touch),
    without running them."""
    for line in re.findall(r"^\s+output: (.+)$", snakemake(work, target, "-n"), re.M):
        for name in line.split(", "):
            (work / name).parent.mkdir(parents=True, exist_ok=True)
            (work / name).touch()
    snakemake(work, target, "--touch")


def edit(path, old: str, new: str):
    text = path.read_text(encoding="utf-8")
    assert text.count(old) == 1, (path, old)
    path.write_text(text.replace(old, new), encoding="utf-8")


def test_an_edited_model_function_plans_the_fit_the_figures_and_the_report_again(tmp_path):
    work = project(tmp_path, DATASET)
    made(work)
    assert planned(work) == {}

    # code that none of the ledger's analysis imports: still nothing to do
    edit(work / "postproc" / "pages" / "verdict.py", '"""Past the paper', '"""An edit. Past the paper')
    assert planned(work) == {}

    # the exponential model's ln μ(R), which postproc.stats.fit and postproc.pages.figures import from postproc.stats.models
    edit(work / "postproc" / "stats" / "models.py", "return ln_s0 + inv_R0 * R\n", "return ln_s0 + 1.01 * inv_R0 * R\n")
    plan = planned(work)
    assert {"fit", "figures", "report"} <= set(plan) and "ledger_table" not in plan, plan

    # the per-R statistics, which the ledger's table and summary are written with
    made(work)
    edit(work / "postproc" / "stats" / "statistics.py", "\ndef per_R(table", "\n# an edit\ndef per_R(table")
    assert "ledger_table" in planned(work)


def test_an_edited_model_function_plans_the_results_page_with_the_fits_and_figures_it_shows(tmp_path):
    """`snakemake docs` on the data sets of its figures (fast14, and published for the best point's Fig. 4):
    an edit of a model plans the page again with the fits and figures it is made from, not beside them."""
    work = project(tmp_path, "fast14", "published")
    made(work, "docs")
    assert planned(work, "docs") == {}
    edit(work / "postproc" / "stats" / "models.py", "return ln_s0 + inv_R0 * R\n", "return ln_s0 + 1.01 * inv_R0 * R\n")
    plan = planned(work, "docs")
    assert plan.get("fit") == plan.get("figures") == 2 and "docs" in plan, plan
