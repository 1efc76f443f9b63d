# Embeddings stage: one job per feature set, VAE subset and latent size trains
# that latent size's VAE of every fold and seed, each on its fold's (kept)
# training images only; Z = [mu, sigma]. One job per latent size, not per feature
# set: a run with one feature set (such as the UW-300 example) then trains its
# VAEs on both cores. Files: <features>/<subset>/latent<L>.parquet (+ _loss).


rule pretrain_vae:
    input:
        features=feature_inputs,
        images=from_dataset(rules.prepare_dataset.output.images),
        folds=from_dataset(rules.prepare_dataset.output.folds),
    output:
        embeddings="results/{dataset}/embeddings/{fs}/{subset}/latent{latent}.parquet",
        losses="results/{dataset}/embeddings/{fs}/{subset}/latent{latent}_loss.parquet",
        model="results/{dataset}/models/vae/{fs}/{subset}/latent{latent}.pt",
    log:
        "logs/{dataset}/pretrain_vae/{fs}/{subset}_latent{latent}.log",
    benchmark:
        "logs/{dataset}/benchmarks/pretrain_vae/{fs}/{subset}_latent{latent}.tsv"
    # threads > 1: worker processes, each training one VAE at a time on one
    # thread, with the same VAEs. One thread here: on 2 cores the default run
    # packs better with single-thread jobs (325 s against 403 s cold, perf/run.py
    # --set-threads); the SLURM profile gives 2
    threads: 1
    resources:
        mem_mb=3000,
        runtime=60,
    params:
        vae=section("vae"),
        seed=config["seed"],
    script:
        "../scripts/pretrain_vae.py"


rule embeddings:
    input:
        [
            expand(rules.pretrain_vae.output.embeddings, dataset=run, fs=fs, subset=subset, latent=latent)
            for run in PLAN.runs()
            if PLAN.vae_run(run) == run
            for fs, subset, latent in PLAN.vae_jobs(run)
        ],
