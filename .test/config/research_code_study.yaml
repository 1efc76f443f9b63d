# The research-code study's shape on the tiny config (tests/test_studies.py):
# a set of settings changed together, and each alone.
#   snakemake --cores 2 --configfile .test/config/config.yaml .test/config/research_code_study.yaml
studies:
  tiny_research_code:
    dataset: tiny
    language: en
    features: [kernel]
    negatives: pvdm
    fractions: [0.5]
    latent_dim: 8
    factors:
      - name: research code
        set: {classifier.C: 100000.0, classifier.standardize_features: false, classifier.class_weight: tile}
      - {key: classifier.C, values: [1.0, 100000.0]}
      - {key: classifier.standardize_features, values: [false]}
      - {key: classifier.class_weight, values: [tile]}
run_studies: [tiny_research_code]
