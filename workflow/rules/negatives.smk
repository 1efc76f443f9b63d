# Labels and negatives stage: per language, for every fold and training
# fraction, the fold's concepts and labels (from the fraction's training
# descriptions only) and the negatives of each strategy the experiments use
# (all non-positives; PV-DM least-similar, the PV-DM model fit on those
# descriptions).


rule select_negatives:
    input:
        tokens=from_dataset(rules.tokenize_descriptions.output.tokens),
        descriptions=from_dataset(rules.prepare_dataset.output.descriptions),
        folds=from_dataset(rules.prepare_dataset.output.folds),
    output:
        labels="results/{dataset}/labels/{lang}.parquet",
        negatives="results/{dataset}/negatives/{lang}.parquet",
        vectors="results/{dataset}/negatives/{lang}_paragraph_vectors.parquet",
    log:
        "logs/{dataset}/select_negatives/{lang}.log",
    benchmark:
        "logs/{dataset}/benchmarks/select_negatives/{lang}.tsv"
    # threads > 1: worker processes, each one (fraction, fold) at a time on one
    # thread (PV-DM with one gensim worker), with the same tables; one thread
    # here as for pretrain_vae (embeddings.smk), 2 in the SLURM profile
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
    params:
        # the numeric platform (common.smk): switching it reruns the job
        numerics=NUMERICS,
        fractions=lambda wc: PLAN.fractions(wc.dataset, wc.lang),
        strategies=lambda wc: PLAN.strategies(wc.dataset, wc.lang),
        labels=section("labels"),
        negatives=section("negatives"),
        seed=config["seed"],
        code=code_digest("select_negatives"),
    script:
        "../scripts/select_negatives.py"


rule negatives:
    input:
        [per_language(rules.select_negatives.output.negatives, d, PLAN.label_languages(d)) for d in DATASETS],
