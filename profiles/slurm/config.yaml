# Run the workflow on a SLURM cluster (docs/cluster.md says more):
#   python -m pip install -r requirements-test.txt   # snakemake-executor-plugin-slurm 2.8.0
#   snakemake --executor slurm --workflow-profile profiles/slurm
# Tested in CI on a one-node SLURM 22.05 cluster (tests/test_slurm.py, .ci/slurm.sh).
executor: slurm
jobs: 50
latency-wait: 60
rerun-incomplete: true
# code changes rerun jobs through their params' code digests (workflow/rules/
# common.smk, code_digest), by content; Snakemake's own code trigger would
# rerun every script rule after a touch or a fresh clone (script mtimes)
rerun-triggers: [mtime, params, input, software-env]
show-failed-logs: true
printshellcmds: true

# Job status through squeue: it asks slurmctld, so it works on clusters with
# and without an accounting database (slurmdbd). The plugin's default, sacct,
# needs accounting: without it every status query fails and the run waits.
# squeue sees a finished job for MinJobAge seconds (SLURM's default 300); if your
# cluster's MinJobAge is below 3 x the status interval (3 x 40 s), the plugin
# switches to sacct by itself. With accounting you may also set sacct here.
slurm-status-command: squeue

# A failed job is resubmitted twice; mem_mb and runtime below are multiplied by
# the attempt (1, 2, 3), so a job killed for memory or time gets twice, then
# three times as much.
retries: 2

# Fallbacks for rules not listed under set-resources. Set your account and
# partition here (or leave them out: the plugin then uses your default account
# and the cluster's default partition).
default-resources:
  mem_mb: "1000 * attempt"
  runtime: "15 * attempt"
  # slurm_account: my_account
  # slurm_partition: cpu

# On a cluster every job has its own CPUs, so the heavy rules' in-job
# parallelism shortens them without costing other jobs a core (the rules say 1
# for a 2-core workstation): 2 worker processes or solver threads, same results.
set-threads:
  select_negatives: 2
  pretrain_vae: 2
  train_classifiers: 2

# Per rule, from measured peaks (docs/cluster.md, "Memory and runtime"):
# mem_mb = 1.25 x the job's peak memory over the default run and the 16x data,
# + 450 MB for the two Snakemake processes that every SLURM job runs beside the
# rule's script, rounded up to 100 MB; runtime (minutes) = 4 x the longest
# measured job, rounded up to 5, at least 10. Both grow with the attempt.
# The light rules (tables, figures, study tables and plots, contact sheet,
# prediction figures, report, the feature shards' merge, named targets) are localrules (workflow/rules/cluster.smk): they never reach
# the queue.
set-resources:
  compile_solver:
    mem_mb: "900 * attempt"
    runtime: "10 * attempt"
  # the platform record (a job, so it records a compute node): 300 MB peak
  # measured, plus a probe process of the same size, plus the 450 MB
  record_platform:
    mem_mb: "1200 * attempt"
    runtime: "10 * attempt"
  prepare_dataset:
    mem_mb: "800 * attempt"
    runtime: "15 * attempt"
  tokenize_descriptions:
    mem_mb: "800 * attempt"
    runtime: "10 * attempt"
  # select_negatives and pretrain_vae run 2 worker processes (threads: 2,
  # --cpus-per-task 2), each with its own copy of the libraries
  select_negatives:
    mem_mb: "2000 * attempt"
    runtime: "15 * attempt"
  # PV-DM on every instance's descriptions, one language a job: measured 223 MB
  # peak, 14 s; select_negatives' resources kept, well above both
  select_final_negatives:
    mem_mb: "2000 * attempt"
    runtime: "15 * attempt"
  # PV-DM per fold under the final models' label rule, one language a job
  # (measured on the default run only: docs/cluster.md)
  select_calibration_negatives:
    mem_mb: "800 * attempt"
    runtime: "10 * attempt"
  # pretrain_vae and train_classifiers: a job per (dataset, feature set), or per
  # fold with scale_out.fold_jobs (config/examples/cluster.yaml). The
  # one-job-per-feature-set peaks and runtimes (all folds; the 16x data's),
  # which bound a fold job's too (docs/cluster.md). The fold jobs' joins
  # (merge_*_folds) are localrules.
  # one shard (scale_out.shard_images images): the cnn shard's peak over the
  # default run and 10x the larger preset, the longest shard of that run (a
  # 1,000-image cnn shard on a loaded machine); a larger shard needs more time
  extract_features:
    mem_mb: "1200 * attempt"
    runtime: "20 * attempt"
  # the new images' shards (predict): the same extractors on shards of the same
  # size, extract_features' resources (not measured apart)
  extract_new_features:
    mem_mb: "1200 * attempt"
    runtime: "20 * attempt"
  pretrain_vae:
    mem_mb: "2300 * attempt"
    runtime: "35 * attempt"
  train_classifiers:
    mem_mb: "3300 * attempt"
    runtime: "30 * attempt"
  evaluate_predictions:
    mem_mb: "2800 * attempt"
    runtime: "10 * attempt"
  # the final models' setting per fold, for their calibration (measured on the
  # default run only: docs/cluster.md)
  cross_validate_final_models:
    mem_mb: "1100 * attempt"
    runtime: "10 * attempt"
  # the default run's kernel models: 662 MB peak, 14 s (perf/predict_ranking.py's run)
  calibrate_final_models:
    mem_mb: "1300 * attempt"
    runtime: "10 * attempt"

# Tokenizing a language takes seconds and only select_negatives reads it: each
# language's tokenize_descriptions and select_negatives run as one SLURM job
# (one queue wait instead of two). The group job asks for the larger mem_mb of
# the two and the sum of their runtimes.
groups:
  tokenize_descriptions: text
  select_negatives: text
