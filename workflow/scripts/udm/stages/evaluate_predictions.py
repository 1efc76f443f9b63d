"""Rule evaluate_predictions: the paper's protocol on every prediction of a
dataset - per concept and fold, trials of distinct test images, F1 per trial."""

from __future__ import annotations

import logging
from pathlib import Path

import pandas as pd

from udm.core.artifacts import as_paths, read_arrow_files, read_table, write_table
from udm.text.labels import test_labels

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.evaluation.protocol import evaluate

    # Arrow, not pandas: the evaluation codes the rows without making millions of
    # Python strings, and each row group's image ids are read once
    predictions = read_arrow_files(as_paths(inputs["predictions"]), "predictions", dictionaries=["image_id"])
    summary = pd.concat([read_table(p, "classifier_summary") for p in as_paths(inputs["summaries"])], ignore_index=True)
    images = read_table(inputs["images"], "images")
    labels = {Path(p).stem: test_labels(read_table(p, "labels")) for p in as_paths(inputs["labels"])}
    ev = params["evaluation"]
    trials, scores, skipped = evaluate(
        predictions,
        labels,
        images,
        summary,
        dataset=params["sampling_dataset"],
        seed=params["seed"],
        n_trials=ev["n_trials"],
        positives=tuple(ev["positives"]),
        negatives=tuple(ev["negatives"]),
        threshold=ev["threshold"],
    )
    log.info("%d trial rows, %d score rows, %d (concept, fold) skipped", len(trials), len(scores), len(skipped))
    write_table(trials, outputs["trials"], "trials")
    write_table(scores, outputs["scores"], "scores")
    write_table(skipped, outputs["skipped"], "skipped")
