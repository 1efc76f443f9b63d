# Tables stage: per experiment, the paper's tables as CSV, Markdown and an HTML
# page (what the HTML report shows), read from the metrics only (a table
# rebuilds in seconds).


rule make_tables:
    input:
        scores=rules.evaluate_predictions.output.scores,
        trials=rules.evaluate_predictions.output.trials,
    output:
        **table_output_patterns(),
    log:
        "logs/{dataset}/make_tables/{experiment}.log",
    benchmark:
        "logs/{dataset}/benchmarks/make_tables/{experiment}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    params:
        experiment=table_params,
        seed=config["seed"],
        code=code_digest("make_tables"),
    script:
        "../scripts/make_tables.py"


rule tables:
    input:
        [table_outputs(d, e) for d in DATASETS for e in PLAN.experiment_names(d)],
        # the final models' calibration on held-out folds (models.smk)
        calibration_outputs("tables"),
