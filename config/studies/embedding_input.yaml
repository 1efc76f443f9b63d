# What UDM's classifiers read, crossed: standardized or raw Z, [mu, sigma] or mu,
# the L2 penalty C and the latent size, every combination, on the embedded
# dataset at 10% and 100% training data, English, classical (kernel) and CNN
# features, PV-DM negatives. Each cell is UDM against category-free LR at the
# dataset's own settings, on the same test images. Merged over the default
# config (every job it shares with the default experiments runs once):
#
#   snakemake --cores 2 --configfile config/studies/embedding_input.yaml
#
# With the one-factor study as well (CI runs both; shared variants run once):
#
#   snakemake --cores 2 --configfile config/studies/sensitivity.yaml config/studies/embedding_input.yaml \
#     --config 'run_studies=[sensitivity,embedding_input]'
#
# Outputs: results/synthetic/tables/embedding_input.{csv,md},
# results/synthetic/figures/embedding_input_heatmap.{png,pdf}, and the
# mechanism table results/synthetic/tables/embedding_input_scale.{csv,md}
# (per-column spread of mu and sigma, and the classifiers' weight on sigma).

studies:
  embedding_input:
    design: crossed
    dataset: synthetic
    language: en
    features: [kernel, cnn]
    negatives: pvdm
    fractions: [0.1, 1.0]
    latent_dim: 50
    factors:
      - {key: classifier.standardize_embedding, values: [false, true]}
      - {key: classifier.embedding, values: [mu_sigma, mu]}
      - {key: classifier.C, values: [0.01, 0.1, 1.0, 10.0, 100000.0]}
      - {key: latent_dim, values: [12, 50, 100]}

run_studies: [embedding_input]
