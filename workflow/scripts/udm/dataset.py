"""The dataset stage: one set of artifacts whatever the source."""

from __future__ import annotations

import logging

import pandas as pd

from .artifacts import write_table
from .folds import assign_folds

log = logging.getLogger(__name__)

DATASET_ARTIFACTS = ("instances", "images", "descriptions", "ground_truth", "concept_categories")


def load_source(spec: dict, seed: int, image_dir: str, base_dir: str = ".") -> dict:
    """Tables of the dataset from its source (synthetic generator or files)."""
    languages = list(spec["languages"])
    if spec["source"] == "synthetic":
        from .synthetic import generate_synthetic

        tables = generate_synthetic(spec.get("synthetic", {}), languages, seed, image_dir)
    else:
        from .ingest import ingest_dataset

        tables = ingest_dataset(spec, languages, base_dir=base_dir)
    if "feature_table" not in tables:  # no external feature table: an empty one
        empty = pd.Series([], dtype="str")
        tables["feature_table"] = pd.DataFrame({"image_id": empty, "instance_id": empty})
        tables["feature_groups"] = {}
    return tables


def prepare_dataset(*, spec: dict, n_folds: int, seed: int, image_dir: str, outputs: dict[str, str]) -> None:
    tables = load_source(spec, seed, image_dir)
    folds = assign_folds(tables["instances"], n_folds, seed)
    counts = {name: len(tables[name]) for name in DATASET_ARTIFACTS}
    log.info("dataset tables: %s; %d folds", counts, n_folds)
    for name in DATASET_ARTIFACTS:
        write_table(tables[name], outputs[name], name)
    write_table(folds, outputs["folds"], "folds", metadata={"n_folds": n_folds})
    write_table(tables["feature_table"], outputs["feature_table"], "feature_table",
                metadata={"groups": tables.get("feature_groups", {})})
