$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  Configuration of the UDM grounded-language pipeline. Every key is explained in
  config/README.md. Unknown keys are errors (additionalProperties: false).
type: object
additionalProperties: false
required: [seed, datasets, experiments, run_experiments]

$defs:
  language:
    type: string
    pattern: "^[a-z]{2,3}$"
  fraction:
    type: number
    exclusiveMinimum: 0
    maximum: 1
  base_feature_set:
    description: a feature extractor's output; feature sets join them with "+"
    type: string
    enum: [kernel, cnn, external]
  method:
    description: >
      a word-classifier method: predefined, lr, udm (the paper's), svm, mlp, or one
      declared under 'methods' (docs/methods.md)
    type: string
    pattern: "^[a-z][a-z0-9_]*$"
  plugin_method:
    description: a method of your own, by import path (docs/methods.md)
    type: object
    additionalProperties: false
    required: [module]
    properties:
      module:
        description: >
          import path of the module (a module under the working directory, e.g.
          my_methods.centroid for my_methods/centroid.py, or an installed package's)
        type: string
        pattern: "^[A-Za-z_][A-Za-z0-9_]*(\\.[A-Za-z_][A-Za-z0-9_]*)*$"
      params:
        description: keyword arguments of the module's fit (or fit_many)
        type: object
        default: {}
      save_fold_models: &save_fold_models
        description: >
          keep the cross-validation's models in results/<d>/classifiers/ (final models are always kept);
          null - the module's SAVE_FOLD_MODELS, else true
        type: [boolean, "null"]
        default: null
  probability:
    type: number
    minimum: 0
    maximum: 1
  file_description_source:
    type: object
    additionalProperties: false
    required: [path]
    properties:
      path: {type: string}
      format: {type: string, enum: [gls, table], default: gls}
      id_column: {type: string}
      text_column: {type: string}
      delimiter: {type: string}
      encoding: {type: string, enum: [utf-8], default: utf-8}
  dataset:
    type: object
    additionalProperties: false
    required: [source, languages]
    properties:
      source: {type: string, enum: [synthetic, files]}
      languages:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/language"}
      synthetic:
        description: generator parameters (synthetic source only); see config/README.md
        type: object
      instance_regex:
        description: image id -> instance id, for image files without an {instance} field
        type: string
      class_regex:
        description: instance id -> class, for bare instance ids
        type: string
      descriptions:
        type: object
        additionalProperties: {$ref: "#/$defs/file_description_source"}
      images:
        type: object
        additionalProperties: false
        required: [root, rgb_pattern]
        properties:
          root: {type: string}
          rgb_pattern: {type: string}
          depth_pattern: {type: string}
          verify: {type: string, enum: [decode, exists], default: decode}
          allow_blank_depth: {type: boolean, default: false}
      features:
        type: object
        additionalProperties: false
        required: [path, id_column, groups]
        properties:
          path: {type: string}
          format: {type: string, enum: [csv, parquet]}
          id_column: {type: string}
          instance_regex: {type: string}
          groups:
            type: object
            minProperties: 1
            additionalProperties: {type: string}
      categories:
        type: object
        additionalProperties:
          type: object
          additionalProperties: false
          required: [path, format]
          properties:
            path: {type: string}
            format: {type: string, enum: [table, annotation]}
            delimiter: {type: string}
            token_column: {type: string}
            category_column: {type: string}
  experiment:
    type: object
    additionalProperties: false
    required: [dataset, languages, features, negatives, fractions, methods]
    properties:
      dataset: {type: string}
      languages:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/language"}
      features:
        type: array
        minItems: 1
        uniqueItems: true
        items:
          type: string
          description: base feature sets ($defs/base_feature_set) joined by "+"
          pattern: "^[a-z]+(\\+[a-z]+)*$"
      negatives:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: string, enum: [all, pvdm]}
      fractions:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/fraction"}
      latent_dims:
        type: array
        uniqueItems: true
        default: [50]
        items: {type: integer, minimum: 1, maximum: 4096}
      methods:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/method"}
      figures:
        type: array
        default: []
        uniqueItems: true
        items:
          type: string
          enum:
            - f1_vs_labelled_examples
            - f1_by_category
            - probability_matrix
            - vae_loss
            - low_resource_curves
            - f1_vs_annotation_frequency

  study:
    type: object
    additionalProperties: false
    required: [dataset, language, features, negatives, fractions, latent_dim, factors]
    properties:
      dataset: {type: string}
      language: {$ref: "#/$defs/language"}
      features:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: string, pattern: "^[a-z]+(\\+[a-z]+)*$"}
      negatives: {type: string, enum: [all, pvdm]}
      fractions:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/fraction"}
      latent_dim: {type: integer, minimum: 1, maximum: 4096}
      method:
        description: >
          the method whose side the study varies, against category-free LR (udm, svm,
          mlp, predefined or one declared under 'methods'); its rows read that method's
          scores, an embedding method's at latent_dim
        allOf: [{$ref: "#/$defs/method"}]
        default: udm
      design:
        description: >
          one_at_a_time (each factor's values around the default settings) or crossed
          (every combination of the factors' values; UDM's side only, against LR at
          the dataset's settings)
        type: string
        enum: [one_at_a_time, crossed]
        default: one_at_a_time
      predefined:
        description: >
          the predefined-category baseline two ways on one feature set with colour,
          shape and object groups: category-matched, and every concept with a
          colour, a shape and an object classifier (best and mean of the three);
          and the colour group cut to plain mean RGB
        type: object
        additionalProperties: false
        required: [features, mean_rgb_group]
        properties:
          features: {type: string}
          mean_rgb_group:
            description: the colour group's mean-RGB columns, e.g. "color[0:3]" (kernel)
            type: string
            pattern: "^[A-Za-z0-9_]+\\[[0-9]*:[0-9]*\\]$"
      factors:
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          # {key, values}: one row per value; {set}: one row changing several settings at once
          oneOf:
            - required: [key, values]
            - required: [set]
          properties:
            key:
              description: >
                a setting, "<section>.<key>" of labels / negatives / vae / classifier, latent_dim,
                or "methods.<method>.params.<name>", a parameter of the study's method
              type: string
            values: {type: array, minItems: 1}
            set:
              description: >
                settings changed together in one row ("<section>.<key>": value, of labels /
                negatives / vae / classifier); one_at_a_time studies only
              type: object
              minProperties: 1
              propertyNames: {pattern: "^(labels|negatives|vae|classifier)\\.[A-Za-z0-9_.]+$"}
            name: {type: string, description: "the set's row name in the table (default - its keys)"}

properties:
  seed:
    type: integer
    minimum: 0
  datasets:
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z0-9_]+$"}
    additionalProperties: {$ref: "#/$defs/dataset"}
  cv:
    type: object
    additionalProperties: false
    default: {}
    properties:
      n_folds: {type: integer, minimum: 2, maximum: 20, default: 4}
  tokenize:
    type: object
    additionalProperties: false
    default: {}
    properties:
      stem: {type: boolean, default: false}
      extra_keep_words:
        type: array
        default: []
        items: {type: string}
  labels:
    type: object
    additionalProperties: false
    default: {}
    properties:
      min_mentions: {type: integer, minimum: 1, default: 1}
      min_positive_instances: {type: integer, minimum: 1, default: 3}
  negatives:
    type: object
    additionalProperties: false
    default: {}
    properties:
      keep_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.5}
      pvdm:
        type: object
        additionalProperties: false
        default: {}
        properties:
          vector_size: {type: integer, minimum: 2, maximum: 1000, default: 50}
          window: {type: integer, minimum: 1, maximum: 50, default: 5}
          epochs: {type: integer, minimum: 1, maximum: 1000, default: 40}
          min_count: {type: integer, minimum: 1, default: 1}
          negative: {type: integer, minimum: 0, default: 5}
          hs: {type: integer, enum: [0, 1], default: 0}
          sample: {type: number, minimum: 0, default: 0}
          alpha: {type: number, exclusiveMinimum: 0, default: 0.025}
          min_alpha: {type: number, exclusiveMinimum: 0, default: 0.0001}
  features:
    type: object
    additionalProperties: false
    default: {}
    properties:
      kernel:
        type: object
        additionalProperties: false
        default: {}
        properties:
          work_size: {type: integer, minimum: 32, maximum: 512, default: 128}
          focal_length_px: {type: number, exclusiveMinimum: 0, default: 570.0}
          depth_tolerance_mm: {type: number, minimum: 0, default: 30.0}
          depth_edge_mm: {type: number, exclusiveMinimum: 0, default: 15.0}
          min_object_fraction: {type: number, minimum: 0, maximum: 0.5, default: 0.01}
      cnn:
        type: object
        additionalProperties: false
        default: {}
        properties:
          batch_size: {type: integer, minimum: 1, maximum: 1024, default: 4}
  vae:
    type: object
    additionalProperties: false
    default: {}
    properties:
      hidden_units: {type: integer, minimum: 1, maximum: 10000, default: 500}
      epochs: {type: integer, minimum: 1, maximum: 100000, default: 50}
      batch_size: {type: integer, minimum: 1, maximum: 100000, default: 64}
      learning_rate: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.001}
      weight_decay: {type: number, minimum: 0, default: 0.0}
      pretrain_on:
        description: >
          all_training (the paper: every training-fold image, whatever the training
          fraction) or labelled (only the images of the labelled fraction)
        type: string
        enum: [all_training, labelled]
        default: all_training
      n_seeds: {type: integer, minimum: 1, maximum: 100, default: 3}
  classifier:
    type: object
    additionalProperties: false
    default: {}
    properties:
      solver: {type: string, enum: [batched, sklearn], default: batched}
      embedding:
        description: what of the VAE's encoding UDM's classifiers read (the paper - mu_sigma)
        type: string
        enum: [mu_sigma, mu]
        default: mu_sigma
      standardize_embedding:
        description: >
          rescale the embedding to unit variance with training-fold statistics before
          UDM's classifiers (false - the paper: [mu, sigma] as the encoder gives it)
        type: boolean
        default: false
      standardize_features:
        description: >
          standardize the visual features with training-fold statistics before the
          feature and group classifiers (LR, predefined, svm, mlp); false gives them the
          features as extracted (the original research code's LR). The VAE reads
          standardized features either way
        type: boolean
        default: true
      C: {type: number, exclusiveMinimum: 0, default: 1.0}
      class_weight:
        description: >
          balanced (weights n / (2 n_class)), tile (the minority class's rows repeated
          n_majority // n_minority times: the original research code) or null
        enum: [balanced, tile, null]
        default: balanced
      max_iter: {type: [integer, "null"], minimum: 1, maximum: 100000, default: null}
      category_groups:
        type: object
        additionalProperties: false
        default: {colour: color, shape: shape, object: object}
        properties:
          colour: {type: string}
          shape: {type: string}
          object: {type: string}
  methods:
    description: >
      word-classifier methods beyond the paper's three (docs/methods.md): the built-in
      svm and mlp (their parameters), and your own by import path; an experiment's
      methods list names them
    type: object
    default: {}
    propertyNames:
      pattern: "^[a-z][a-z0-9_]*$"
      not: {enum: [predefined, lr, udm]}
    properties:
      svm:
        description: linear SVM (squared hinge) with Platt-calibrated probabilities, on the features
        type: object
        additionalProperties: false
        default: {}
        properties:
          params:
            type: object
            additionalProperties: false
            default: {}
            properties:
              C: {type: number, exclusiveMinimum: 0, default: 1.0}
              class_weight: {enum: [balanced, null], default: balanced}
              calibration_folds: {type: integer, minimum: 2, maximum: 10, default: 3}
          save_fold_models: *save_fold_models
      mlp:
        description: a one-hidden-layer perceptron (L-BFGS), on the features
        type: object
        additionalProperties: false
        default: {}
        properties:
          params:
            type: object
            additionalProperties: false
            default: {}
            properties:
              hidden_units: {type: integer, minimum: 1, maximum: 4096, default: 32}
              alpha: {type: number, minimum: 0, default: 0.01}
              class_weight: {enum: [balanced, null], default: balanced}
              max_iter: {type: integer, minimum: 1, maximum: 100000, default: 200}
          save_fold_models: *save_fold_models
    additionalProperties: {$ref: "#/$defs/plugin_method"}
  evaluation:
    type: object
    additionalProperties: false
    default: {}
    properties:
      n_trials: {type: integer, minimum: 1, maximum: 1000, default: 10}
      positives:
        type: array
        minItems: 2
        maxItems: 2
        items: {type: integer, minimum: 1}
        default: [3, 4]
      negatives:
        type: array
        minItems: 2
        maxItems: 2
        items: {type: integer, minimum: 1}
        default: [4, 6]
      threshold: {$ref: "#/$defs/probability", default: 0.5}
  experiments:
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z0-9_]+$"}
    additionalProperties: {$ref: "#/$defs/experiment"}
  run_experiments:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: string}
  studies:
    description: one-factor-at-a-time studies (config/studies/); see config/README.md
    type: object
    default: {}
    propertyNames: {pattern: "^[A-Za-z0-9_]+$"}
    additionalProperties: {$ref: "#/$defs/study"}
  run_studies:
    type: array
    default: []
    uniqueItems: true
    items: {type: string}
  claims:
    description: the experiment (or study) of the run that each group of the paper's claims reads (results/claims.csv; null leaves a group out); see docs/claims.md
    type: object
    additionalProperties: false
    default: {}
    properties:
      table1: {type: [string, "null"], default: table1}
      low_resource: {type: [string, "null"], default: low_resource}
      multilingual: {type: [string, "null"], default: multilingual}
      larger: {type: [string, "null"], default: larger}
      cnn_minimum: {type: [string, "null"], default: larger}
      sensitivity: {type: [string, "null"], default: sensitivity}
  models:
    description: final word classifiers on all of a dataset's instances (the `models` target); see config/README.md
    type: object
    additionalProperties: false
    default: {}
    properties:
      datasets:
        description: datasets to train final models on (null - every dataset the experiments and studies use)
        type: [array, "null"]
        uniqueItems: true
        items: {type: string}
        default: null
      languages:
        description: languages (null - each dataset's own); a dataset keeps those of its languages listed
        type: [array, "null"]
        uniqueItems: true
        items: {$ref: "#/$defs/language"}
        default: null
      features:
        description: feature sets (null - those the dataset's experiments use)
        type: [array, "null"]
        uniqueItems: true
        items: {type: string, pattern: "^[a-z]+(\\+[a-z]+)*$"}
        default: null
      methods:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/method"}
        default: [udm, lr]
      latent_dim: {type: integer, minimum: 1, maximum: 4096, default: 50}
      negatives: {type: string, enum: [all, pvdm], default: pvdm}
      n_seeds:
        description: VAEs (one UDM classifier each) per feature set; a probability is the mean over them
        type: integer
        minimum: 1
        maximum: 100
        default: 1
      labels:
        description: >
          the final models' own label rule (the experiments keep `labels`): an object is positive for a word
          when at least min_share of its descriptions use it, a negative candidate when none does (and, with
          below_share negative, when fewer do)
        type: object
        additionalProperties: false
        default: {}
        properties:
          min_share:
            description: share of an object's descriptions that must use a word (null - the experiments' rule)
            type: [number, "null"]
            exclusiveMinimum: 0
            maximum: 1
            default: 0.1
          below_share:
            description: >
              an object some but fewer than min_share of whose descriptions use a word - excluded from the
              word's training, or a negative candidate
            type: string
            enum: [excluded, negative]
            default: negative
      calibration:
        description: >
          how each final classifier's probabilities are calibrated, on the out-of-fold probabilities of a
          cross-validation of the final models' own setting and label rule (config/README.md)
        type: object
        additionalProperties: false
        default: {}
        properties:
          method: {type: string, enum: [platt, isotonic], default: platt}
          min_positives:
            description: fewer positive out-of-fold images than this - the map pooled over the method's concepts
            type: integer
            minimum: 1
            default: 5
          min_negatives:
            description: fewer negative out-of-fold images than this - the map pooled over the method's concepts
            type: integer
            minimum: 1
            default: 5
  predict:
    description: >
      new images or a feature table to apply a dataset's final models to (the `predict` target);
      empty (no name) when there is nothing to predict
    type: object
    default: {}
    additionalProperties: false
    dependentRequired:
      name: [dataset]
      dataset: [name]
      images: [name]
      features: [name]
    properties:
      name: {type: string, pattern: "^[A-Za-z0-9_]+$"}
      dataset: {type: string}
      images:
        description: the image layout keys of datasets.<name>.images
        type: object
        additionalProperties: false
        required: [root, rgb_pattern]
        properties:
          root: {type: string}
          rgb_pattern: {type: string}
          depth_pattern: {type: string}
          verify: {type: string, enum: [decode, exists], default: decode}
          allow_blank_depth: {type: boolean, default: false}
      instance_regex:
        description: image id -> instance id, for images without an {instance} field (default - the image id)
        type: string
      features:
        description: a feature table (one row per image) instead of images
        type: object
        additionalProperties: false
        required: [path, id_column]
        properties:
          path: {type: string}
          format: {type: string, enum: [csv, parquet]}
          id_column: {type: string}
      feature_set:
        description: >
          which final models (null - the first of preferred_features the dataset's final models have and the
          input can give, else the first of the dataset's model feature sets the input can give)
        type: [string, "null"]
        default: null
      preferred_features:
        description: the feature sets feature_set null picks from, best first
        type: array
        items: {type: string, pattern: "^[a-z]+(\\+[a-z]+)*$"}
        default: [cnn, kernel]
      language:
        description: language of the top-words table, the contact sheet and the retrieval figure (null - the first)
        type: [string, "null"]
        default: null
      method:
        description: method of the top words and figures (null - udm if trained, else the first of models.methods)
        anyOf: [{$ref: "#/$defs/method"}, {type: "null"}]
        default: null
      top_k: {type: integer, minimum: 1, maximum: 100, default: 5}
      words:
        description: words to retrieve images for (empty - the six concepts with most training instances)
        type: array
        uniqueItems: true
        items: {type: string}
        default: []
      retrieval_k: {type: integer, minimum: 1, maximum: 50, default: 6}
      rank_by:
        description: >
          what orders an image's words (and a word's images): the raw probability, the calibrated one, its lift
          over the word's base rate among the training objects, or its log-odds against that base rate
        enum: [probability, calibrated, lift, log_odds]
        default: log_odds
      common_base_rate:
        description: words positive for at least this share of the training objects are marked common
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.5
      leave_out:
        description: words left out of the top words and the contact sheet (kept, flagged, in the probabilities)
        type: array
        uniqueItems: true
        items: {type: string}
        default: []
      leave_out_common: {type: boolean, default: false}
  scale_out:
    description: how the stages split into jobs (config/README.md, "scale_out"; docs/cluster.md)
    type: object
    default: {}
    additionalProperties: false
    properties:
      fold_jobs:
        description: >
          the VAE and classifier stages as a job per (feature set, fold), joined by local merge
          jobs (a cluster); false: one job per feature set trains every fold. The same results
        type: boolean
        default: false
      shard_images:
        description: >
          images per feature-extraction job (a CNN shard rounded up to whole batches); the
          shards' merged table is the same whatever the size
        type: integer
        minimum: 1
        maximum: 10000000
        default: 2000
  numerics:
    description: the numeric platform of every job (config/README.md, "numerics"; docs/reproducibility.md)
    type: object
    default: {}
    additionalProperties: false
    properties:
      portable:
        description: >
          pin MKL, oneDNN, torch's kernels, OpenBLAS and numba to their AVX2 code path, so that any
          x86-64 CPU with AVX2 and FMA computes the same bits
        type: boolean
        default: true
