# The sweep: render each (R, seed)'s deck, run it as a chain of LIGGGHTS segments, read its
# avalanches, and combine the runs of a preset.  Every rule takes its preset from {preset}.


localrules:
    all,
    render,
    avalanches,
    combine,
    jammed,


rule render:
    output:
        directory("results/{preset}/decks/R{R}/seed{seed}"),
    log:
        "logs/render/{preset}/R{R}_seed{seed}.log",
    conda:
        "../envs/silo.yaml"
    params:
        cfg=deck_config,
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
        "../envs/silo.yaml"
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
        "../envs/silo.yaml"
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
        "../envs/silo.yaml"
    shell:
        "python -m postproc.storage.combine {input} --out {output} > {log} 2>&1"


rule jammed:
    """A picture of the first jammed configuration of the preset's figure run."""
    input:
        figure_run,
    output:
        report("results/{preset}/figures/jammed.png", category="figures"),
    log:
        "logs/jammed/{preset}.log",
    conda:
        "../envs/silo.yaml"
    shell:
        "python -m postproc.pages.figures --jam-run {input} --out-jammed {output} > {log} 2>&1"
