# Example: ten times the data. The larger synthetic preset (config/config.yaml's
# synthetic_large, 51 classes, 5 views an object) at 3,000 objects and 15,000
# images, with its experiment (`larger`: English, cnn features, PV-DM negatives,
# 10% of the labels, lr and UDM-50).
#
# Run (in the repository, so that it is merged over config/config.yaml):
#        snakemake --cores 2 --configfile config/examples/scale.yaml
# or on a cluster (docs/cluster.md, "The full-size case"):
#        snakemake --workflow-profile profiles/slurm \
#            --configfile config/examples/scale.yaml config/examples/cluster.yaml
#
# The image stages' time and memory against the 300-object preset are in
# docs/performance.md ("Ten times the data"; perf/scaling.py draws the figure).
# It is not part of CI, which keeps its time.

datasets:
  synthetic_large:
    synthetic:
      n_instances: 3000

# 15 feature shards of 1,000 images per feature set (a whole number of CNN
# batches), each a job a cluster runs beside the others
scale_out:
  shard_images: 1000

run_experiments: [larger]
