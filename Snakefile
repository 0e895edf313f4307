# silo-jamming: render decks -> run LIGGGHTS -> avalanches -> fits -> figures -> report, and the same
# analysis of the committed ledger data/.  `snakemake --cores 2` runs the preset named in config.yaml;
# `--config preset=paper` another, `--config engine=lammps` the same preset in LAMMPS (results/<preset>@lammps/).
# Every results/<preset>/... target is made with that preset's own parameters (rules/common.smk), whatever
# the default preset is.
import sys

from snakemake.utils import min_version, validate

from settings.config import coerce_config, shadowed

min_version("9.0")


configfile: "config.yaml"


# nested --config values arrive as strings: make them the schema's types (or name the key)
_coerced = coerce_config(config)
config.clear()
config.update(_coerced)
validate(config, schema="schemas/config.schema.yaml")


wildcard_constraints:
    preset=r"[A-Za-z0-9_.-]+(@lammps|@liggghts)?",
    prefix=r"(ledger/)?[A-Za-z0-9_.-]+(@lammps|@liggghts)?",
    R=r"\d+\.\d{2}",
    seed=r"\d+",
    seg=r"\d{3}",
    dataset=r"[A-Za-z0-9_.-]+",
    base=r"[A-Za-z0-9_.-]+",
    knob=r"[a-z_]+\.[a-z_0-9]+",


include: "rules/common.smk"


PRESET = default_target(config["preset"])
for _note in shadowed(config, PRESET.partition("@")[0]):
    print(_note, file=sys.stderr)
check_physics(PRESET)  # every physical check of the default sweep before anything runs, `-n` included


rule all:
    default_target: True
    input:
        sweep_outputs(PRESET),


include: "rules/sweep.smk"
include: "rules/analysis.smk"
include: "rules/ledger.smk"
include: "rules/variants.smk"
include: "rules/checks.smk"
