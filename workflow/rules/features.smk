# Features stage: one table per base feature set (kernel, cnn, external); sets
# like kernel+cnn are joined by the stages that read them.


rule extract_features:
    input:
        images=f"{dataset_dir('{dataset}')}/images.parquet",
        feature_table=f"{dataset_dir('{dataset}')}/feature_table.parquet",
    output:
        table="results/{dataset}/features/{base}.parquet",
    params:
        options=lambda wc: stage_params("features").get(wc.base, {}),
    log:
        "logs/{dataset}/extract_features/{base}.log",
    benchmark:
        "benchmarks/{dataset}/extract_features/{base}.tsv"
    # features gate the longest chain (VAE -> classifiers): start them first, on
    # one core each (the CNN runs on one thread for reproducibility anyway), so
    # that a 2-core machine never waits for both cores to free up
    priority: 2
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    script:
        "../scripts/extract_features.py"


rule features:
    input:
        [f"results/{d}/features/{b}.parquet" for d in DATASETS for b in PLAN.base_feature_sets(d)],
