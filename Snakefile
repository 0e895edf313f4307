# silo-jamming sweep: render decks -> run LIGGGHTS -> avalanches -> fits -> figures -> report.
# `snakemake --cores 2` runs the preset named in config.yaml; `--config preset=paper` another.
import json
import sys
from pathlib import Path

from snakemake.utils import min_version, validate

from settings.config import ConfigError, coerce_config, resolve, shadowed
from decks.params import derive, format_R, segment_plan
from decks.provenance import deck_code_version
from postproc.statistics import nearest

min_version("9.0")


configfile: "config.yaml"


# nested --config values arrive as strings: make them the schema's types (or name the key)
_coerced = coerce_config(config)
config.clear()
config.update(_coerced)
validate(config, schema="schemas/config.schema.yaml")
CFG = resolve(config)
PRESET = CFG["preset"]
for _note in shadowed(config, PRESET):
    print(_note, file=sys.stderr)
RS = [format_R(r) for r in CFG["sweep"]["R"]]
SEEDS = [str(s) for s in CFG["sweep"]["seeds"]]
# every physical check (geometry, time step, calibration) before anything runs, `-n` included
for _R in CFG["sweep"]["R"]:
    for _seed in CFG["sweep"]["seeds"]:
        derive(CFG, _R, _seed)
DECK_CODE = deck_code_version()
SEGMENTS = [f"{k:03d}" for k in range(segment_plan(CFG["sweep"])[1])]
OUT = f"results/{PRESET}"
# the committed ledgers (./run campaign): data/<dataset>/dataset.json
LEDGERS = sorted(p.parent.name for p in Path("data").glob("*/dataset.json"))


wildcard_constraints:
    preset=r"[A-Za-z0-9_.-]+",
    R=r"\d+\.\d{2}",
    seed=r"\d+",
    seg=r"\d{3}",
    dataset=r"[A-Za-z0-9_.-]+",
    base=r"[A-Za-z0-9_.-]+",
    knob=r"[a-z_]+\.[a-z_0-9]+",


def deck_config():
    """The parameters a deck depends on (a change re-renders and reruns the runs)."""
    keep = ("disks", "contact", "silo", "time", "protocol", "output")
    cfg = {k: CFG[k] for k in keep}
    cfg["sweep"] = {k: CFG["sweep"][k] for k in ("avalanches", "segment_avalanches")}
    cfg["preset"] = PRESET
    return json.dumps(cfg, sort_keys=True)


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
        seg=SEGMENTS,
    )


def run_tables(wildcards):
    return expand(
        "results/{preset}/avalanches/R{R}/seed{seed}.csv",
        preset=wildcards.preset,
        R=RS,
        seed=SEEDS,
    )


def figure_run(wildcards):
    R = nearest(RS, CFG["analysis"]["figure_R"])
    return f"results/{wildcards.preset}/runs/R{R}/seed{SEEDS[0]}/seg000"


def files_of_ledger(dataset):
    """Every table and record of a ledger: a run added to it makes what is made from it again."""
    root = Path("data") / dataset
    return [str(root / "dataset.json")] + sorted(str(p) for p in root.glob("R*/seed*.*"))


def ledger_files(wildcards):
    return files_of_ledger(wildcards.dataset)


def variant_ledgers() -> dict:
    """base dataset -> the committed ledgers of presets built on it (issue 11's variants)."""
    out = {}
    for d in LEDGERS:
        base = (config.get("presets", {}).get(d) or {}).get("base")
        if base in LEDGERS:
            out.setdefault(base, []).append(d)
    return out


VARIANTS = variant_ledgers()


def ledger_analysis(wildcards):
    """The `analysis` settings of the ledger's preset (the top-level ones if it is not in config.yaml)."""
    with open(
        Path("data") / wildcards.dataset / "dataset.json", encoding="utf-8"
    ) as fh:
        preset = json.load(fh)["preset"]
    try:
        return resolve(config, preset)["analysis"]
    except ConfigError:
        return resolve(config, "paper")["analysis"]


# On a cluster (--profile profiles/slurm) only LIGGGHTS' segments and the bootstrap fits are worth a
# batch job: the rest take seconds, and each sbatch round trip would add the plugin's status polling
# (10-40 s a step) to the sweep's critical path.
localrules:
    all,
    render,
    avalanches,
    combine,
    figures,
    report,
    ledger,
    variants,
    variants_table,
    variants_scan,
    ledger_table,
    ledger_figures,
    ledger_report,


rule all:
    input:
        f"{OUT}/report.md",
        f"{OUT}/fits.json",
        f"{OUT}/stats.csv",
        f"{OUT}/avalanches.csv",


rule crosscheck:
    """LIGGGHTS against the reference DEM on the cross-check scenes (paper parameters):
    `snakemake --cores 2 crosscheck`."""
    input:
        "config.yaml",
    output:
        multiext(
            "results/crosscheck/",
            "table.md",
            "table.csv",
            "convergence.csv",
            "crosscheck.png",
            "meta.json",
        ),
    log:
        "logs/crosscheck/crosscheck.log",
    benchmark:
        "benchmarks/crosscheck/crosscheck.tsv"
    conda:
        "envs/silo.yaml"
    shell:
        "python -m decks.refdem --config {input} --preset paper crosscheck --out results/crosscheck > {log} 2>&1"


rule benchmark:
    """Cost against error of every speed knob (paper preset, R = 3.6), measured side by side:
    `snakemake --cores 2 benchmark`."""
    input:
        "config.yaml",
    output:
        multiext(
            "results/benchmark/",
            "table.md",
            "table.csv",
            "cost_error.png",
            "meta.json",
        ),
    log:
        "logs/benchmark/benchmark.log",
    benchmark:
        "benchmarks/benchmark/benchmark.tsv"
    conda:
        "envs/silo.yaml"
    threads: 2
    shell:
        "python -m decks.benchmark --config {input} --base paper --R 3.6 --avalanches 8 --jobs {threads} --reuse"
        " --out results/benchmark"
        " > {log} 2>&1"


rule render:
    output:
        directory("results/{preset}/decks/R{R}/seed{seed}"),
    log:
        "logs/render/{preset}/R{R}_seed{seed}.log",
    conda:
        "envs/silo.yaml"
    params:
        cfg=deck_config(),
        code=DECK_CODE,  # templates and deck code: an edit re-renders (a campaign passes --rerun-triggers mtime)
    shell:
        "python -m decks.render --config-json '{params.cfg}' --R {wildcards.R} --seed {wildcards.seed}"
        " --out {output} > {log} 2>&1"


rule simulate:
    """One segment of a run: continues from the previous segment's restart file."""
    input:
        deck="results/{preset}/decks/R{R}/seed{seed}",
        previous=previous_segment,
    output:
        directory("results/{preset}/runs/R{R}/seed{seed}/seg{seg}"),
    log:
        "logs/simulate/{preset}/R{R}_seed{seed}_seg{seg}.log",
    benchmark:
        "benchmarks/simulate/{preset}/R{R}_seed{seed}_seg{seg}.tsv"
    conda:
        "envs/silo.yaml"
    resources:
        runtime=24 * 60,  # minutes; the SLURM profile's set-resources may say more or less for a cluster
        mem_mb=2000,
    params:
        previous=previous_flag,
    shell:
        "python -m decks.run {input.deck} {output} --segment {wildcards.seg} {params.previous} --log {log}"


rule avalanches:
    input:
        segment_chain,
    output:
        "results/{preset}/avalanches/R{R}/seed{seed}.csv",
    log:
        "logs/avalanches/{preset}/R{R}_seed{seed}.log",
    conda:
        "envs/silo.yaml"
    shell:
        "python -m runfiles.avalanches --chain {input} --out {output} > {log} 2>&1"


rule combine:
    input:
        run_tables,
    output:
        "results/{preset}/avalanches.csv",
    log:
        "logs/combine/{preset}.log",
    conda:
        "envs/silo.yaml"
    shell:
        "python -m postproc.combine {input} --out {output} > {log} 2>&1"


rule fit:
    input:
        "results/{preset}/avalanches.csv",
    output:
        fits="results/{preset}/fits.json",
        stats="results/{preset}/stats.csv",
    log:
        "logs/fit/{preset}.log",
    conda:
        "envs/silo.yaml"
    params:
        bootstrap=CFG["analysis"]["bootstrap"],
        lr_sims=CFG["analysis"]["lr_sims"],
    shell:
        "python -m postproc.fit {input} --out-json {output.fits} --out-csv {output.stats}"
        " --bootstrap {params.bootstrap} --lr-sims {params.lr_sims} > {log} 2>&1"


rule figures:
    input:
        table="results/{preset}/avalanches.csv",
        fits="results/{preset}/fits.json",
        jam=figure_run,
    output:
        report(
            multiext(
                "results/{preset}/figures/",
                "histogram.png",
                "cumulative.png",
                "collapse.png",
                "mean_vs_R.png",
                "jammed.png",
            ),
            category="figures",
        ),
    log:
        "logs/figures/{preset}.log",
    conda:
        "envs/silo.yaml"
    params:
        bin=CFG["analysis"]["histogram_bin"],
        figure_R=CFG["analysis"]["figure_R"],
    shell:
        "python -m postproc.figures --tables {input.table} --fits {input.fits} --jam-run {input.jam}"
        " --bin {params.bin} --figure-R {params.figure_R} --outdir results/{wildcards.preset}/figures > {log} 2>&1"


rule report:
    input:
        fits="results/{preset}/fits.json",
        figures=rules.figures.output,
    output:
        "results/{preset}/report.md",
    log:
        "logs/report/{preset}.log",
    conda:
        "envs/silo.yaml"
    shell:
        "python -m postproc.report --fits {input.fits} --preset {wildcards.preset}"
        " --figures results/{wildcards.preset}/figures --out {output} > {log} 2>&1"


rule ledger:
    """Stats, fits, the paper's figures and the report of every committed ledger data/<dataset>/,
    from the ledger alone (LIGGGHTS does not run): `snakemake --cores 2 ledger`."""
    input:
        expand("results/ledger/{dataset}/report.md", dataset=LEDGERS),


rule variants:
    """What sets ⟨s⟩: every variant ledger against its base at analysis.variants_R, from the ledgers
    alone (`snakemake --cores 2 variants`): results/variants/<base>.md and <base>.png, and per knob of
    analysis.variant_scans ⟨s⟩ against it, results/variants/<base>/scan_<knob>.{md,png}."""
    input:
        expand("results/variants/{base}.md", base=sorted(VARIANTS)),
        expand(
            "results/variants/{base}/scan_{knob}.md",
            base=sorted(VARIANTS),
            knob=CFG["analysis"]["variant_scans"],
        ),


rule variants_table:
    input:
        lambda wildcards: [f for d in [wildcards.base] + VARIANTS[wildcards.base] for f in files_of_ledger(d)],
    output:
        table="results/variants/{base}.md",
        figure="results/variants/{base}.png",
    log:
        "logs/variants/{base}.log",
    conda:
        "envs/silo.yaml"
    params:
        R=CFG["analysis"]["variants_R"],
        variants=lambda wildcards: " ".join(f"data/{d}" for d in VARIANTS[wildcards.base]),
    shell:
        "python -m postproc.variants --base data/{wildcards.base} --R {params.R} {params.variants}"
        " --figure {output.figure} > {output.table} 2> {log}"


rule variants_scan:
    """⟨s⟩ against one knob (analysis.variant_scans) over the variants that change only it."""
    input:
        lambda wildcards: [f for d in [wildcards.base] + VARIANTS[wildcards.base] for f in files_of_ledger(d)],
    output:
        table="results/variants/{base}/scan_{knob}.md",
        figure="results/variants/{base}/scan_{knob}.png",
    log:
        "logs/variants/{base}_scan_{knob}.log",
    conda:
        "envs/silo.yaml"
    params:
        R=CFG["analysis"]["variants_R"],
        variants=lambda wildcards: " ".join(f"data/{d}" for d in VARIANTS[wildcards.base]),
    shell:
        "python -m postproc.scan --knob {wildcards.knob} --base data/{wildcards.base} --R {params.R} {params.variants}"
        " --figure {output.figure} > {output.table} 2> {log}"


rule ledger_table:
    """One avalanche table and the per-R cost table of a ledger; refuses mixed physics."""
    input:
        ledger_files,
    output:
        table="results/ledger/{dataset}/avalanches.csv",
        summary="results/ledger/{dataset}/summary.md",
    log:
        "logs/ledger/{dataset}_table.log",
    conda:
        "envs/silo.yaml"
    shell:
        "(python -m postproc.ledger table data/{wildcards.dataset} --out {output.table}"
        " && python -m postproc.ledger summary data/{wildcards.dataset} --out {output.summary}) > {log} 2>&1"


rule ledger_fit:
    input:
        "results/ledger/{dataset}/avalanches.csv",
    output:
        fits="results/ledger/{dataset}/fits.json",
        stats="results/ledger/{dataset}/stats.csv",
    log:
        "logs/ledger/{dataset}_fit.log",
    conda:
        "envs/silo.yaml"
    params:
        bootstrap=lambda wildcards: ledger_analysis(wildcards)["bootstrap"],
        lr_sims=lambda wildcards: ledger_analysis(wildcards)["lr_sims"],
    shell:
        "python -m postproc.fit {input} --out-json {output.fits} --out-csv {output.stats}"
        " --bootstrap {params.bootstrap} --lr-sims {params.lr_sims} > {log} 2>&1"


rule ledger_figures:
    input:
        table="results/ledger/{dataset}/avalanches.csv",
        fits="results/ledger/{dataset}/fits.json",
    output:
        report(
            multiext(
                "results/ledger/{dataset}/figures/",
                "histogram.png",
                "cumulative.png",
                "collapse.png",
                "mean_vs_R.png",
            ),
            category="ledger",
        ),
    log:
        "logs/ledger/{dataset}_figures.log",
    conda:
        "envs/silo.yaml"
    params:
        bin=lambda wildcards: ledger_analysis(wildcards)["histogram_bin"],
        figure_R=lambda wildcards: ledger_analysis(wildcards)["figure_R"],
    shell:
        "python -m postproc.figures --tables {input.table} --fits {input.fits}"
        " --bin {params.bin} --figure-R {params.figure_R} --outdir results/ledger/{wildcards.dataset}/figures > {log} 2>&1"


rule ledger_report:
    input:
        fits="results/ledger/{dataset}/fits.json",
        summary="results/ledger/{dataset}/summary.md",
        figures=rules.ledger_figures.output,
    output:
        "results/ledger/{dataset}/report.md",
    log:
        "logs/ledger/{dataset}_report.log",
    conda:
        "envs/silo.yaml"
    shell:
        "python -m postproc.report --fits {input.fits} --preset {wildcards.dataset} --summary {input.summary}"
        " --figures results/ledger/{wildcards.dataset}/figures --out {output} > {log} 2>&1"
