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
        strategy=config["models"]["negatives"],
        labels=stage_params(config["labels"]),
        negatives=stage_params(config["negatives"]),
        seed=config["seed"],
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
        settings=stage_params(DEPLOY.settings()),
        classifier=stage_params(config["classifier"]),
        methods=method_params(config["models"]["methods"]),
        # the VAE's training settings (which VAEs: models.n_seeds)
        vae=stage_params({k: v for k, v in config["vae"].items() if k not in ("n_seeds", "pretrain_on")}),
        tokenize=stage_params(config["tokenize"]),
        seed=config["seed"],
    script:
        "../scripts/train_final_models.py"


rule models:
    input:
        [expand(rules.train_final_models.output, dataset=d, fs=fs) for d, fs in DEPLOY.jobs()],
