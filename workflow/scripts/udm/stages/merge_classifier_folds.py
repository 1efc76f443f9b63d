"""Rule merge_classifier_folds: the fold jobs' predictions, summaries,
classifiers and standardization of one feature set joined into the feature
set's four tables, the files the evaluation, calibration, studies and figures
read (byte for byte those one job of every fold writes)."""

from __future__ import annotations

import logging

from udm.core.artifacts import as_paths, read_arrow, write_table
from udm.core.vocab import TrainingFraction
from udm.models.training.merge import merge_by_fraction, merge_fold_predictions

log = logging.getLogger(__name__)

# output name -> artifact
ARTIFACTS = {
    "summary": "classifier_summary",
    "classifiers": "classifiers",
    "standardization": "standardization",
}


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    # the fold files in fold order
    tables = [read_arrow(p, "predictions") for p in as_paths(inputs["predictions"])]
    write_table(merge_fold_predictions(tables), outputs["predictions"], "predictions")
    fractions = [TrainingFraction.parse(pct).value for pct in params["pcts"]]
    for name, artifact in ARTIFACTS.items():
        tables = [read_arrow(p, artifact) for p in as_paths(inputs[name])]
        write_table(merge_by_fraction(tables, artifact, fractions), outputs[name], artifact)
    log.info("%d folds, training fractions %s", len(tables), ", ".join(params["pcts"]))
