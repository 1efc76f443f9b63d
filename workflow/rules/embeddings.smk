# Embeddings stage: per feature set, one job trains a VAE per fold, training
# fraction and latent size, each on that fold's (kept) training images only;
# Z = [mu, sigma]. Files: <features>/<pct>/latent<L>.parquet (+ _loss.parquet).


rule pretrain_vae:
    input:
        features=feature_inputs,
        images=from_dataset(rules.prepare_dataset.output.images),
        folds=from_dataset(rules.prepare_dataset.output.folds),
    output:
        embeddings=directory("results/{dataset}/embeddings/{fs}"),
        models=directory("results/{dataset}/models/vae/{fs}"),
    log:
        "logs/{dataset}/pretrain_vae/{fs}.log",
    benchmark:
        "logs/{dataset}/benchmarks/pretrain_vae/{fs}.tsv"
    # worker processes, each training one VAE at a time on one thread: the same
    # VAEs whatever the threads (Snakemake caps them at --cores)
    threads: 2
    resources:
        mem_mb=3000,
        runtime=60,
    params:
        runs=lambda wc: PLAN.vae_runs(wc.dataset, wc.fs),
        vae=section("vae"),
        seed=config["seed"],
    script:
        "../scripts/pretrain_vae.py"


rule embeddings:
    input:
        [
            expand(rules.pretrain_vae.output.embeddings, dataset=run, fs=PLAN.vae_feature_sets(run))
            for run in PLAN.runs()
            if PLAN.vae_run(run) == run
        ],
