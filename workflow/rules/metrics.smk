# Metrics stage: the paper's protocol - per concept and fold, 10 trials of 3-4
# positive and 4-6 negative distinct test images, the same images for every
# method - scored from the predictions.


rule evaluate_predictions:
    input:
        predictions=lambda wc: prediction_files(wc.dataset),
        summaries=lambda wc: prediction_files(wc.dataset, "summary"),
        labels=evaluation_labels,
        images=from_dataset(rules.prepare_dataset.output.images),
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
        # test images are sampled by dataset name: a variant run draws its dataset's
        sampling_dataset=lambda wc: base_dataset(wc.dataset),
        seed=config["seed"],
        code=code_digest("evaluate_predictions"),
    script:
        "../scripts/evaluate_predictions.py"


rule metrics:
    input:
        expand(rules.evaluate_predictions.output.scores, dataset=PLAN.runs()),
