# The original research code's settings (docs/fidelity.md): its LR used
# C = 1e5 (almost no penalty), the visual features as extracted (not
# standardized), and tiled the minority class (repeated n_major // n_minor
# times) instead of class weights. One row sets all three at once, one row
# each alone (the other two at the config's own), and one row is the
# pipeline's own settings (the default experiments' jobs), on the embedded
# dataset: English at 10% and 100% training data with classical (kernel) and
# CNN features, and Spanish at 10% with kernel features (the multilingual
# experiment's slice, where the paper's own LR scores 0.05). UDM-50 against
# category-free LR, both trained with the row's settings (UDM reads the raw
# [mu, sigma] in every row: the paper's and the default). A finding, not a
# default. Merged over the default config (shared jobs run once):
#
#   snakemake --cores 2 --configfile config/studies/research_code.yaml
#
# Outputs: results/synthetic/tables/research_code{,_es}.{csv,md} and
# results/synthetic/figures/research_code{,_es}_forest.{png,pdf}.

studies:
  research_code:
    dataset: synthetic
    language: en
    features: [kernel, cnn]
    negatives: pvdm
    fractions: [0.1, 1.0]
    latent_dim: 50
    factors: &research_code
      # the pipeline's own settings (the default row), the research code's all at once, and each alone
      - name: this pipeline
        set: {classifier.C: 1.0, classifier.standardize_features: true, classifier.class_weight: balanced}
      - name: research code
        set: {classifier.C: 100000.0, classifier.standardize_features: false, classifier.class_weight: tile}
      - {key: classifier.C, values: [100000.0]}
      - {key: classifier.standardize_features, values: [false]}
      - {key: classifier.class_weight, values: [tile]}
  research_code_es:
    dataset: synthetic
    language: es
    features: [kernel]
    negatives: pvdm
    fractions: [0.1]
    latent_dim: 50
    factors: *research_code

run_studies: [research_code, research_code_es]
