# Run the sweep through SLURM:  snakemake --profile profiles/slurm
# Each Snakemake job (one LIGGGHTS segment, one analysis step) becomes one sbatch job.
# Edit slurm_partition (and slurm_account, or keep slurm-no-account) for your cluster;
# runtime is in minutes, mem_mb in MB. One segment of the paper preset (50 avalanches)
# takes about half an hour at R = 3.6, longer at large R: size `runtime` of `simulate`
# to your segments, a job that hits its limit is simply redone from its segment's start.
executor: slurm
jobs: 50
latency-wait: 30
rerun-incomplete: true
nolock: true
slurm-no-account: true
# Clusters without accounting (no sacct) need squeue for the job status.
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 2
default-resources:
  slurm_partition: silo
  runtime: 30
  mem_mb: 1000
# simulate asks for runtime 1440 and mem_mb 2000 in the Snakefile (one place); override here per cluster:
# set-resources:
#   simulate:
#     runtime: 2880
