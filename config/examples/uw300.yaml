# Example: the 300-object UW RGB-D subset (51 classes, 5 images per instance).
#
# The data files are NOT in this repository; put them under data/uw300/ (paths are
# relative to the directory snakemake runs in):
#   data/uw300/descriptions_en.txt  GLS descriptions, UTF-8, no header, one per line:
#                                   "<class>/<class>_<inst>,<text>", e.g.
#                                   "apple/apple_1,a red apple on a table"
#                                   (split at the first comma; the text may hold commas;
#                                   an id may also name one image, "apple/apple_1_1_1")
#   data/uw300/features.csv         one row per image: image_name,feature_0,...,feature_N
#                                   with image ids "<class>_<inst>_<video>_<frame>",
#                                   e.g. "coffee_mug_2_1_13"
#   data/rgbd-dataset/ (optional)   the UW RGB-D object images, to run the workflow's own
#                                   feature extraction instead of the table (see below)
#
# Run (in the repository, so that it is merged over config/config.yaml):
#        snakemake --cores 2 --configfile config/examples/uw300.yaml
# config/examples/README.md says what to expect and how to run it in another directory.
#
# Ingestion checks every file before any expensive stage runs and stops with one
# error naming file and line (e.g. a description id naming no image of the table,
# a NaN in the feature table, an instance without descriptions).
#
# Folds: the paper's 4-fold cross-validation (cv.n_folds: 4, the default) runs on
# this data although 5 of the 51 classes (binder, camera, mushroom, peach, pitcher)
# have only 3 instances: each of their instances goes to its own fold, so such a
# class has no test instance in one fold; the dataset log warns and lists them. A
# concept without test positives or negatives in a fold is skipped there and counted.

datasets:
  uw300:
    source: files
    languages: [en]
    descriptions:
      en: {path: data/uw300/descriptions_en.txt, format: gls}
    features:
      path: data/uw300/features.csv
      id_column: image_name
      # image id -> instance id: strip the trailing _<video>_<frame>
      instance_regex: '^(?P<instance>.+)_\d+_\d+$'
      # every non-id column must match exactly one group; columns become object__0..
      groups: {object: '^feature_\d+$'}
    # Optional: the images themselves (UW layout). With a feature table present the
    # table defines the image set; the other frames on disk are ignored (and counted).
    # images:
    #   root: data/rgbd-dataset
    #   rgb_pattern: "{class}/{instance}/{image}_crop.png"
    #   depth_pattern: "{class}/{instance}/{image}_depthcrop.png"
    #   verify: decode        # decode every PNG (about 0.25 ms per crop) | exists

# The experiments (merged over config/config.yaml; only these run). Without a
# category table, the predefined-category baseline is reported as not available,
# and the headline tables (uw300_table1, uw300_low_resource) cover all concepts,
# saying so in their note (the same numbers as the _all_concepts tables).
experiments:
  uw300_table1:
    dataset: uw300
    languages: [en]
    features: [external]
    negatives: [pvdm]
    fractions: [1.0]
    latent_dims: [12, 50, 100]
    methods: [predefined, lr, udm]
    figures: [f1_vs_labelled_examples, probability_matrix, vae_loss]
  uw300_low_resource:
    dataset: uw300
    languages: [en]
    features: [external]
    negatives: [all, pvdm]
    fractions: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]
    latent_dims: [50]
    methods: [lr, udm]
    figures: [low_resource_curves]

run_experiments: [uw300_table1, uw300_low_resource]

# The paper's claims (results/claims.csv, docs/claims.md) read these experiments:
# Table 1's claims from uw300_table1; the 300-object claim and the low-resource
# claims from uw300_low_resource at 10% (this is the paper's 300-object set). No
# Spanish or Hindi descriptions, no CNN minimum (one feature table): left out.
claims:
  table1: uw300_table1
  low_resource: uw300_low_resource
  larger: uw300_low_resource
  multilingual: null
  cnn_minimum: null
