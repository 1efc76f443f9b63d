"""Final word classifiers: one per (language, concept, method) on every
instance of a dataset, the deployable model set that `predict` applies.

The fold driver's classifiers (`udm.models.training.driver`: the same
training sets from labels and negatives, standardization, solver and
settings) on one fold, ``FINAL_FOLD``, whose training images are all images
with labels and whose test images are none; UDM reads the embedding of VAEs
trained on all images. Nothing is scored here.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from udm.core.deploy import FINAL_FOLD
from udm.core.errors import InputError
from udm.models.methods import interface as mth
from udm.models.training.driver import TrainingRequest, train
from udm.models.training.folds import FoldImages


def final_fold(features: pd.DataFrame, images: pd.DataFrame, labels: Mapping[str, pd.DataFrame]) -> FoldImages:
    """Every image with features whose instance has labels, for training; no test image."""
    labelled = set().union(*(set(lab["instance_id"].astype(str)) for lab in labels.values())) if labels else set()
    inst_of = dict(zip(images["image_id"].astype(str), images["instance_id"].astype(str)))
    ids = features["image_id"].astype(str)
    train_ids = np.sort(np.array([i for i in ids if inst_of.get(i) in labelled], dtype=str))
    if len(train_ids) == 0:
        raise InputError(None, "no image with features belongs to a described instance")
    return FoldImages(train_ids, np.array([], dtype=str))


def train_final_classifiers(
    *,
    features: pd.DataFrame,
    groups: Mapping[str, int],
    embeddings: Mapping[int, pd.DataFrame],
    images: pd.DataFrame,
    labels: Mapping[str, pd.DataFrame],
    negatives: Mapping[str, pd.DataFrame],
    categories: pd.DataFrame,
    settings: Sequence[Mapping],
    params: Mapping,
    feature_set: str,
    threads: int = 1,
    vae_subset: str | None = None,
    methods: Mapping[str, mth.Method] | None = None,
    seed: int = 0,
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """(classifiers, standardization, summary) of the final models.

    `labels` / `negatives` are per language, with fold ``FINAL_FOLD`` (see
    `udm.text.final_labels`); `embeddings` per latent size, fold ``FINAL_FOLD``,
    one or more VAE seeds. The rest as for `udm.models.training.driver.TrainingRequest`."""
    result = train(
        TrainingRequest(
            features=features,
            groups=groups,
            embeddings=embeddings,
            images=images,
            labels=labels,
            negatives=negatives,
            categories=categories,
            folds={FINAL_FOLD: final_fold(features, images, labels)},
            settings=settings,
            params=params,
            feature_set=feature_set,
            fraction=1.0,
            threads=threads,
            vae_subset=vae_subset,
            methods=methods,
            seed=seed,
        )
    )
    return result.classifiers, result.standardization, result.summary
