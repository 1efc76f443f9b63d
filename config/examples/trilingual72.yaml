# Example: the trilingual 72-object RGB-D set (18 classes x 4 instances, 2-6 views
# each), with English, Spanish and Hindi crowd-sourced descriptions.
#
# The data files are NOT in this repository; put them under data/trilingual72/
# (paths are relative to the directory snakemake runs in):
#   descriptions_en.txt, descriptions_es.txt, descriptions_hi.txt
#       GLS descriptions, UTF-8 (a byte-order mark is fine), no header, one per line:
#       "<class>/<instance>,<text>", e.g. "banana/banana_2,this is a yellow banana"
#   rgbd/<class>/<instance>/<image>_crop.png and <image>_depthcrop.png
#       RGB and depth PNG per view, image ids "<instance>_<video>_<frame>"
#       (UW RGB-D layout); a parallel tree works too:
#       rgb_pattern "rgb/{class}/{instance}/{image}.png",
#       depth_pattern "depth/{class}/{instance}/{image}.png"
#   annotation.txt
#       per-instance ground truth as the set publishes it, one line per instance,
#       "<class>/<instance>,<words>" with two or more words, not always in one order:
#         arch/arch_1,yellow arch block                  <colour> <object> <shape>
#         orange/orange_1,orange ellipsoid               two words: the object word is the colour too
#         tomato/tomato_4,yellow red tomato ellipsoid    two colours
#         carrot/carrot_1,carrot orange long-cone        the object first (carrot, corn, cabbage, eggplant)
#       The last word is the shape, the class name of the id is the object word
#       wherever it stands, every other word is a colour; a line whose words do not
#       contain its class name is read as "<colour>... <object> <shape>" and logged.
#       The words give the predefined categories (colour / object / shape), tokenized
#       like the descriptions ("long-cone" makes "long" and "cone" shapes). A word in
#       several categories ("orange": the colour of oranges and carrots, the object of
#       the oranges) takes the one it has for most instances, ties to colour, then
#       shape, then object; the dataset log lists such words.
#       For Spanish and Hindi give an annotation in that language, or a table
#       "token,category" (format: table), or leave the language out: its concepts
#       are then reported without a category, and the multilingual headline table
#       covers all concepts (its note says so).
#
# Run (in the repository, so that it is merged over config/config.yaml):
#        snakemake --cores 2 --configfile config/examples/trilingual72.yaml
# config/examples/README.md says what to expect and how to run it in another directory.

datasets:
  trilingual72:
    source: files
    languages: [en, es, hi]
    descriptions:
      en: {path: data/trilingual72/descriptions_en.txt, format: gls}
      es: {path: data/trilingual72/descriptions_es.txt, format: gls}
      hi: {path: data/trilingual72/descriptions_hi.txt, format: gls}
      # a spreadsheet export works too:
      # es: {path: data/trilingual72/es.csv, format: table, id_column: item_id,
      #      text_column: description, delimiter: ","}
    images:
      root: data/trilingual72/rgbd
      rgb_pattern: "{class}/{instance}/{image}_crop.png"
      depth_pattern: "{class}/{instance}/{image}_depthcrop.png"
      # verify: decode       # decode every PNG (default) | exists
    # Or, instead of (or beside) the images, a precomputed feature table, e.g. the
    # paper's 703 classical features in three groups:
    # features:
    #   path: data/trilingual72/features.csv
    #   id_column: image_id
    #   instance_regex: '^(?P<instance>.+)_\d+_\d+$'
    #   groups: {color: '^rgb_', shape: '^depth_kd_', object: '^rgb_kd_'}   # names used by classifier.category_groups
    categories:
      en: {path: data/trilingual72/annotation.txt, format: annotation}
      # es: {path: data/trilingual72/annotation_es.txt, format: annotation}
      # hi: {path: data/trilingual72/categories_hi.csv, format: table}   # token,category

# The experiments (merged over config/config.yaml; only these run).
experiments:
  tri_table1:
    dataset: trilingual72
    languages: [en]
    features: [kernel]
    negatives: [pvdm]
    fractions: [1.0]
    latent_dims: [12, 50, 100]
    methods: [predefined, lr, udm]
    figures: [f1_vs_labelled_examples, f1_by_category, probability_matrix, vae_loss]
  tri_multilingual:
    dataset: trilingual72
    languages: [es, hi]
    features: [kernel]
    negatives: [pvdm]
    fractions: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]
    latent_dims: [50]
    methods: [lr, udm]
    figures: [low_resource_curves]

run_experiments: [tri_table1, tri_multilingual]

# The paper's claims (results/claims.csv, docs/claims.md) read these experiments;
# the 300-object, CNN and low-resource (English) claims do not apply here.
claims:
  table1: tri_table1
  multilingual: tri_multilingual
  low_resource: null
  larger: null
  cnn_minimum: null
