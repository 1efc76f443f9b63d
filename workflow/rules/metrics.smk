# Metrics stage: the paper's protocol - per concept and fold, 10 trials of 3-4
# positive and 4-6 negative distinct test images, the same images for every
# method - scored from the predictions.


rule evaluate_predictions:
    input:
        predictions=lambda wc: prediction_files(wc.dataset),
        summaries=lambda wc: prediction_files(wc.dataset, "summary"),
        labels=lambda wc: per_language(
            rules.select_negatives.output.labels, wc.dataset, PLAN.label_languages(wc.dataset)
        ),
        images=rules.prepare_dataset.output.images,
    output:
        scores="results/{dataset}/metrics/scores.parquet",
        trials="results/{dataset}/metrics/trials.parquet",
        skipped="results/{dataset}/metrics/skipped.parquet",
    log:
        "logs/{dataset}/evaluate_predictions.log",
    benchmark:
        "logs/{dataset}/benchmarks/evaluate_predictions.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=15,
    params:
        evaluation=stage_params(config["evaluation"]),
        seed=config["seed"],
    script:
        "../scripts/evaluate_predictions.py"


rule metrics:
    input:
        expand(rules.evaluate_predictions.output.scores, dataset=DATASETS),
