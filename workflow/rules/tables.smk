# Tables stage: per experiment, the paper's tables as CSV and Markdown, read
# from the metrics only (a table rebuilds in seconds).


rule make_tables:
    input:
        scores="results/{dataset}/metrics/scores.parquet",
        trials="results/{dataset}/metrics/trials.parquet",
    output:
        **table_output_patterns(),
    params:
        experiment=lambda wc: PLAN.experiments[wc.experiment].__dict__,
        seed=config["seed"],
    log:
        "logs/{dataset}/make_tables/{experiment}.log",
    benchmark:
        "benchmarks/{dataset}/make_tables/{experiment}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/make_tables.py"


rule tables:
    input:
        [table_outputs(d, e) for d in DATASETS for e in PLAN.experiment_names(d)],
