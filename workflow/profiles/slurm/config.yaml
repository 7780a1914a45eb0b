# Snakemake profile for a Slurm cluster (snakemake-executor-plugin-slurm):
#   snakemake --profile workflow/profiles/slurm --configfile workflow/config/paper.yaml
# Each DEM run is one Slurm job of `ranks` MPI tasks (config: ranks, mpi: srun);
# the light rules (statistics, aggregate, fits, report) run where snakemake runs.
# Account and partition come from the command line, e.g.
#   --default-resources slurm_account=ACCOUNT slurm_partition=PARTITION
# (that replaces the defaults below, so give runtime and mem_mb_per_cpu there too if
# they matter), or from a profile of your own that starts from this one.
executor: slurm
jobs: 100                     # jobs queued at once
latency-wait: 60
retries: 1
rerun-incomplete: true        # a job killed by the scheduler resumes from its restart file
default-resources:
  mem_mb_per_cpu: 1000
  runtime: 30
set-resources:
  dem:
    mem_mb_per_cpu: 1000
    cpus_per_task: 1          # one core per MPI rank (threads: ranks is for --cores)
