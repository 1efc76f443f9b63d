# Studies stage: one factor at a time around the default settings (config
# `studies`, selected by `run_studies`; e.g. config/studies/sensitivity.yaml).
# Each study's table and forest plot read the metrics of its dataset and of its
# variant runs (results/<dataset>/variants/<key>_<value>/): its method (UDM,
# or the study's `method`) against category-free LR.


rule make_study_tables:
    input:
        scores=lambda wc: expand(rules.evaluate_predictions.output.scores, dataset=study_runs(wc.study)),
    output:
        table=report(
            "results/{dataset}/tables/{study}.csv",
            caption="../report/study_table.rst",
            category="Studies",
            subcategory="{study}",
        ),
        markdown="results/{dataset}/tables/{study}.md",
        predefined=report(
            "results/{dataset}/tables/{study}_predefined.csv",
            caption="../report/study_predefined.rst",
            category="Studies",
            subcategory="{study}",
        ),
        predefined_markdown="results/{dataset}/tables/{study}_predefined.md",
    log:
        "logs/{dataset}/make_study_tables/{study}.log",
    benchmark:
        "logs/{dataset}/benchmarks/make_study_tables/{study}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    params:
        runs=lambda wc: study_runs(wc.study),
        predefined_runs=lambda wc: predefined_run_params(wc.study),
        rows=lambda wc: study_row_params(wc.study),
        study=lambda wc: stage_params(config["studies"][wc.study]),
        seed=config["seed"],
        code=code_digest("make_study_tables"),
    script:
        "../scripts/make_study_tables.py"


rule plot_study:
    input:
        table=rules.make_study_tables.output.table,
    output:
        png=report(
            "results/{dataset}/figures/{study}_forest.png",
            caption="../report/study_figure.rst",
            category="Studies",
            subcategory="{study}",
        ),
        pdf="results/{dataset}/figures/{study}_forest.pdf",
    log:
        "logs/{dataset}/plot_study/{study}.log",
    benchmark:
        "logs/{dataset}/benchmarks/plot_study/{study}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    params:
        # the study's method (UDM unless `method` names another)
        method=lambda wc: study_display(wc.study),
        title=lambda wc: (
            f"{wc.study}: when is {study_display(wc.study)} ahead of category-free LR? "
            f"({config['studies'][wc.study]['dataset']})"
        ),
        code=code_digest("plot_study"),
    script:
        "../scripts/plot_study.py"


rule plot_study_heatmap:
    input:
        table=rules.make_study_tables.output.table,
    output:
        png=report(
            "results/{dataset}/figures/{study}_heatmap.png",
            caption="../report/study_heatmap.rst",
            category="Studies",
            subcategory="{study}",
        ),
        pdf="results/{dataset}/figures/{study}_heatmap.pdf",
    log:
        "logs/{dataset}/plot_study_heatmap/{study}.log",
    benchmark:
        "logs/{dataset}/benchmarks/plot_study_heatmap/{study}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    params:
        factor_keys=lambda wc: [f["key"] for f in config["studies"][wc.study]["factors"]],
        method=lambda wc: study_display(wc.study),
        title=lambda wc: (
            f"{wc.study}: {study_display(wc.study)} - LR per crossed setting "
            f"({config['studies'][wc.study]['dataset']})"
        ),
        code=code_digest("plot_study_heatmap"),
    script:
        "../scripts/plot_study_heatmap.py"


rule measure_embedding_scale:
    input:
        unpack(embedding_scale_inputs),
    output:
        table=report(
            "results/{dataset}/tables/{study}_scale.csv",
            caption="../report/study_scale.rst",
            category="Studies",
            subcategory="{study}",
        ),
        markdown="results/{dataset}/tables/{study}_scale.md",
    log:
        "logs/{dataset}/measure_embedding_scale/{study}.log",
    benchmark:
        "logs/{dataset}/benchmarks/measure_embedding_scale/{study}.tsv"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=5,
    params:
        study=lambda wc: stage_params(config["studies"][wc.study]),
        vae_subset=lambda wc: PLAN.vae_subset(wc.dataset, "p100"),
        code=code_digest("measure_embedding_scale"),
    script:
        "../scripts/measure_embedding_scale.py"


rule studies:
    input:
        [study_outputs(name) for name in config["run_studies"]],
