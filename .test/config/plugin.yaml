# A method of your own in the tiny workflow (docs/methods.md): the example
# plug-in examples/plugins/nearest_centroid.py (cosine nearest centroid) beside
# the paper's methods and the built-in svm and mlp, merged over the tiny config:
#   snakemake --cores 2 --configfile .test/config/config.yaml .test/config/plugin.yaml
# Run from the repository root (the plug-in is imported as
# examples.plugins.nearest_centroid from the working directory).
methods:
  centroid:
    module: examples.plugins.nearest_centroid
    params: {temperature: 0.1}
experiments:
  tiny_table:
    methods: [predefined, lr, udm, svm, mlp, centroid]
run_experiments: [tiny_table]
models:
  methods: [lr, udm, centroid]
