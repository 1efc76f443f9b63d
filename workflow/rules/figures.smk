# Figures stage: the paper's figures as PNG and PDF, read from the metrics (and
# the VAE loss and predictions for two of them) only.


def figure_inputs(wc):
    d = wc.dataset
    exp = PLAN.experiments[wc.experiment]
    inputs = {"scores": f"results/{d}/metrics/scores.parquet"}
    if wc.figure == "vae_loss":
        inputs["losses"] = [
            f"results/{d}/embeddings/{fs}/{fraction_label(f)}/latent{L}_loss.parquet"
            for fs in exp.features
            for f in exp.fractions
            for L in exp.udm_latents
        ]
    if wc.figure == "probability_matrix":
        inputs["predictions"] = [
            f"results/{d}/predictions/{fs}/{fraction_label(f)}.parquet" for fs in exp.features for f in exp.fractions
        ]
        inputs["labels"] = [f"results/{d}/labels/{lang}.parquet" for lang in exp.languages]
        inputs["images"] = f"{dataset_dir(d)}/images.parquet"
    return inputs


rule plot_figure:
    input:
        unpack(figure_inputs),
    output:
        png=report(
            "results/{dataset}/figures/{experiment}_{figure}.png",
            caption="../report/{figure}.rst",
            category="Figures",
            subcategory="{experiment}",
        ),
        pdf="results/{dataset}/figures/{experiment}_{figure}.pdf",
    params:
        experiment=lambda wc: PLAN.experiments[wc.experiment].__dict__,
    log:
        "logs/{dataset}/plot_figure/{experiment}_{figure}.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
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
