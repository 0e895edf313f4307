# One analysis for a sweep and for a ledger, over an input prefix: results/<preset>/ (the sweep's
# avalanches.csv) or results/ledger/<dataset>/ (the ledger's).  Its settings come from the prefix's
# preset (rules/common.smk: analysis_settings).  Each rule depends on the Python code it runs (code_of).


localrules:
    figures,
    report,


rule fit:
    input:
        table="results/{prefix}/avalanches.csv",
        code=code_of("postproc.stats.fit"),
    output:
        fits="results/{prefix}/fits.json",
        stats="results/{prefix}/stats.csv",
    log:
        "logs/fit/{prefix}.log",
    conda:
        "../envs/silo.yaml"
    params:
        bootstrap=lambda wildcards: analysis_settings(wildcards.prefix)["bootstrap"],
        lr_sims=lambda wildcards: analysis_settings(wildcards.prefix)["lr_sims"],
    shell:
        "python -m postproc.stats.fit {input.table} --out-json {output.fits} --out-csv {output.stats}"
        " --bootstrap {params.bootstrap} --lr-sims {params.lr_sims} > {log} 2>&1"


rule figures:
    input:
        table="results/{prefix}/avalanches.csv",
        fits="results/{prefix}/fits.json",
        code=code_of("postproc.pages.figures"),
    output:
        report(multiext("results/{prefix}/figures/", *ANALYSIS_FIGURES), category="figures"),
    log:
        "logs/figures/{prefix}.log",
    conda:
        "../envs/silo.yaml"
    params:
        bin=lambda wildcards: analysis_settings(wildcards.prefix)["histogram_bin"],
        figure_R=lambda wildcards: analysis_settings(wildcards.prefix)["figure_R"],
    shell:
        "python -m postproc.pages.figures --tables {input.table} --fits {input.fits}"
        " --bin {params.bin} --figure-R {params.figure_R} --outdir results/{wildcards.prefix}/figures > {log} 2>&1"


rule report:
    input:
        fits="results/{prefix}/fits.json",
        summary=report_summary,
        figures=report_figures,
        about=report_about,
        code=code_of("postproc.pages.report"),
    output:
        "results/{prefix}/report.md",
    log:
        "logs/report/{prefix}.log",
    conda:
        "../envs/silo.yaml"
    params:
        who=report_who,
        summary=summary_flag,
    shell:
        "python -m postproc.pages.report --fits {input.fits} {params.who} {params.summary}"
        " --figures results/{wildcards.prefix}/figures --out {output} > {log} 2>&1"
