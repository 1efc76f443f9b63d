# The small workflow config that the tests run (catalog convention: .test/).
# Merged over config/config.yaml; a user can run it too (about a minute):
#   snakemake --cores 2 --configfile .test/config/config.yaml
seed: 3
datasets:
  tiny:
    source: synthetic
    languages:
    - en
    synthetic:
      preset: default
      classes:
      - cube
      - cylinder
      - banana
      - lemon
      - tomato
      - plum
      n_instances: 24
      views:
        min: 2
        mean: 3
        max: 4
      image_size: 64
      descriptions_per_instance:
        en:
        - 20
        - 25
        - 30
vae:
  epochs: 20
negatives:
  pvdm:
    epochs: 10
experiments:
  tiny_table:
    dataset: tiny
    languages:
    - en
    features:
    - kernel
    negatives:
    - pvdm
    fractions:
    - 1.0
    latent_dims:
    - 4
    - 8
    methods:
    - predefined
    - lr
    - udm
    figures:
    - f1_by_category
    - vae_loss
    - probability_matrix
  tiny_low:
    dataset: tiny
    languages:
    - en
    features:
    - kernel
    negatives:
    - all
    - pvdm
    fractions:
    - 0.5
    - 1.0
    latent_dims:
    - 8
    methods:
    - lr
    - udm
    figures:
    - low_resource_curves
run_experiments:
- tiny_table
- tiny_low
# the paper's claims (results/claims.csv) read the tiny experiments
claims:
  table1: tiny_table
  low_resource: tiny_low
  multilingual: null
  larger: null
  cnn_minimum: null
