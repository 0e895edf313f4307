# Used by Snakemake automatically (workflow profile).
# A job killed in the middle leaves its output incomplete; rerunning it from its start is
# always right here (segments restart from the previous segment's restart file).
rerun-incomplete: true
# Snakemake's directory lock survives a kill -9 and would make the rerun fail until
# `snakemake --unlock`. The outputs guard themselves instead: every file is written to a
# temporary name and renamed, and a LIGGGHTS segment holds an flock on RUN_DIR.lock,
# which the kernel releases when its process dies.
nolock: true
