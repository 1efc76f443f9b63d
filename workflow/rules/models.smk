# Final models stage (`models`): the deployable word classifiers of a dataset,
# per language, feature set, method and concept, trained on every instance (no
# held-out fold; the VAE on every image). Config: `models` (config/README.md).


rule select_final_negatives:
    input:
        tokens=rules.tokenize_descriptions.output.tokens,
    output:
        labels="results/{dataset}/models/final/labels/{lang}.parquet",
        negatives="results/{dataset}/models/final/negatives/{lang}.parquet",
    log:
        "logs/{dataset}/select_final_negatives/{lang}.log",
    benchmark:
        "logs/{dataset}/benchmarks/select_final_negatives/{lang}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
    params:
        # the numeric platform (common.smk): switching it reruns the job
        numerics=NUMERICS,
        strategy=config["models"]["negatives"],
        labels=stage_params(config["labels"]),
        # the final models' own label rule (models.labels; the experiments keep `labels`)
        deploy_labels=stage_params(config["models"]["labels"]),
        negatives=stage_params(config["negatives"]),
        seed=config["seed"],
        code=code_digest("select_final_negatives"),
    script:
        "../scripts/select_final_negatives.py"


rule train_final_models:
    input:
        features=feature_inputs,
        images=rules.prepare_dataset.output.images,
        categories=rules.prepare_dataset.output.concept_categories,
        labels=lambda wc: per_language(
            rules.select_final_negatives.output.labels, wc.dataset, DEPLOY.languages(wc.dataset)
        ),
        negatives=lambda wc: per_language(
            rules.select_final_negatives.output.negatives, wc.dataset, DEPLOY.languages(wc.dataset)
        ),
    output:
        classifiers="results/{dataset}/models/final/{fs}/classifiers.parquet",
        standardization="results/{dataset}/models/final/{fs}/standardization.parquet",
        summary="results/{dataset}/models/final/{fs}/summary.parquet",
        # the VAE states ((fold -1, latent, seed) -> state, as pretrain_vae's); empty without udm
        vae="results/{dataset}/models/final/{fs}/vae.pt",
    log:
        "logs/{dataset}/train_final_models/{fs}.log",
    benchmark:
        "logs/{dataset}/benchmarks/train_final_models/{fs}.tsv"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=30,
    params:
        # the numeric platform (common.smk): switching it reruns the job
        numerics=NUMERICS,
        settings=stage_params(DEPLOY.settings()),
        classifier=stage_params(config["classifier"]),
        methods=method_params(config["models"]["methods"]),
        # the VAE's training settings (which VAEs: models.n_seeds)
        vae=stage_params({k: v for k, v in config["vae"].items() if k not in ("n_seeds", "pretrain_on")}),
        tokenize=stage_params(config["tokenize"]),
        seed=config["seed"],
        code=code_digest("train_final_models"),
    script:
        "../scripts/train_final_models.py"


rule select_calibration_negatives:
    input:
        tokens=rules.tokenize_descriptions.output.tokens,
        folds=rules.prepare_dataset.output.folds,
    output:
        labels="results/{dataset}/models/final/cv/labels/{lang}.parquet",
        negatives="results/{dataset}/models/final/cv/negatives/{lang}.parquet",
    log:
        "logs/{dataset}/select_calibration_negatives/{lang}.log",
    benchmark:
        "logs/{dataset}/benchmarks/select_calibration_negatives/{lang}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
    params:
        # the numeric platform (common.smk): switching it reruns the job
        numerics=NUMERICS,
        strategy=config["models"]["negatives"],
        labels=stage_params(config["labels"]),
        # the final models' own label rule, on each fold's training side
        deploy_labels=stage_params(config["models"]["labels"]),
        negatives=stage_params(config["negatives"]),
        seed=config["seed"],
        code=code_digest("select_calibration_negatives"),
    script:
        "../scripts/select_calibration_negatives.py"


rule cross_validate_final_models:
    input:
        unpack(final_cv_inputs),
    output:
        # out-of-fold probabilities of the final models' setting (calibrate_final_models)
        predictions="results/{dataset}/models/final/{fs}/cv_predictions.parquet",
    log:
        "logs/{dataset}/cross_validate_final_models/{fs}.log",
    benchmark:
        "logs/{dataset}/benchmarks/cross_validate_final_models/{fs}.tsv"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=30,
    params:
        # the numeric platform (common.smk): switching it reruns the job
        numerics=NUMERICS,
        settings=lambda wc: stage_params(DEPLOY.cv_settings(wc.dataset, wc.fs)),
        vae_subset=lambda wc: DEPLOY.vae_subset(wc.dataset),
        classifier=stage_params(config["classifier"]),
        methods=method_params(config["models"]["methods"]),
        tokenize=stage_params(config["tokenize"]),
        seed=config["seed"],
        code=code_digest("cross_validate_final_models"),
    script:
        "../scripts/cross_validate_final_models.py"


rule calibrate_final_models:
    input:
        unpack(calibration_inputs),
    output:
        # one map raw -> calibrated probability per final classifier, and the concept's base rate
        calibration="results/{dataset}/models/final/{fs}/calibration.parquet",
        # the calibration scored on held-out folds (maps fit on the other folds)
        scores="results/{dataset}/models/final/{fs}/calibration_scores.parquet",
        bins="results/{dataset}/models/final/{fs}/calibration_bins.parquet",
    log:
        "logs/{dataset}/calibrate_final_models/{fs}.log",
    benchmark:
        "logs/{dataset}/benchmarks/calibrate_final_models/{fs}.tsv"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=15,
    params:
        settings=stage_params(DEPLOY.settings()),
        calibration=stage_params(config["models"]["calibration"]),
        code=code_digest("calibrate_final_models"),
    script:
        "../scripts/calibrate_final_models.py"


rule tabulate_calibration:
    input:
        scores=lambda wc: expand(
            rules.calibrate_final_models.output.scores, dataset=wc.dataset, fs=DEPLOY.feature_sets(wc.dataset)
        ),
        bins=lambda wc: expand(
            rules.calibrate_final_models.output.bins, dataset=wc.dataset, fs=DEPLOY.feature_sets(wc.dataset)
        ),
    output:
        csv="results/{dataset}/tables/calibration.csv",
        md="results/{dataset}/tables/calibration.md",
        png=report(
            "results/{dataset}/figures/calibration.png",
            caption="../report/calibration.rst",
            category="Calibration",
            labels={"figure": "reliability of the final models", "dataset": "{dataset}"},
        ),
        pdf="results/{dataset}/figures/calibration.pdf",
    log:
        "logs/{dataset}/tabulate_calibration.log",
    benchmark:
        "logs/{dataset}/benchmarks/tabulate_calibration.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    params:
        code=code_digest("tabulate_calibration"),
    script:
        "../scripts/tabulate_calibration.py"


rule models:
    input:
        [expand(rules.train_final_models.output, dataset=d, fs=fs) for d, fs in DEPLOY.jobs()],
        [expand(rules.calibrate_final_models.output, dataset=d, fs=fs) for d, fs in DEPLOY.jobs()],
        calibration_outputs("tables"),
        calibration_outputs("figures"),
