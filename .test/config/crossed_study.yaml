# A tiny crossed study on the tiny config (tests/test_studies.py):
#   snakemake --cores 2 --configfile .test/config/config.yaml .test/config/crossed_study.yaml
studies:
  tiny_crossed:
    design: crossed
    dataset: tiny
    language: en
    features: [kernel]
    negatives: pvdm
    fractions: [0.5, 1.0]
    latent_dim: 8
    factors:
      - {key: classifier.standardize_embedding, values: [false, true]}
      - {key: classifier.C, values: [0.1, 1.0]}
      - {key: latent_dim, values: [4, 8]}
run_studies: [tiny_crossed]
