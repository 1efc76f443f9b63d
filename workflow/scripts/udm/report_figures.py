"""One figure of one experiment: pick the experiment's slice and draw it."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from . import figures
from .artifacts import read_table
from .stages import as_paths, test_labels
from .subsets import fraction_label


def _reference_latent(experiment: dict) -> int | None:
    latents = list(experiment["latent_dims"])
    return 50 if 50 in latents else (latents[0] if latents else None)


def experiment_figure(figure: str, inputs: dict, experiment: dict, png: str, pdf: str) -> None:
    scores = read_table(inputs["scores"], "scores")
    first = {
        "language": experiment["languages"][0],
        "features": experiment["features"][0],
        "negatives": experiment["negatives"][0],
    }
    latent = _reference_latent(experiment)
    baselines = [m for m in ("predefined", "lr") if m in experiment["methods"]]
    if figure == "f1_vs_labelled_examples":
        figures.plot_f1_vs_labelled_examples(
            scores, png, pdf, **first, fraction=experiment["fractions"][0], latent_dim=latent
        )
    elif figure == "f1_by_category":
        figures.plot_f1_by_category(
            scores, png, pdf, **first, fraction=experiment["fractions"][0],
            latent_dims=list(experiment["latent_dims"]), baselines=baselines,
        )
    elif figure == "low_resource_curves":
        sliced = scores[scores["features"].isin(experiment["features"]) & scores["negatives"].isin(experiment["negatives"])]
        figures.plot_low_resource_curves(sliced, png, pdf, languages=list(experiment["languages"]), latent_dim=latent)
    elif figure == "f1_vs_annotation_frequency":
        fractions = [f for f in (0.1, 0.2) if any(abs(f - g) < 1e-9 for g in experiment["fractions"])]
        features = "cnn" if "cnn" in experiment["features"] else experiment["features"][0]
        figures.plot_f1_vs_annotation_frequency(
            scores, png, pdf, language=first["language"], negatives=first["negatives"],
            fractions=fractions or experiment["fractions"][:2], features=features, latent_dim=latent,
        )
    elif figure == "probability_matrix":
        predictions = pd.concat([read_table(p, "predictions") for p in as_paths(inputs["predictions"])], ignore_index=True)
        labels = test_labels(read_table(as_paths(inputs["labels"])[0], "labels"))
        images = read_table(inputs["images"], "images")
        categories = scores.dropna(subset=["category"]).drop_duplicates("concept").set_index("concept")["category"].to_dict()
        figures.plot_probability_matrix(
            predictions, images, labels, png, pdf, **first, fraction=experiment["fractions"][0],
            method="udm", latent_dim=latent, categories=categories,
        )
    elif figure == "vae_loss":
        files = [
            Path(directory) / fraction_label(f) / f"latent{L}_loss.parquet"
            for directory in as_paths(inputs["losses"])
            for f in experiment["fractions"]
            for L in experiment["latent_dims"]
        ]
        losses = pd.concat([read_table(p, "vae_loss") for p in files], ignore_index=True)
        figures.plot_vae_loss(losses, png, pdf)
    else:
        raise ValueError(f"unknown figure {figure!r}")
