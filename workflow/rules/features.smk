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
    threads: 2
    resources:
        mem_mb=4000,
        runtime=30,
    script:
        "../scripts/extract_features.py"


rule features:
    input:
        [f"results/{d}/features/{b}.parquet" for d in DATASETS for b in PLAN.base_feature_sets(d)],
