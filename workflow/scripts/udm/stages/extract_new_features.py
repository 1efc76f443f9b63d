"""Rule extract_new_features: one shard of the new images of config `predict`
(their table sorted by image_id, the rows the shard's name gives): each file
checked as the dataset stage checks it, then the prediction's feature set
extracted as the training images' was. Rule predict_words joins the shards."""

from __future__ import annotations

import logging

from udm.core.artifacts import read_table, write_table
from udm.core.shards import shard_rows
from udm.core.vocab import feature_set_bases

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.data.ingest.images import assign_views
    from udm.data.new_objects import check_new_images, find_new_images, require_depth
    from udm.features.combine import combine_feature_tables
    from udm.features.extract import extract_base_features

    spec, fs = params["predict"], params["predict"]["feature_set"]
    bases = feature_set_bases(fs)
    # views are numbered over every image of an instance; only the shard's files are read
    images = assign_views(find_new_images(spec)).iloc[shard_rows(wildcards["shard"])]
    check_new_images(images, spec)
    trained_with_depth = bool(read_table(inputs["train_images"], "images")["depth_path"].notna().any())
    require_depth(images, trained_with_depth, fs)
    tables = [extract_base_features(images, base, params["features"][base], threads=threads) for base in bases]
    features, groups = combine_feature_tables(tables, names=bases)
    log.info("%s features of new images, shard %s: %d images", fs, wildcards["shard"], len(features))
    write_table(features, outputs["table"], "feature_table", metadata={"groups": groups})
