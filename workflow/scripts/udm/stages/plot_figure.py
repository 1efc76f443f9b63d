"""Rule plot_figure: one figure of one experiment (PNG and PDF), from the
inputs its kind reads (udm.core.figure_kinds: the metrics, the predictions, the VAE losses)."""

from __future__ import annotations

import pandas as pd

from udm.core.artifacts import as_paths, embedding_file, read_table
from udm.core.figure_kinds import FIGURE_KINDS
from udm.text.labels import test_labels


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.report.experiment_figures import experiment_figure, probability_matrix_setting

    experiment = params["experiment"]
    reads = FIGURE_KINDS[wildcards["figure"]].reads  # as the rule gave them (common.smk: figure_inputs)
    extra = {}
    if "predictions" in reads:
        # only the rows the matrix shows: a real dataset's predictions are millions of rows
        shown = probability_matrix_setting(experiment)
        extra["predictions"] = pd.concat(
            [read_table(p, "predictions", rows=shown) for p in as_paths(inputs["predictions"])], ignore_index=True
        )
        extra["test_labels"] = test_labels(read_table(as_paths(inputs["labels"])[0], "labels"))
        extra["images"] = read_table(inputs["images"], "images")
        if "instances" in inputs:
            extra["instances"] = read_table(inputs["instances"], "instances")
    if "losses" in reads:
        files = [
            embedding_file(directory, subset, L, "_loss")
            for directory in as_paths(inputs["losses"])
            for subset in experiment["vae_subsets"]
            for L in experiment["latent_dims"]
        ]
        extra["losses"] = pd.concat([read_table(p, "vae_loss") for p in files], ignore_index=True)
    scores = read_table(inputs["scores"], "scores") if "scores" in reads else None
    experiment_figure(wildcards["figure"], scores, experiment, outputs["png"], outputs["pdf"], **extra)
