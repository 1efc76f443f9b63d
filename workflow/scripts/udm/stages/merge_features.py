"""Rule merge_features: a base feature set's shards (rule extract_features),
joined in row order into the one table of every image."""

from __future__ import annotations

import logging

import pandas as pd

from udm.core.artifacts import read_metadata, read_table, write_table
from udm.features.combine import check_not_constant

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    shards = list(inputs["shards"])
    groups = read_metadata(shards[0]).get("groups", {})
    # each shard is sorted by image_id and holds the rows after the previous one's
    table = pd.concat([read_table(path, "feature_table") for path in shards], ignore_index=True)
    log.info("%s features: %d images from %d shard(s), groups %s", wildcards["base"], len(table), len(shards), groups)
    check_not_constant(table, outputs["table"])
    write_table(table, outputs["table"], "feature_table", metadata={"groups": groups})
