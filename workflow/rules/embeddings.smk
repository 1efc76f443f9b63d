# Embeddings stage: per feature set, the VAEs of every (fold, latent size, VAE
# seed), unsupervised, each on every image of its fold's training folds (the
# paper's protocol, `vae.pretrain_on: all_training`): one set serves every
# training fraction. `vae.pretrain_on: labelled` trains a set per fraction on
# its labelled images instead. Z = [mu, sigma], never a sample.
# One job per feature set trains every fold (a workstation: no job start-up per
# fold), or with `scale_out.fold_jobs` one job per (feature set, fold) (a
# cluster spreads them) and merge_vae_folds joins their tables. A VAE's seed
# derives from its (fold, latent size, VAE seed) alone and its standardizer from
# its fold's training rows: the same VAEs either way, to the bit.
# Files: <features>/<subset>/latent<L>.parquet (+ _loss.parquet), <subset> = all
# (or p10, ... with `labelled`), the models under models/vae/<features>/; a fold
# job's under embeddings/fold<k>/<features>/ and models/vae/fold<k>/<features>/.


rule pretrain_vae:
    input:
        features=feature_inputs,
        # ancient: a dataset rerun rewrites these; they count through instance_inputs
        # (what instances, classes and images are made of) and params n_folds, seed
        images=ancient_from_dataset(rules.prepare_dataset.output.images),
        folds=ancient_from_dataset(rules.prepare_dataset.output.folds),
        instance_inputs=from_dataset(rules.record_instance_inputs.output.digest),
    output:
        embeddings=directory(f"results/{{dataset}}/embeddings/{FOLD_DIR}{{fs}}"),
        models=directory(f"results/{{dataset}}/models/vae/{FOLD_DIR}{{fs}}"),
    log:
        f"logs/{{dataset}}/pretrain_vae/{FOLD_DIR}{{fs}}.log",
    benchmark:
        f"logs/{{dataset}}/benchmarks/pretrain_vae/{FOLD_DIR}{{fs}}.tsv"
    # threads > 1: worker processes, each training one VAE at a time on one
    # thread, with the same VAEs. One thread here: on 2 cores the default run
    # packs better with single-thread jobs (docs/performance.md, "Threads: one
    # per job on a workstation"); the SLURM profile gives 2
    threads: 1
    resources:
        mem_mb=3000,
        runtime=60,
    params:
        # the numeric platform (common.smk): switching it reruns the job
        numerics=NUMERICS,
        runs=lambda wc: PLAN.vae_runs(wc.dataset, wc.fs),
        vae=section("vae"),
        n_folds=config["cv"]["n_folds"],
        seed=config["seed"],
        code=code_digest("pretrain_vae"),
    script:
        "../scripts/pretrain_vae.py"


if FOLD_JOBS:

    rule merge_vae_folds:
        input:
            folds=expand(rules.pretrain_vae.output.embeddings, fold=FOLDS, allow_missing=True),
        output:
            embeddings=directory("results/{dataset}/embeddings/{fs}"),
        log:
            "logs/{dataset}/merge_vae_folds/{fs}.log",
        # seconds of Arrow reading and writing: on the submitting machine. The
        # models stay per fold (joining them would load torch for nothing)
        localrule: True
        params:
            runs=lambda wc: PLAN.vae_runs(wc.dataset, wc.fs),
            code=code_digest("merge_vae_folds"),
        script:
            "../scripts/merge_vae_folds.py"


rule embeddings:
    input:
        [
            expand(vae_tables().output.embeddings, dataset=run, fs=PLAN.vae_feature_sets(run))
            for run in PLAN.runs()
            if PLAN.vae_run(run) == run
        ],
