# Figures stage: the paper's figures as PNG and PDF, read from the metrics (and
# the VAE loss and predictions for two of them) only.


rule plot_figure:
    input:
        unpack(figure_inputs),
    output:
        png=report(
            "results/{dataset}/figures/{experiment}_{figure}.png",
            caption="../report/figure.rst",
            category="Figures",
            subcategory="{experiment}",
            labels=lambda wc: {
                "figure": FIGURE_TITLES[wc.figure],
                "experiment": wc.experiment,
                "dataset": wc.dataset,
            },
        ),
        pdf="results/{dataset}/figures/{experiment}_{figure}.pdf",
    log:
        "logs/{dataset}/plot_figure/{experiment}_{figure}.log",
    benchmark:
        "logs/{dataset}/benchmarks/plot_figure/{experiment}_{figure}.tsv"
    threads: 1
    resources:
        # 1.9 GB measured on the UW-300 shape (the probability matrix reads every prediction)
        mem_mb=4000,
        runtime=5,
    params:
        experiment=figure_params,
        code=code_digest("plot_figure"),
    script:
        "../scripts/plot_figure.py"


rule figures:
    input:
        [
            f"results/{d}/figures/{e}_{fig}.{ext}"
            for d in DATASETS
            for e, fig in PLAN.figures(d)
            for ext in ("png", "pdf")
        ],
        # the final models' reliability curves (models.smk)
        calibration_outputs("figures"),
