"""One figure of one experiment: pick the experiment's slice and draw it."""

from __future__ import annotations

from collections.abc import Callable

import pandas as pd

from udm.core.figure_kinds import FIGURE_KINDS
from udm.core.vocab import ordered_methods, reference_latent
from udm.evaluation.scores import select
from udm.report import figures
from udm.report.experiment_tables import experiment_slice, like_with_like

# the plot of each figure kind (udm.core.figure_kinds), registered by `plots`
PLOTS: dict[str, Callable[..., None]] = {}


def plots(name: str) -> Callable:
    """Register the decorated function as the plot of figure kind `name`."""
    if name not in FIGURE_KINDS:
        raise ValueError(f"{name!r} is no figure kind of udm.core.figure_kinds")

    def register(plot: Callable[..., None]) -> Callable[..., None]:
        PLOTS[name] = plot
        return plot

    return register


def experiment_figure(
    figure: str,
    scores: pd.DataFrame | None,
    experiment: dict,
    png: str,
    pdf: str,
    *,
    predictions: pd.DataFrame | None = None,
    test_labels: pd.DataFrame | None = None,
    images: pd.DataFrame | None = None,
    losses: pd.DataFrame | None = None,
    instances: pd.DataFrame | None = None,
) -> None:
    """Draw `figure` for `experiment`; the probability matrix also needs the
    predictions, test labels and images (and the instances, to group the
    objects by class), the VAE loss figure the losses."""
    if figure not in PLOTS:
        raise ValueError(f"unknown figure {figure!r}")
    inputs = {
        "predictions": predictions,
        "test_labels": test_labels,
        "images": images,
        "losses": losses,
        "instances": instances,
    }
    PLOTS[figure](scores, experiment, png, pdf, **inputs)


@plots("f1_vs_labelled_examples")
def _f1_vs_labelled_examples(scores, experiment, png, pdf, **_) -> None:
    at_reference = drawn_methods(experiment, [reference_latent(experiment["latent_dims"])])
    figures.plot_f1_vs_labelled_examples(
        scores, png, pdf, **first_setting(experiment), fraction=experiment["fractions"][0], methods=at_reference
    )


@plots("f1_by_category")
def _f1_by_category(scores, experiment, png, pdf, **_) -> None:
    figures.plot_f1_by_category(
        scores,
        png,
        pdf,
        **first_setting(experiment),
        fraction=experiment["fractions"][0],
        methods=drawn_methods(experiment, experiment["latent_dims"]),
    )


@plots("low_resource_curves")
def _low_resource_curves(scores, experiment, png, pdf, **_) -> None:
    at_reference = drawn_methods(experiment, [reference_latent(experiment["latent_dims"])])
    # the same concepts at every fraction, as in the experiment's main table
    sliced, _ = like_with_like(experiment_slice(scores, experiment), experiment)
    # UDM first: its lines make the legend's first column, as in the paper's figure
    udm_first = sorted(at_reference, key=lambda md: md[0] != "udm")
    figures.plot_low_resource_curves(sliced, png, pdf, languages=list(experiment["languages"]), methods=udm_first)


@plots("f1_vs_annotation_frequency")
def _f1_vs_annotation_frequency(scores, experiment, png, pdf, **_) -> None:
    at_reference = drawn_methods(experiment, [reference_latent(experiment["latent_dims"])])
    first = first_setting(experiment)
    fractions = [f for f in (0.1, 0.2) if any(abs(f - g) < 1e-9 for g in experiment["fractions"])]
    features = "cnn" if "cnn" in experiment["features"] else experiment["features"][0]
    figures.plot_f1_vs_annotation_frequency(
        scores,
        png,
        pdf,
        language=first["language"],
        negatives=first["negatives"],
        fractions=fractions or experiment["fractions"][:2],
        features=features,
        methods=at_reference,
    )


@plots("probability_matrix")
def _probability_matrix(scores, experiment, png, pdf, *, predictions, images, test_labels, instances, **_) -> None:
    categories = (
        scores.dropna(subset=["category"]).drop_duplicates("concept").set_index("concept")["category"].to_dict()
    )
    shown = probability_matrix_setting(experiment)
    figures.plot_probability_matrix(
        seed_mean_predictions(select(predictions, **shown)),
        images,
        test_labels,
        png,
        pdf,
        **shown,
        categories=categories,
        instances=instances,
    )


@plots("vae_loss")
def _vae_loss(scores, experiment, png, pdf, *, losses, **_) -> None:
    figures.plot_vae_loss(losses, png, pdf)


def drawn_methods(experiment: dict, latent_dims) -> list[tuple[str, int | None]]:
    """The (method, latent size) pairs a figure that compares methods draws:
    every method of the experiment, the paper's first and then those beyond it
    in table order (svm, mlp, plug-ins by name), so the paper's keep their
    place; a method on the VAE embedding (UDM, a plug-in with INPUT
    "embedding") at each of `latent_dims`, the others once."""
    embedded = {"udm", *experiment.get("embedding_methods", ())}
    return [
        (method, dim)
        for method in ordered_methods(experiment["methods"])
        for dim in (list(latent_dims) if method in embedded else [None])
    ]


def first_setting(experiment: dict) -> dict:
    """The setting most figures show: the experiment's first language, features and negatives."""
    return {
        "language": experiment["languages"][0],
        "features": experiment["features"][0],
        "negatives": experiment["negatives"][0],
    }


def probability_matrix_setting(experiment: dict) -> dict:
    """The predictions the probability matrix shows: UDM at the reference latent
    size, the experiment's first language, features, negatives and fraction."""
    return {
        **first_setting(experiment),
        "fraction": float(experiment["fractions"][0]),
        "method": "udm",
        "latent_dim": reference_latent(experiment["latent_dims"]),
    }


def seed_mean_predictions(predictions: pd.DataFrame) -> pd.DataFrame:
    """UDM: the mean probability over the VAE seeds' classifiers of each image.
    The caller passes only the slice it shows: grouping all the predictions by
    their string keys took most of the figure's time."""
    keys = [c for c in predictions.columns if c not in ("vae_seed", "probability")]
    return predictions.groupby(keys, dropna=False, sort=False)["probability"].mean().reset_index()
