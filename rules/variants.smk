# What sets ⟨s⟩: every variant ledger (a preset with a `base`) against its base's, at the base's
# analysis.variants_R, and ⟨s⟩ against each knob of its analysis.variant_scans, from the ledgers alone.


localrules:
    variants,
    variants_table,
    variants_scan,


rule variants:
    """`snakemake --cores 2 variants`: results/variants/<base>.md and <base>.png, and per knob of
    analysis.variant_scans ⟨s⟩ against it, results/variants/<base>/scan_<knob>.{md,png}."""
    input:
        variants_targets,


rule variants_table:
    input:
        variant_files,
    output:
        table="results/variants/{base}.md",
        figure="results/variants/{base}.png",
    log:
        "logs/variants/{base}.log",
    conda:
        "../envs/silo.yaml"
    params:
        R=variants_R,
        variants=variant_args,
    shell:
        "python -m postproc.stats.variants --base data/{wildcards.base} --R {params.R} {params.variants}"
        " --figure {output.figure} > {output.table} 2> {log}"


rule variants_scan:
    """⟨s⟩ against one knob (analysis.variant_scans) over the variants that change only it."""
    input:
        variant_files,
    output:
        table="results/variants/{base}/scan_{knob}.md",
        figure="results/variants/{base}/scan_{knob}.png",
    log:
        "logs/variants/{base}_scan_{knob}.log",
    conda:
        "../envs/silo.yaml"
    params:
        R=variants_R,
        variants=variant_args,
    shell:
        "python -m postproc.stats.scan --knob {wildcards.knob} --base data/{wildcards.base} --R {params.R} {params.variants}"
        " --figure {output.figure} > {output.table} 2> {log}"
