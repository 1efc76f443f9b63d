# On a cluster: the VAE and classifier stages as a job per (feature set, fold),
# which the cluster runs side by side, instead of one job per feature set that
# trains every fold (the default: on a workstation every job start costs
# seconds). The results are the same to the bit. Give it after the other config
# files, e.g.
#   snakemake --executor slurm --workflow-profile profiles/slurm \
#       --configfile config/config.yaml config/examples/cluster.yaml
scale_out:
  fold_jobs: true
