# Metrics stage: the paper's protocol - per concept and fold, 10 trials of 3-4
# positive and 4-6 negative distinct test images, the same images for every
# method - scored from the predictions.


rule evaluate_predictions:
    input:
        predictions=lambda wc: prediction_files(wc.dataset),
        summaries=lambda wc: [p.replace(".parquet", "_summary.parquet") for p in prediction_files(wc.dataset)],
        labels=lambda wc: [f"results/{wc.dataset}/labels/{lang}.parquet" for lang in PLAN.label_languages(wc.dataset)],
        images=f"{dataset_dir('{dataset}')}/images.parquet",
    output:
        scores="results/{dataset}/metrics/scores.parquet",
        trials="results/{dataset}/metrics/trials.parquet",
        skipped="results/{dataset}/metrics/skipped.parquet",
    params:
        evaluation=stage_params("evaluation"),
        seed=config["seed"],
    log:
        "logs/{dataset}/evaluate_predictions.log",
    benchmark:
        "benchmarks/{dataset}/evaluate_predictions.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=15,
    script:
        "../scripts/evaluate_predictions.py"


rule metrics:
    input:
        [f"results/{d}/metrics/scores.parquet" for d in DATASETS],
