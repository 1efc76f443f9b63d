# The default experiment set, on the embedded synthetic RGB-D dataset.
# Every key is explained in config/README.md and checked against
# workflow/schemas/config.schema.yaml before any job runs.

seed: 20240521

datasets:
  synthetic:
    source: synthetic
    languages: [en, es, hi]
    synthetic:
      preset: default
  synthetic_large:
    source: synthetic
    languages: [en]
    synthetic:
      preset: large

cv:
  n_folds: 4

tokenize:
  stem: false
  extra_keep_words: []

labels:
  min_mentions: 1  # the paper's rule: "in any of that object's descriptions"
  min_positive_instances: 3

negatives:
  keep_fraction: 0.5
  pvdm:
    vector_size: 50
    window: 5
    epochs: 40
    min_count: 1

features:
  kernel:
    work_size: 128
  cnn:
    batch_size: 4  # measured faster per image than 32 on this 2-core CPU

vae:
  hidden_units: 500
  epochs: 50          # held-out loss is flat by epoch 40-60 (perf/vae_stacking.py --convergence)
  batch_size: 64
  learning_rate: 0.001
  weight_decay: 0.0

classifier:
  solver: batched
  C: 1.0
  class_weight: balanced
  max_iter: null  # each solver's own limit: 100 Newton steps (batched), 1000 lbfgs iterations (sklearn)
  category_groups:
    colour: color
    shape: shape
    object: object

evaluation:
  n_trials: 10
  positives: [3, 4]
  negatives: [4, 6]
  threshold: 0.5

experiments:
  table1:
    dataset: synthetic
    languages: [en]
    features: [kernel]
    negatives: [pvdm]
    fractions: [1.0]
    latent_dims: [12, 50, 100]
    # svm and mlp: methods beyond the paper (udm.models.methods.svm / mlp; config key `methods`)
    methods: [predefined, lr, udm, svm, mlp]
    figures: [f1_vs_labelled_examples, f1_by_category, probability_matrix, vae_loss]
  low_resource:
    dataset: synthetic
    languages: [en]
    features: [kernel, cnn, kernel+cnn]
    negatives: [all, pvdm]
    fractions: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 1.0]
    latent_dims: [50]
    # svm and mlp add about 5 minutes of one core over its 192 fold jobs (docs/methods.md)
    methods: [lr, udm, svm, mlp]
    figures: [low_resource_curves, f1_vs_annotation_frequency]
  multilingual:
    dataset: synthetic
    languages: [es, hi]
    features: [kernel]
    negatives: [pvdm]
    fractions: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]
    latent_dims: [50]
    methods: [lr, udm]
    figures: [low_resource_curves]
  larger:
    dataset: synthetic_large
    languages: [en]
    features: [cnn]
    negatives: [pvdm]
    fractions: [0.1]
    latent_dims: [50]
    methods: [lr, udm]
    figures: [f1_vs_labelled_examples, f1_by_category, probability_matrix, vae_loss]

# the deployed (final) models' own label rule; the experiments above keep the
# paper's (labels.min_mentions). A word is positive for an object when at least
# min_share of its descriptions use it: the words people would say of it; an
# object fewer of whose descriptions use it is a negative candidate
# (below_share: negative), so "cube" learns from the cuboids a few call a cube
# (docs/predict.md, measured on new objects' own descriptions)
models:
  labels:
    min_share: 0.1
    below_share: negative

run_experiments: [table1, low_resource, multilingual, larger]

# how the stages split into jobs, the same results whichever way (docs/cluster.md):
# fold_jobs: a VAE and a classifier job per (feature set, fold), for a cluster
# (config/examples/cluster.yaml); on a workstation one job per feature set
# trains every fold, and no job start-up is paid per fold.
# shard_images: images per feature-extraction job, merged into one table per
# feature set (the same bytes whatever the size): one shard for the default
# datasets' 1,500 images at most; smaller on a cluster
scale_out:
  fold_jobs: false
  shard_images: 2000

# every job's numeric libraries on their AVX2 code path, so another x86-64 CPU
# (with AVX2 and FMA; with or without AVX-512) computes the same bits: false lets
# each library pick the fastest path of its CPU (docs/reproducibility.md)
numerics:
  portable: true
