# Plug-ins in the tiny workflow's figures (docs/methods.md): the example
# nearest-centroid on the features (centroid) and on the VAE embedding
# (centroid_z, examples/plugins/nearest_centroid_embedding.py: one entry per
# latent size, as UDM), beside the paper's methods, merged over the tiny config:
#   snakemake --cores 2 --configfile .test/config/config.yaml .test/config/plugin_embedding.yaml
# Run from the repository root (the plug-ins import from the working directory).
methods:
  centroid:
    module: examples.plugins.nearest_centroid
    params: {temperature: 0.1}
  centroid_z:
    module: examples.plugins.nearest_centroid_embedding
    params: {temperature: 0.1}
experiments:
  tiny_table:
    methods: [predefined, lr, udm, centroid, centroid_z]
    figures: [f1_by_category, f1_vs_labelled_examples]
  tiny_low:
    methods: [lr, udm, centroid, centroid_z]
    figures: [low_resource_curves, f1_vs_annotation_frequency]
run_experiments: [tiny_table, tiny_low]
