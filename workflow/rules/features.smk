# Features stage: one table per base feature set (kernel, cnn, external); sets
# like kernel+cnn are joined by the stages that read them.


rule extract_features:
    input:
        images=rules.prepare_dataset.output.images,
        feature_table=rules.prepare_dataset.output.feature_table,
    output:
        table="results/{dataset}/features/{base}.parquet",
    log:
        "logs/{dataset}/extract_features/{base}.log",
    benchmark:
        "logs/{dataset}/benchmarks/extract_features/{base}.tsv"
    # features gate the longest chain (VAE -> classifiers): start them first, on
    # one core each (the CNN runs on one thread for reproducibility anyway), so
    # that a 2-core machine never waits for both cores to free up
    priority: 2
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    params:
        # the numeric platform (common.smk): switching it reruns the job
        numerics=NUMERICS,
        options=lambda wc: stage_params(config["features"].get(wc.base, {})),
    script:
        "../scripts/extract_features.py"


rule features:
    input:
        [expand(rules.extract_features.output.table, dataset=d, base=PLAN.base_feature_sets(d)) for d in DATASETS],
