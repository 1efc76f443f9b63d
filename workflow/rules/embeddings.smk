# Embeddings stage: per feature set and fold, one job trains that fold's VAEs
# (every latent size and VAE seed), unsupervised, on every image of the fold's
# training folds (the paper's protocol, `vae.pretrain_on: all_training`): one
# set serves every training fraction. `vae.pretrain_on: labelled` trains a set
# per fraction on its labelled images instead. Z = [mu, sigma], never a sample.
# A VAE's seed derives from its (fold, latent size, VAE seed) alone and its
# standardizer from its fold's training rows: a fold's job trains the same VAEs
# whatever other folds run, and where.
# Files of a fold: embeddings/fold<k>/<features>/<subset>/latent<L>.parquet
# (+ _loss.parquet), <subset> = all (or p10, ... with `labelled`), which the
# fold's classifiers read; the models under models/vae/<features>/fold<k>/<subset>/.
# merge_vae_folds joins the folds into <features>/<subset>/latent<L>.parquet.


rule pretrain_vae:
    input:
        features=feature_inputs,
        # ancient: a dataset rerun rewrites these; they count through instance_inputs
        # (what instances, classes and images are made of) and params n_folds, seed
        images=ancient_from_dataset(rules.prepare_dataset.output.images),
        folds=ancient_from_dataset(rules.prepare_dataset.output.folds),
        instance_inputs=from_dataset(rules.record_instance_inputs.output.digest),
    output:
        embeddings=directory("results/{dataset}/embeddings/fold{fold}/{fs}"),
        models=directory("results/{dataset}/models/vae/{fs}/fold{fold}"),
    log:
        "logs/{dataset}/pretrain_vae/{fs}/fold{fold}.log",
    benchmark:
        "logs/{dataset}/benchmarks/pretrain_vae/{fs}/fold{fold}.tsv"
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


rule merge_vae_folds:
    # seconds of Arrow reading and writing: a localrule (cluster.smk). The
    # models stay per fold (joining them would load torch for nothing)
    input:
        folds=expand(rules.pretrain_vae.output.embeddings, fold=FOLDS, allow_missing=True),
    output:
        embeddings=directory("results/{dataset}/embeddings/{fs}"),
    log:
        "logs/{dataset}/merge_vae_folds/{fs}.log",
    params:
        runs=lambda wc: PLAN.vae_runs(wc.dataset, wc.fs),
        code=code_digest("merge_vae_folds"),
    script:
        "../scripts/merge_vae_folds.py"


rule embeddings:
    input:
        [
            expand(rules.merge_vae_folds.output.embeddings, dataset=run, fs=PLAN.vae_feature_sets(run))
            for run in PLAN.runs()
            if PLAN.vae_run(run) == run
        ],
