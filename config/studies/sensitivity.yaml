# When does UDM beat category-free LR? One factor at a time around the default
# settings of config/config.yaml, on the embedded dataset, at 10% and 100%
# training data, English, classical (kernel) and CNN features, PV-DM negatives,
# UDM-50 against category-free LR. Merged over the default config, so the
# default experiments run too and every job they share is computed once:
#
#   snakemake --cores 2 --configfile config/studies/sensitivity.yaml
#
# Outputs: results/synthetic/tables/sensitivity.{csv,md} and
# results/synthetic/figures/sensitivity_forest.{png,pdf}. To run the study on
# your own dataset, add a config of your own after this one that sets
# studies.sensitivity.dataset (and features, e.g. [external]); see config/README.md.

studies:
  sensitivity:
    dataset: synthetic
    language: en
    features: [kernel, cnn]
    negatives: pvdm
    fractions: [0.1, 1.0]
    latent_dim: 50
    # the predefined-category baseline two ways (kernel features have colour,
    # shape and object groups): category-matched, and a colour, a shape and an
    # object classifier for every concept (best and mean of the three); plus the
    # colour group cut to its first 3 values, the plain mean RGB
    predefined: {features: kernel, mean_rgb_group: "color[0:3]"}
    factors:
      # LR regularization, both methods (the original research code used 1e5)
      - {key: classifier.C, values: [0.01, 0.1, 1.0, 10.0, 100000.0]}
      # the VAE: hidden units (the paper's sweep), latent size, training epochs,
      # and the images it is pretrained on
      - {key: vae.hidden_units, values: [100, 200, 300, 400, 500, 600]}
      - {key: latent_dim, values: [12, 50, 100]}
      - {key: vae.epochs, values: [25, 50, 100, 200]}
      - {key: vae.pretrain_on, values: [all_training, labelled]}
      # the embedding UDM's classifiers read: [mu, sigma] (the paper) or mu; standardized or raw
      - {key: classifier.embedding, values: [mu_sigma, mu]}
      - {key: classifier.standardize_embedding, values: [true, false]}
      # class weighting, both methods
      - {key: classifier.class_weight, values: [balanced, null]}
      # the label rule: descriptions that must use a word (1 is the paper's literal rule)
      - {key: labels.min_mentions, values: [1, 2, 3]}

run_studies: [sensitivity]
