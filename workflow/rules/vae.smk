# Embeddings stage: per feature set, training fraction and latent size, one VAE
# per fold trained on that fold's (kept) training images; Z = [mu, sigma].


rule pretrain_vae:
    input:
        features=feature_inputs,
        images=f"{dataset_dir('{dataset}')}/images.parquet",
        folds=f"{dataset_dir('{dataset}')}/folds.parquet",
    output:
        embeddings="results/{dataset}/embeddings/{fs}/{pct}/latent{latent}.parquet",
        loss="results/{dataset}/embeddings/{fs}/{pct}/latent{latent}_loss.parquet",
        model="results/{dataset}/models/vae/{fs}/{pct}/latent{latent}.pt",
    params:
        vae=stage_params("vae"),
        seed=config["seed"],
    log:
        "logs/{dataset}/pretrain_vae/{fs}/{pct}/latent{latent}.log",
    benchmark:
        "benchmarks/{dataset}/pretrain_vae/{fs}/{pct}/latent{latent}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    script:
        "../scripts/pretrain_vae.py"


rule embeddings:
    input:
        [
            f"results/{d}/embeddings/{fs}/{pct}/latent{L}.parquet"
            for d in DATASETS
            for (fs, pct, L) in PLAN.vae_jobs(d)
        ],
