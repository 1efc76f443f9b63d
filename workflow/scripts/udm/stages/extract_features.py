"""Rule extract_features: one shard of a base feature set (kernel, cnn or the
dataset's external table) -> one row per image of the shard, group-prefixed
float32 columns. Rule merge_features joins the shards."""

from __future__ import annotations

import logging

from udm.core.artifacts import read_metadata, read_table, write_table
from udm.core.errors import InputError
from udm.core.shards import shard_rows

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    base, rows = wildcards["base"], shard_rows(wildcards["shard"])
    # read for every base: a broken images table stops the features stage, naming it
    images = read_table(inputs["images"], "images")
    if base == "external":
        groups = read_metadata(inputs["feature_table"]).get("groups", {})
        if not groups:
            raise InputError(
                inputs["feature_table"], "the dataset has no external feature table (set datasets.<name>.features)"
            )
        table = read_table(inputs["feature_table"], "feature_table").iloc[rows]
    else:  # kernel or cnn (the wildcard constraint)
        from udm.features.extract import extract_base_features

        # the shard's rows of the table sorted as the extractors sort it: only their images are read
        images = images.sort_values("image_id", kind="mergesort").iloc[rows]
        table, groups = extract_base_features(images, base, params["options"], threads=threads)
    log.info("%s features, shard %s: %d images, groups %s", base, wildcards["shard"], len(table), groups)
    write_table(table, outputs["table"], "feature_table", metadata={"groups": groups})
