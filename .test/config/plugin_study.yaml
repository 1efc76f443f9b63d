# A tiny study of a plug-in's own parameter (tests/test_plugin_study.py): the
# example plug-in's temperature (examples/plugins/nearest_centroid.py), and the
# label rule, each row the plug-in against category-free LR on the same test
# images. Merged over the tiny config and the plug-in's:
#   snakemake --cores 2 --configfile .test/config/config.yaml .test/config/plugin.yaml \
#     .test/config/plugin_study.yaml
# Run from the repository root (the plug-in is imported from the working directory).
studies:
  tiny_centroid:
    method: centroid
    dataset: tiny
    language: en
    features: [kernel]
    negatives: pvdm
    fractions: [0.5, 1.0]
    latent_dim: 8  # unused: the plug-in reads the features
    factors:
      # 0.1 is methods.centroid.params.temperature (.test/config/plugin.yaml): the default row
      - {key: methods.centroid.params.temperature, values: [0.02, 0.1, 1.0]}
      - {key: labels.min_mentions, values: [1, 2]}
run_studies: [tiny_centroid]
