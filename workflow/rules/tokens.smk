# Tokens stage: per language, tokens of every description and the number of an
# instance's descriptions that use each token.


rule tokenize_descriptions:
    input:
        descriptions=rules.prepare_dataset.output.descriptions,
    output:
        tokens="results/{dataset}/tokens/{lang}.parquet",
        mentions="results/{dataset}/tokens/{lang}_mentions.parquet",
    log:
        "logs/{dataset}/tokenize_descriptions/{lang}.log",
    benchmark:
        "logs/{dataset}/benchmarks/tokenize_descriptions/{lang}.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        tokenize=stage_params(config["tokenize"]),
        code=code_digest("tokenize_descriptions"),
    script:
        "../scripts/tokenize_descriptions.py"


rule tokens:
    input:
        [expand(rules.tokenize_descriptions.output.tokens, dataset=d, lang=PLAN.languages(d)) for d in DATASETS],
