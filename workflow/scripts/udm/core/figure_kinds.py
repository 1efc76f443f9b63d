"""The figure kinds an experiment can draw, in one place: each kind's name, its
title in the HTML report and the inputs its plot reads.

The config schema's enum (experiment `figures`) lists the same names in the same
order (a test holds them together: the schema is YAML and cannot import this),
the rules build a figure job's inputs from `reads`, and each kind's plot
function is registered under its name in `udm.report.experiment_figures`.
Adding a figure kind: one entry here, the name in the schema enum, one plot
function.
"""

from __future__ import annotations

from dataclasses import dataclass

# what a figure job can read: the metrics' per-concept scores, the test
# predictions (with the test labels, images and instances they are shown by),
# the VAEs' training losses
INPUTS = ("scores", "predictions", "losses")


@dataclass(frozen=True)
class FigureKind:
    name: str
    title: str  # the HTML report's label
    reads: tuple[str, ...] = ("scores",)  # of INPUTS


FIGURE_KINDS: dict[str, FigureKind] = {
    k.name: k
    for k in (
        FigureKind("f1_vs_labelled_examples", "F1 per concept vs labelled training examples"),
        FigureKind("f1_by_category", "F1 per concept by category"),
        FigureKind("probability_matrix", "classifier probabilities on held-out objects", ("scores", "predictions")),
        FigureKind("vae_loss", "VAE training loss per epoch", ("losses",)),
        FigureKind("low_resource_curves", "learning curves: mean F1 vs training fraction"),
        FigureKind("f1_vs_annotation_frequency", "F1 per concept vs annotation frequency"),
    )
}
