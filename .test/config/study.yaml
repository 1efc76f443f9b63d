# A tiny one-factor-at-a-time study on the tiny config (tests/test_studies.py):
#   snakemake --cores 2 --configfile .test/config/config.yaml .test/config/study.yaml
studies:
  tiny_study:
    dataset: tiny
    language: en
    features: [kernel]
    negatives: pvdm
    fractions: [0.5, 1.0]
    latent_dim: 8
    predefined: {features: kernel, mean_rgb_group: "color[0:3]"}
    factors:
      - {key: classifier.C, values: [0.1, 1.0]}
      - {key: vae.hidden_units, values: [32, 500]}
      - {key: latent_dim, values: [4, 8]}
      - {key: classifier.embedding, values: [mu_sigma, mu]}
      - {key: vae.pretrain_on, values: [all_training, labelled]}
      - {key: labels.min_mentions, values: [1, 2]}
run_studies: [tiny_study]
