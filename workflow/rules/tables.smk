# Tables stage: per experiment, the paper's tables as CSV and Markdown, read
# from the metrics only (a table rebuilds in seconds).

TABLE_KINDS = {
    "": ("table.rst", "the main table"),
    "_all_concepts": ("table_all_concepts.rst", "over all concepts"),
    "_per_category": ("table_per_category.rst", "per category"),
    "_paired": ("table_paired.rst", "paired comparison"),
}


def table_outputs(dataset, experiment):
    return [
        f"results/{dataset}/tables/{experiment}{suffix}.{ext}"
        for suffix in TABLE_KINDS
        for ext in ("csv", "md")
    ]


def table_output_patterns():
    """Named outputs: CSV files go into the HTML report, Markdown beside them."""
    outputs = {}
    for suffix, (caption, _) in TABLE_KINDS.items():
        path = f"results/{{dataset}}/tables/{{experiment}}{suffix}"
        name = f"table{suffix}"
        outputs[f"{name}_csv"] = report(
            f"{path}.csv", caption=f"../report/{caption}", category="Tables", subcategory="{experiment}"
        )
        outputs[f"{name}_md"] = f"{path}.md"
    return outputs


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
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/make_tables.py"


rule tables:
    input:
        [table_outputs(d, e) for d in DATASETS for e in PLAN.experiment_names(d)],
