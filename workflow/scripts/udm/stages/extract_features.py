"""Rule extract_features: one base feature set (kernel, cnn or the dataset's
external table) -> one row per image, group-prefixed float32 columns."""

from __future__ import annotations

import logging

from udm.core.artifacts import read_metadata, read_table, write_table
from udm.core.errors import InputError
from udm.features.combine import check_not_constant

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    base = wildcards["base"]
    images = read_table(inputs["images"], "images")
    if base == "external":
        table = read_table(inputs["feature_table"], "feature_table")
        groups = read_metadata(inputs["feature_table"]).get("groups", {})
        if not groups:
            raise InputError(
                inputs["feature_table"], "the dataset has no external feature table (set datasets.<name>.features)"
            )
    else:  # kernel or cnn (the wildcard constraint)
        from udm.features.extract import extract_base_features

        table, groups = extract_base_features(images, base, params["options"], threads=threads)
    log.info("%s features: %d images, groups %s", base, len(table), groups)
    check_not_constant(table, outputs["table"])
    write_table(table, outputs["table"], "feature_table", metadata={"groups": groups})
