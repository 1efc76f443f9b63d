# Labels and negatives stage: per language, for every fold and training
# fraction, the fold's concepts and labels (from training descriptions only) and
# the negatives of both strategies (all non-positives; PV-DM least-similar).


rule select_negatives:
    input:
        tokens="results/{dataset}/tokens/{lang}.parquet",
        descriptions=f"{dataset_dir('{dataset}')}/descriptions.parquet",
        folds=f"{dataset_dir('{dataset}')}/folds.parquet",
    output:
        labels="results/{dataset}/labels/{lang}.parquet",
        negatives="results/{dataset}/negatives/{lang}.parquet",
        vectors="results/{dataset}/negatives/{lang}_paragraph_vectors.parquet",
    params:
        fractions=lambda wc: PLAN.fractions(wc.dataset, wc.lang),
        strategies=lambda wc: PLAN.strategies(wc.dataset, wc.lang),
        labels=stage_params("labels"),
        negatives=stage_params("negatives"),
        seed=config["seed"],
    log:
        "logs/{dataset}/select_negatives/{lang}.log",
    benchmark:
        "benchmarks/{dataset}/select_negatives/{lang}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
    script:
        "../scripts/select_negatives.py"


rule negatives:
    input:
        [f"results/{d}/negatives/{lang}.parquet" for d in DATASETS for lang in PLAN.label_languages(d)],
