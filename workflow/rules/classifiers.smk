# Predictions stage: per feature set and training fraction, every concept of
# every fold gets its classifiers (udm per latent size, lr, predefined), trained
# together, and a probability for every test image.


def classifier_inputs(wc):
    d = wc.dataset
    settings = PLAN.settings(d, wc.fs, wc.pct)
    languages = sorted({s["language"] for s in settings})
    return {
        "features": feature_inputs(wc),
        "embeddings": [
            f"results/{d}/embeddings/{wc.fs}/{wc.pct}/latent{L}.parquet"
            for L in PLAN.latents(d, wc.fs, wc.pct)
        ],
        "labels": [f"results/{d}/labels/{lang}.parquet" for lang in languages],
        "negatives": [f"results/{d}/negatives/{lang}.parquet" for lang in languages],
        "images": f"{dataset_dir(d)}/images.parquet",
        "folds": f"{dataset_dir(d)}/folds.parquet",
        "categories": f"{dataset_dir(d)}/concept_categories.parquet",
    }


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


def prediction_files(dataset):
    return [f"results/{dataset}/predictions/{fs}/{pct}.parquet" for fs, pct in PLAN.classifier_jobs(dataset)]


rule predictions:
    input:
        [prediction_files(d) for d in DATASETS],
