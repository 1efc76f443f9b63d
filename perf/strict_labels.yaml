# A stricter label rule than the paper's, for `perf/predict_ranking.py --configfile`
# (docs/predict.md): a word is positive for an object when 10 of its descriptions
# use it. Only the full-data cross-validation runs (its out-of-fold predictions
# calibrate the final models): at 10% of the descriptions no word reaches 10.
labels:
  min_mentions: 10
run_experiments: [table1, low_resource]
experiments:
  low_resource:
    fractions: [1.0]
