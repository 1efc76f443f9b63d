"""The dataset's tables from its source (synthetic generator or files), one set
of tables whatever the source."""

from __future__ import annotations

import pandas as pd

# the tables every source yields, one artifact each
DATASET_TABLES = ("instances", "images", "descriptions", "ground_truth", "concept_categories")


def load_source(spec: dict, seed: int, image_dir: str, base_dir: str = ".") -> dict:
    """Tables of the dataset from its source (synthetic generator or files)."""
    languages = list(spec["languages"])
    if spec["source"] == "synthetic":
        from udm.data.synthetic.generate import generate_synthetic

        tables = generate_synthetic(spec.get("synthetic", {}), languages, seed, image_dir)
    else:
        from udm.data.ingest.assemble import ingest_dataset

        tables = ingest_dataset(spec, languages, base_dir=base_dir)
    if "feature_table" not in tables:  # no external feature table: an empty one
        empty = pd.Series([], dtype="str")
        tables["feature_table"] = pd.DataFrame({"image_id": empty, "instance_id": empty})
        tables["feature_groups"] = {}
    return tables
