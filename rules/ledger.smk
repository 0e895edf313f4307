# The committed ledger data/<dataset>/ (./run campaign): one avalanche table and the cost summary
# per data set, then the analysis of rules/analysis.smk under results/ledger/<dataset>/, and the
# results page docs/results.md with the README's results table, generated from the ledger alone.


localrules:
    ledger,
    ledger_table,
    docs,
    beyond,


rule ledger:
    """Stats, fits, the paper's figures and the report of every committed ledger data/<dataset>/,
    from the ledger alone (LIGGGHTS does not run): `snakemake --cores 2 ledger`."""
    input:
        expand("results/ledger/{dataset}/report.md", dataset=LEDGERS),


rule ledger_table:
    """One avalanche table and the per-R cost table of a ledger; refuses mixed physics."""
    input:
        ledger=ledger_files,
        code=sorted({*code_of("postproc.storage.ledger"), *code_of("postproc.stats.summary")}),
    output:
        table="results/ledger/{dataset}/avalanches.csv",
        summary="results/ledger/{dataset}/summary.md",
    log:
        "logs/ledger/{dataset}_table.log",
    conda:
        "../envs/silo.yaml"
    shell:
        "(python -m postproc.storage.ledger table data/{wildcards.dataset} --out {output.table}"
        " && python -m postproc.stats.summary data/{wildcards.dataset} --out {output.summary}) > {log} 2>&1"


rule docs:
    """docs/results.md, the index that answers first, and its pages under docs/results/ (postproc.pages
    names them), README.md (README.in.md with its results block filled in), the paper's figures from the stated physics (config.yaml's
    roles.stated) and from the data set the best point's plan fills (docs/fig1-4_<data set>.png), the stated
    physics' flow rate (docs/flow_<stated>.png) and Fig. 4 of both (docs/fig4_reproduction.png), from the
    committed ledger alone: `snakemake --cores 2 docs`.
    A test fails when a committed page or the table is not what the ledger gives."""
    input:
        ledgers=[f for d in LEDGERS for f in files_of_ledger(d)],
        config="config.yaml",
        figures=expand("results/ledger/{stated}/figures/{name}.png", stated=STATED, name=PAPER_FIGURES),
        best=best_figures,  # Figs. 1-4 of the data set the best point's plan fills
        # a change to the analysis regenerates the pages, and so does one to the decks and templates, whose
        # physics hashes decide which data sets are the best point's physics
        code=sorted(str(p) for d in ("postproc", "decks", "settings") for p in Path(d).rglob("*.py")),
        templates=sorted(str(p) for p in Path("templates").rglob("*.j2")),
        engines="docs/engines/table.csv",  # the engines benchmark as committed (snakemake benchmark_engines)
        engine_runs=sorted(str(p) for p in Path("docs/engines/runs").glob("*/*")),  # and its runs, for their spread
        beyond="docs/beyond.json",  # the verdict past the paper's range, which the answer states and links
        readme_source="README.in.md",  # the hand-written README, its results block empty
    output:
        pages=[f"docs/{name}" for name in RESULTS_PAGES],
        figures=expand("docs/fig{k}_{dataset}.png", k=(1, 2, 3, 4), dataset=sorted({STATED, BEST_LEDGER})),
        flow=f"docs/flow_{STATED}.png",
        reproduction="docs/fig4_reproduction.png",  # the README's figure: Fig. 4 of the stated and the best physics
        readme="README.md",  # README.in.md with its results block filled in
    params:
        # each data set whose Figs. 1-4 the pages show, with the folder of its ledger's figures
        figures=" ".join(f"--figures {d}=results/ledger/{d}/figures" for d in sorted({STATED, BEST_LEDGER})),
    log:
        "logs/docs/results.log",
    conda:
        "../envs/silo.yaml"
    shell:
        "python -m postproc.pages --data data --config {input.config} --engines {input.engines}"
        " --docs docs --readme-source {input.readme_source} --readme {output.readme} --flow-figure {output.flow}"
        " --beyond {input.beyond} {params.figures} > {log} 2>&1"


rule beyond:
    """docs/beyond.md, docs/fig4_beyond.png and docs/beyond.json: the avalanches past the paper's range against
    the predictions frozen in docs/predictions.json, and the four models refitted over every R
    (postproc.pages.verdict); the README's answer states the json's few numbers."""
    input:
        ledgers=[f for d in LEDGERS for f in files_of_ledger(d)],
        predictions="docs/predictions.json",
        code=code_of("postproc.pages.verdict"),
    output:
        page="docs/beyond.md",
        figure="docs/fig4_beyond.png",
        summary="docs/beyond.json",  # what the README says of it (postproc.pages.verdict.summary)
    log:
        "logs/docs/beyond.log",
    conda:
        "../envs/silo.yaml"
    shell:
        "python -m postproc.pages.verdict --data data --predictions {input.predictions} --out {output.page}"
        " --figure {output.figure} --summary {output.summary} > {log} 2>&1"
