# Tokens stage: per language, tokens of every description and the number of an
# instance's descriptions that use each token.


rule tokenize_descriptions:
    input:
        descriptions=f"{dataset_dir('{dataset}')}/descriptions.parquet",
    output:
        tokens="results/{dataset}/tokens/{lang}.parquet",
        mentions="results/{dataset}/tokens/{lang}_mentions.parquet",
    params:
        tokenize=stage_params("tokenize"),
    log:
        "logs/{dataset}/tokenize_descriptions/{lang}.log",
    benchmark:
        "benchmarks/{dataset}/tokenize_descriptions/{lang}.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../scripts/tokenize_descriptions.py"


rule tokens:
    input:
        [f"results/{d}/tokens/{lang}.parquet" for d in DATASETS for lang in PLAN.languages(d)],
