"""Rule prepare_dataset: generate the synthetic dataset or ingest a real one
from files, into the same tables; then assign cross-validation folds."""

from __future__ import annotations

import json
import logging

from udm.core.artifacts import write_table, write_text_atomic
from udm.data.folds import assign_folds
from udm.data.prepare import DATASET_TABLES, dataset_summary, load_source, summary_lines

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    tables = load_source(params["spec"], params["seed"], params["image_dir"])
    n_folds = params["n_folds"]
    folds = assign_folds(tables["instances"], n_folds, params["seed"])
    counts = {name: len(tables[name]) for name in DATASET_TABLES}
    log.info("dataset tables: %s; %d folds", counts, n_folds)
    summary = dataset_summary(tables, params["spec"], n_folds)
    for line in summary_lines(summary):
        log.info("%s", line)
    write_text_atomic(json.dumps(summary, indent=2, sort_keys=True) + "\n", outputs["summary"])
    for name in DATASET_TABLES:
        write_table(tables[name], outputs[name], name)
    write_table(folds, outputs["folds"], "folds", metadata={"n_folds": n_folds})
    write_table(
        tables["feature_table"],
        outputs["feature_table"],
        "feature_table",
        metadata={"groups": tables.get("feature_groups", {})},
    )
