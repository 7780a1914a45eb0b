# Snakemake profile for a Slurm cluster (snakemake-executor-plugin-slurm):
#   snakemake --profile workflow/profiles/slurm --configfile workflow/config/paper.yaml
# Each DEM run is one Slurm job of `ranks` MPI tasks (config: ranks, mpi: srun);
# the light rules run in the same way as one-task jobs.  Set the account and the
# partition of your cluster below.
executor: slurm
jobs: 100                     # jobs queued at once
latency-wait: 60
retries: 1
rerun-incomplete: true        # a job killed by the scheduler resumes from its restart file
default-resources:
  slurm_account: "CHANGE-ME"
  slurm_partition: "CHANGE-ME"
  mem_mb_per_cpu: 1000
  runtime: 30
set-resources:
  dem:
    mem_mb_per_cpu: 1000
