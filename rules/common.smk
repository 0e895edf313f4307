# What every workflow needs: each preset's resolved parameters, the committed ledgers, and where a
# target's analysis settings come from.  A target's wildcards decide its parameters: results/<preset>/
# takes presets.<preset> (results/<preset>@lammps/ the same run by LAMMPS), results/ledger/<dataset>/
# the preset its data/<dataset>/dataset.json names.
import functools
import json
from pathlib import Path

from settings.config import BEST, STATED, REPO, ConfigError, deck_parameters, plan_dataset, resolve, target_config, target_name
from decks.params import derive, format_R, segment_plan
from decks.provenance import deck_code_version, module_code
from postproc.pages import files as results_pages
from postproc.stats.statistics import nearest

DECK_CODE = deck_code_version()
# the committed ledgers (./run campaign): data/<dataset>/dataset.json
LEDGERS = sorted(p.parent.name for p in Path("data").glob("*/dataset.json"))
BEST_LEDGER = plan_dataset(config, BEST)  # the data set the best point's plan fills (its Fig. 4 in docs/)


RESULTS_PAGES = results_pages()  # the pages the docs rule writes under docs/
PAPER_FIGURES = ("histogram", "cumulative", "collapse", "mean_vs_R")  # the ledger's figures of the paper's Figs. 1-4


@functools.cache
def _code_of(module):
    cwd = Path.cwd().resolve()
    paths = (REPO.resolve() / f for f in module_code(module, REPO))
    return tuple(str(p.relative_to(cwd)) if p.is_relative_to(cwd) else str(p) for p in paths)


def code_of(module):
    """The Python files `python -m <module>` runs (decks.provenance.module_code): a rule's input, so that an
    edit of the code that computes an output makes it again.  Paths from the working directory, or absolute
    where the code lies outside it (a sweep run in another folder with this Snakefile)."""
    return list(_code_of(module))


def best_figures(wildcards):
    """Figs. 1-4 of the data set the best point's plan fills, or an error naming the plan's setting."""
    if BEST_LEDGER not in LEDGERS:
        raise ValueError(f"campaign.plans.{BEST} fills data/{BEST_LEDGER}/, which has no dataset.json: name a "
                         "committed data set there (its `dataset`), or run its campaign first")
    return [f"results/ledger/{BEST_LEDGER}/figures/{name}.png" for name in PAPER_FIGURES]


@functools.cache
def preset_config(preset):
    """The merged parameters of results/<preset>/ (settings.config.target_config: a preset P, or P@ENGINE
    for P run by that engine), or a refusal that names it."""
    try:
        return target_config(config, preset)
    except ConfigError as exc:
        raise ValueError(f"preset {preset!r} (a results/{preset}/ target or --config preset=): {exc}") from None


def default_target(preset):
    """results/<this>/ of the sweep `snakemake` runs: the preset, with @ENGINE when the config runs it in
    another engine than LIGGGHTS (its own `engine`, the top-level one, or --config engine=)."""
    try:
        return target_name(resolve(config, preset))
    except ConfigError as exc:
        raise ValueError(f"preset {preset!r} (--config preset=): {exc}") from None


def check_physics(preset):
    """Every (R, seed) of a preset's sweep derives (geometry, time step, calibration), or an error."""
    cfg = preset_config(preset)
    for R in cfg["sweep"]["R"]:
        for seed in cfg["sweep"]["seeds"]:
            derive(cfg, R, seed)


def sweep_R(preset):
    return [format_R(r) for r in preset_config(preset)["sweep"]["R"]]


def sweep_seeds(preset):
    return [str(s) for s in preset_config(preset)["sweep"]["seeds"]]


def sweep_outputs(preset):
    return [f"results/{preset}/{name}" for name in ("report.md", "fits.json", "stats.csv", "avalanches.csv")]


def deck_config(wildcards):
    """The parameters a deck depends on, as JSON (a change re-renders and reruns the runs)."""
    return json.dumps(deck_parameters(preset_config(wildcards.preset)), sort_keys=True)


@functools.cache
def dataset_preset(dataset):
    """The preset data/<dataset>/dataset.json records; it must be in config.yaml."""
    path = Path("data") / dataset / "dataset.json"
    try:
        with open(path, encoding="utf-8") as fh:
            preset = json.load(fh)["preset"]
    except (OSError, ValueError, KeyError) as exc:
        raise ValueError(f"{path}: cannot read the ledger's preset ({exc})") from None
    if preset not in (config.get("presets") or {}):
        raise ValueError(f"{path} names preset {preset!r}, which config.yaml does not define: its analysis "
                         f"settings (bootstrap, bins, figure R) would be a guess")
    return preset


def analysis_settings(prefix):
    """The `analysis` section for results/<prefix>/: a sweep's preset, or a ledger's recorded one.  A ledger's
    analysis does not depend on the engine that this config runs (--config engine=lammps), so its preset is
    resolved as config.yaml gives it, not as a results/ folder of that engine."""
    kind, _, name = prefix.rpartition("/")
    if kind != "ledger":
        return preset_config(prefix)["analysis"]
    preset = dataset_preset(name)
    try:
        return resolve(config, preset)["analysis"]
    except ConfigError as exc:
        raise ValueError(f"data/{name}/dataset.json's preset {preset!r}: {exc}") from None


def files_of_ledger(dataset):
    """Every table and record of a ledger: a run added to it makes what is made from it again."""
    root = Path("data") / dataset
    return [str(root / "dataset.json")] + sorted(str(p) for p in root.glob("R*/seed*.*"))


# ---- sweep.smk

def segments(preset):
    return [f"{k:03d}" for k in range(segment_plan(preset_config(preset)["sweep"])[1])]


def previous_segment(wildcards):
    k = int(wildcards.seg)
    if k == 0:
        return []
    return f"results/{wildcards.preset}/runs/R{wildcards.R}/seed{wildcards.seed}/seg{k - 1:03d}"


def previous_flag(wildcards, input):
    return f"--previous {input.previous}" if input.previous else ""


def segment_chain(wildcards):
    return expand(
        "results/{preset}/runs/R{R}/seed{seed}/seg{seg}",
        preset=wildcards.preset,
        R=wildcards.R,
        seed=wildcards.seed,
        seg=segments(wildcards.preset),
    )


def run_tables(wildcards):
    return expand(
        "results/{preset}/avalanches/R{R}/seed{seed}.csv",
        preset=wildcards.preset,
        R=sweep_R(wildcards.preset),
        seed=sweep_seeds(wildcards.preset),
    )


def figure_run(wildcards):
    """The first segment of the first seed at the preset's figure R (the nearest swept R)."""
    R = nearest(sweep_R(wildcards.preset), preset_config(wildcards.preset)["analysis"]["figure_R"])
    return f"results/{wildcards.preset}/runs/R{R}/seed{sweep_seeds(wildcards.preset)[0]}/seg000"


# ---- analysis.smk

ANALYSIS_FIGURES = ("histogram.png", "cumulative.png", "collapse.png", "mean_vs_R.png", "models.png")


def is_ledger(wildcards):
    return wildcards.prefix.startswith("ledger/")


def report_figures(wildcards):
    """The figures a report shows: the analysis' five, and a sweep's jammed configuration."""
    out = [f"results/{wildcards.prefix}/figures/{f}" for f in ANALYSIS_FIGURES]
    if not is_ledger(wildcards):
        out.append(f"results/{wildcards.prefix}/figures/jammed.png")
    return out


def report_summary(wildcards):
    """A ledger's report shows its runs and their cost; a sweep's has no such table."""
    return [f"results/{wildcards.prefix}/summary.md"] if is_ledger(wildcards) else []


def summary_flag(wildcards, input):
    return f"--summary {input.summary}" if input.summary else ""


def report_about(wildcards):
    """What heads a ledger's report: its dataset.json, the config its recorded preset is read in, and the
    decks, settings and templates whose physics hash says whether that preset still renders the runs' physics."""
    if not is_ledger(wildcards):
        return []
    name = wildcards.prefix.rpartition("/")[2]
    code = sorted(str(p) for d in ("decks", "settings") for p in Path(d).glob("*.py"))
    return [f"data/{name}/dataset.json", "config.yaml", *code, *sorted(str(p) for p in Path("templates").rglob("*.j2"))]


def report_who(wildcards):
    """A sweep's report names its preset; a ledger's, its folder (postproc.pages.report reads what its runs are)."""
    name = wildcards.prefix.rpartition("/")[2]
    return f"--dataset data/{name} --config config.yaml" if is_ledger(wildcards) else f"--preset {name}"


# ---- ledger.smk

def ledger_files(wildcards):
    return files_of_ledger(wildcards.dataset)


# ---- variants.smk

@functools.cache
def variant_ledgers() -> dict:
    """base dataset -> the committed ledgers of presets built on it: each data set's base is its recorded
    preset's, and a data set whose preset now renders other physics (postproc.stats.search.dataset_config) is
    nobody's variant.  Computed when a variants target asks (it renders a deck per data set)."""
    from postproc.stats.search import dataset_config

    out = {}
    for d in LEDGERS:
        preset = dataset_preset(d)
        base = (config.get("presets", {}).get(preset) or {}).get("base")
        if base in LEDGERS and not dataset_config(config, Path("data") / d)[1]:
            out.setdefault(base, []).append(d)
    return out


def variants_targets(wildcards):
    """results/variants/<base>.md, and per knob of its analysis.variant_scans its scan, for every base."""
    bases = sorted(variant_ledgers())
    return [f"results/variants/{base}.md" for base in bases] + [
        f"results/variants/{base}/scan_{knob}.md"
        for base in bases for knob in analysis_settings(f"ledger/{base}")["variant_scans"]]


def variant_files(wildcards):
    return [f for d in [wildcards.base] + variant_ledgers()[wildcards.base] for f in files_of_ledger(d)]


def variant_args(wildcards):
    return " ".join(f"data/{d}" for d in variant_ledgers()[wildcards.base])


def variants_R(wildcards):
    return analysis_settings(f"ledger/{wildcards.base}")["variants_R"]
