"""Not a rule: the input tables that the three classifier-training stages
(train_classifiers, cross_validate_final_models, train_final_models) read
alike. One reader, so that the experiments' classifiers, the final models and
their calibration's cross-validation see their features, images, categories,
labels and negatives read and prepared the same way."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from udm.core.artifacts import as_paths, read_feature_tables, read_table

if TYPE_CHECKING:
    import pandas as pd


@dataclass
class ClassifierTables:
    """`features` (every feature set of the job combined) and their column
    `groups`, `images`, the concept `categories` (normalized as the tokens
    are), and `labels` / `negatives` per language (the file's stem)."""

    features: pd.DataFrame
    groups: dict[str, int]
    images: pd.DataFrame
    categories: pd.DataFrame
    labels: dict[str, pd.DataFrame]
    negatives: dict[str, pd.DataFrame]


def read_classifier_tables(inputs, stem: bool) -> ClassifierTables:
    """A job's ``features``, ``images``, ``categories``, ``labels`` and
    ``negatives`` inputs; `stem`: the config's ``tokenize.stem``."""
    from udm.features.combine import combine_feature_tables
    from udm.text.tokenize import normalize_categories

    paths = as_paths(inputs["features"])
    features, groups = combine_feature_tables(read_feature_tables(paths), names=paths)
    images = read_table(inputs["images"], "images")
    categories = normalize_categories(read_table(inputs["categories"], "concept_categories"), stem)
    labels = {Path(p).stem: read_table(p, "labels") for p in as_paths(inputs["labels"])}
    negatives = {Path(p).stem: read_table(p, "negatives") for p in as_paths(inputs["negatives"])}
    return ClassifierTables(features, groups, images, categories, labels, negatives)
