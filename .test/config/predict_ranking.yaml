# perf/predict_ranking.py's smallest case (tests/test_perf_scripts.py): the
# default config's `synthetic` dataset made small (one small view and a dozen
# descriptions per object, English only), one experiment pretraining the final
# models' UDM-50 VAEs for their calibration, few epochs. Figures from it mean nothing.
datasets:
  synthetic:
    languages: [en]
    synthetic:
      image_size: 32
      views: {min: 1, mean: 1, max: 1}
      descriptions_per_instance: {en: [10, 12, 14]}
negatives:
  pvdm: {epochs: 2}
vae:
  epochs: 2
  n_seeds: 1
experiments:
  table1:
    latent_dims: [50]
    methods: [lr, udm]
run_experiments: [table1]
