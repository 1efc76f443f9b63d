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
    elif base == "kernel":
        from udm.features.kernel import extract_kernel_features

        table, groups = extract_kernel_features(images, params=params["options"], threads=threads)
    elif base == "cnn":
        from udm.features.cnn import extract_cnn_features

        table, groups = extract_cnn_features(images, batch_size=params["options"]["batch_size"], threads=threads)
    else:  # the wildcard constraint makes this unreachable
        raise ValueError(base)
    log.info("%s features: %d images, groups %s", base, len(table), groups)
    check_not_constant(table, outputs["table"])
    write_table(table, outputs["table"], "feature_table", metadata={"groups": groups})
