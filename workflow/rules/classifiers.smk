# Predictions stage: per feature set and training fraction, every concept of
# every fold gets its classifiers (udm per latent size, lr, predefined), trained
# together, and a probability for every test image.


rule train_classifiers:
    input:
        unpack(classifier_inputs),
    output:
        predictions="results/{dataset}/predictions/{fs}/{pct}.parquet",
        summary="results/{dataset}/predictions/{fs}/{pct}_summary.parquet",
    params:
        settings=lambda wc: PLAN.settings(wc.dataset, wc.fs, wc.pct),
        classifier=stage_params("classifier"),
        tokenize=stage_params("tokenize"),
        seed=config["seed"],
    log:
        "logs/{dataset}/train_classifiers/{fs}/{pct}.log",
    benchmark:
        "benchmarks/{dataset}/train_classifiers/{fs}/{pct}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    script:
        "../scripts/train_classifiers.py"


rule predictions:
    input:
        [prediction_files(d) for d in DATASETS],
