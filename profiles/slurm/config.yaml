# Run the same workflow on a SLURM cluster:
#   python -m pip install snakemake-executor-plugin-slurm
#   snakemake --executor slurm --workflow-profile profiles/slurm
# Each rule declares its threads, mem_mb and runtime (minutes); these are the
# fallbacks and the cluster-wide settings. Set your account/partition below or
# with --default-resources slurm_account=... slurm_partition=...
executor: slurm
jobs: 50
latency-wait: 60
retries: 1
rerun-incomplete: true
show-failed-logs: true
default-resources:
  mem_mb: 2000
  runtime: 30
  # slurm_account: my_account
  # slurm_partition: cpu
