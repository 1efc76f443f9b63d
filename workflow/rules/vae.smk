# Embeddings stage: per feature set, one job trains a VAE per fold, training
# fraction and latent size, each on that fold's (kept) training images only;
# Z = [mu, sigma]. Files: <features>/<pct>/latent<L>.parquet (+ _loss.parquet).


rule pretrain_vae:
    input:
        features=feature_inputs,
        images=f"{dataset_dir('{dataset}')}/images.parquet",
        folds=f"{dataset_dir('{dataset}')}/folds.parquet",
    output:
        embeddings=directory("results/{dataset}/embeddings/{fs}"),
        models=directory("results/{dataset}/models/vae/{fs}"),
    params:
        runs=lambda wc: PLAN.vae_runs(wc.dataset, wc.fs),
        vae=stage_params("vae"),
        seed=config["seed"],
    log:
        "logs/{dataset}/pretrain_vae/{fs}.log",
    benchmark:
        "benchmarks/{dataset}/pretrain_vae/{fs}.tsv"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=60,
    script:
        "../scripts/pretrain_vae.py"


rule embeddings:
    input:
        [f"results/{d}/embeddings/{fs}" for d in DATASETS for fs in PLAN.vae_feature_sets(d)],
