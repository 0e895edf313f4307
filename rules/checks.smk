# The checks of the engines and the cost: LIGGGHTS (and LAMMPS' walls) against the reference DEM, and cost against error.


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
        "../envs/silo.yaml"
    shell:
        "python -m decks.refdem --config {input} --preset paper crosscheck --out results/crosscheck > {log} 2>&1"


rule wallcheck:
    """The silo's wall contacts (floor, side wall, the opening's edge) in LIGGGHTS, LAMMPS and the reference
    DEM, at the campaign's physics: `snakemake --cores 2 wallcheck`."""
    input:
        "config.yaml",
    output:
        multiext("results/wallcheck/", "table.md", "table.csv"),
    log:
        "logs/wallcheck/wallcheck.log",
    benchmark:
        "benchmarks/wallcheck/wallcheck.tsv"
    conda:
        "../envs/silo.yaml"
    shell:
        "python -m decks.refdem --config {input} --preset fast14 wallcheck --out results/wallcheck > {log} 2>&1"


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
        "../envs/silo.yaml"
    threads: 2
    shell:
        "python -m decks.benchmark --config {input} --base paper --R 3.6 --avalanches 8 --jobs {threads} --reuse"
        " --out results/benchmark"
        " > {log} 2>&1"


rule benchmark_engines:
    """LIGGGHTS and LAMMPS at paper and fast14, and the straightforward LAMMPS deck, side by side (R = 3.6):
    `snakemake --cores 2 benchmark_engines`.  Copies its table, meta and figure into docs/engines/, which
    the results page and the README's cost table are generated from (`snakemake --cores 2 docs`), and keeps
    its table and meta in docs/engines/runs/, whose spread over the runs the page gives too."""
    input:
        "config.yaml",
    output:
        multiext(
            "results/benchmark_engines/",
            "table.md",
            "table.csv",
            "cost_error.png",
            "meta.json",
        ),
    log:
        "logs/benchmark/benchmark_engines.log",
    benchmark:
        "benchmarks/benchmark/benchmark_engines.tsv"
    conda:
        "../envs/silo.yaml"
    threads: 2
    shell:
        "(python -m decks.benchmark --config {input} --engines --R 3.6 --avalanches 6 --jobs {threads} --reuse"
        " --out results/benchmark_engines --archive docs/engines/runs"
        " && mkdir -p docs/engines && cp {output} docs/engines/) > {log} 2>&1"


rule profile:
    """Where the time goes: each engine's own timing breakdown of a short `published` segment at R = 3.6 and
    4.5, and its wall time outside the `run` commands: `snakemake --cores 2 profile`.  Copies its table
    and meta into docs/engines/ (profile.csv, profile_meta.json) and writes the speed page's generated
    section from them.  PROFILE_NOTE, if set, is what else ran on the machine meanwhile (the page says it)."""
    input:
        "config.yaml",
    output:
        multiext("results/profile/", "table.md", "table.csv", "meta.json"),
    log:
        "logs/profile/profile.log",
    benchmark:
        "benchmarks/profile/profile.tsv"
    conda:
        "../envs/silo.yaml"
    threads: 2
    shell:
        "(python -m decks.profile run --config {input} --preset published --R 3.6 4.5 --jobs {threads}"
        " --note \"${{PROFILE_NOTE:-}}\" --out results/profile"
        " && mkdir -p docs/engines && cp results/profile/table.csv docs/engines/profile.csv"
        " && cp results/profile/meta.json docs/engines/profile_meta.json"
        " && python -m decks.profile page --table docs/engines/profile.csv --meta docs/engines/profile_meta.json"
        " --page docs/speed.md) > {log} 2>&1"


rule cuts:
    """Overhead cuts: each candidate edit of the deck (decks.overhead.CUTS) priced alone against the deck without
    cuts, side by side, with `published` at R = 3.6 in each engine: `snakemake --cores 2 cuts`.  Copies its
    table and meta into docs/engines/ (cuts.csv, cuts_meta.json) and writes the speed page's section from
    them.  CUTS_NOTE, if set, is what else ran on the machine meanwhile (the page says it)."""
    input:
        config="config.yaml",
        code=code_of("decks.cuts"),
        templates=sorted(str(p) for p in Path("templates").glob("*.j2")),
    output:
        multiext("results/cuts/", "table.md", "table.csv", "meta.json"),
    log:
        "logs/cuts/cuts.log",
    benchmark:
        "benchmarks/cuts/cuts.tsv"
    conda:
        "../envs/silo.yaml"
    threads: 2
    shell:
        "(python -m decks.cuts run --config {input.config} --preset published --R 3.6 --jobs {threads}"
        " --note \"${{CUTS_NOTE:-}}\" --out results/cuts"
        " && mkdir -p docs/engines && cp results/cuts/table.csv docs/engines/cuts.csv"
        " && cp results/cuts/meta.json docs/engines/cuts_meta.json"
        " && python -m decks.cuts page --table docs/engines/cuts.csv --meta docs/engines/cuts_meta.json"
        " --page docs/speed.md --config {input.config}) > {log} 2>&1"


rule heldjam:
    """The held jam and the step past the config's bound: the committed `published` jam (docs/engines/heldjam_jam)
    held 30 s without a tap at each step of params.steps [t_coll] (postproc.frames.held), then the speed page's
    section on the step (postproc.pages.speed): `snakemake --cores 2 heldjam`.  Copies the holds into
    docs/engines/heldjam.json, from which the page's section is written again without the engine."""
    input:
        jam="docs/engines/heldjam_jam/jam.dump",
        params="docs/engines/heldjam_jam/params.json",
        config="config.yaml",
        code=sorted({*code_of("postproc.frames.held"), *code_of("postproc.pages.speed")}),
        templates=sorted(str(p) for p in Path("templates").glob("*.j2")),  # the held deck and the macros it takes
    output:
        "results/heldjam/heldjam.json",
    params:
        steps="0.02 0.14 0.2 0.25",
    log:
        "logs/heldjam/heldjam.log",
    benchmark:
        "benchmarks/heldjam/heldjam.tsv"
    conda:
        "../envs/silo.yaml"
    shell:
        "(python -m postproc.frames.held --dump {input.jam} --params {input.params} --config {input.config}"
        " --preset published --dt-over-tcoll {params.steps} --json > {output}"
        " && mkdir -p docs/engines && cp {output} docs/engines/heldjam.json"
        " && python -m postproc.pages.speed --held docs/engines/heldjam.json --config {input.config}"
        " --page docs/speed.md) > {log} 2>&1"
