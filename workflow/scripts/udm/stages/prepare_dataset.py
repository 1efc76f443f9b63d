"""Rule prepare_dataset: generate the synthetic dataset or ingest a real one
from files, into the same tables; then assign cross-validation folds."""

from __future__ import annotations

import logging

from udm.core.artifacts import write_table
from udm.data.folds import assign_folds
from udm.data.prepare import DATASET_TABLES, load_source

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    tables = load_source(params["spec"], params["seed"], params["image_dir"])
    n_folds = params["n_folds"]
    folds = assign_folds(tables["instances"], n_folds, params["seed"])
    counts = {name: len(tables[name]) for name in DATASET_TABLES}
    log.info("dataset tables: %s; %d folds", counts, n_folds)
    for name in DATASET_TABLES:
        write_table(tables[name], outputs[name], name)
    write_table(folds, outputs["folds"], "folds", metadata={"n_folds": n_folds})
    write_table(
        tables["feature_table"],
        outputs["feature_table"],
        "feature_table",
        metadata={"groups": tables.get("feature_groups", {})},
    )
