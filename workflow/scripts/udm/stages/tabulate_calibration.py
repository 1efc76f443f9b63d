"""Rule tabulate_calibration: the final models' calibration on held-out folds
as a table (expected calibration error and Brier score before and after, per
feature set, language and method) and the reliability figure."""

from __future__ import annotations

import pandas as pd

from udm.core.artifacts import as_paths, read_table


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.report.calibration_figure import plot_reliability
    from udm.report.tables import write_csv_md

    scores = pd.concat([read_table(p, "calibration_scores") for p in as_paths(inputs["scores"])], ignore_index=True)
    bins = pd.concat([read_table(p, "calibration_bins") for p in as_paths(inputs["bins"])], ignore_index=True)
    columns = ["features", "language", "method", "latent_dim", "n_concepts", "share_pooled"]
    columns += ["n_predictions", "ece_raw", "ece_calibrated", "brier_raw", "brier_calibrated"]
    table = scores[columns].sort_values(["features", "language", "method"], kind="mergesort")
    notes = [
        "Each final classifier's map raw -> calibrated probability is fit on the out-of-fold probabilities of a "
        "cross-validation of its own setting and label rule (models.labels, models.calibration; full data); here "
        "each fold is calibrated by maps fit on the other folds only, so no prediction is scored by a map that saw it.",
        "ECE: expected calibration error over 10 equal-width bins; n_predictions counts the held-out (concept, "
        "test image) pairs (UDM's VAE seeds weigh 1/seeds each); share_pooled: the concept-folds with too few "
        "out-of-fold positives or negatives, calibrated by the map pooled over the method's concepts.",
    ]
    write_csv_md(
        table, outputs["csv"], outputs["md"], f"Calibration of the final models ({wildcards['dataset']})", notes
    )
    title = f"{wildcards['dataset']}: reliability of the final models' probabilities on held-out folds"
    plot_reliability(bins, scores, outputs["png"], outputs["pdf"], title=title)
