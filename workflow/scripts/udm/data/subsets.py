"""Training-fraction subsets for the low-resource experiments.

For a fold and a fraction f, the fold's *training* images and *training*
descriptions are each subsampled at rate f, stratified by class: every class keeps
round(f * n) of its items and at least one where it has any.  Images do not depend
on the language; descriptions are drawn per language.  The test fold is never
touched.  Concepts and negatives are then recomputed from what is kept, and the
word classifiers train on the kept images; the VAEs see every training-fold image
whatever the fraction (`vae.pretrain_on: all_training`, the paper's protocol),
or only the kept ones with `vae.pretrain_on: labelled`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd

from udm.core.errors import InputError
from udm.core.seeds import rng
from udm.core.vocab import TrainingFraction


def _stratified_keep(items: pd.DataFrame, id_column: str, fraction: float, *seed_parts: object) -> np.ndarray:
    if fraction >= 1.0:
        return np.sort(items[id_column].to_numpy())
    kept = []
    for cls, group in items.sort_values(id_column).groupby("class", sort=True):
        ids = group[id_column].to_numpy()
        n_keep = min(len(ids), max(1, int(round(fraction * len(ids)))))
        pick = rng(*seed_parts, cls).choice(len(ids), size=n_keep, replace=False)
        kept.append(ids[np.sort(pick)])
    return np.sort(np.concatenate(kept)) if kept else np.array([], dtype=object)


def training_images(images: pd.DataFrame, folds: pd.DataFrame, fold: int, fraction: float, seed: int) -> np.ndarray:
    """Image ids used for training in `fold` at `fraction` (sorted)."""
    return _training_images(_with_folds(images, folds), fold, fraction, seed)


def _with_folds(images: pd.DataFrame, folds: pd.DataFrame) -> pd.DataFrame:
    return images.merge(folds[["instance_id", "class", "fold"]], on="instance_id")


def _training_images(merged: pd.DataFrame, fold: int, fraction: float, seed: int) -> np.ndarray:
    train = merged[merged["fold"] != fold]
    return _stratified_keep(
        train, "image_id", fraction, seed, "subset-images", fold, TrainingFraction.of(fraction).path
    )


def training_descriptions(
    descriptions: pd.DataFrame, folds: pd.DataFrame, fold: int, fraction: float, seed: int
) -> np.ndarray:
    """Description ids (of one language's table) used for training in `fold` at `fraction`."""
    train = descriptions.merge(folds[["instance_id", "class", "fold"]], on="instance_id")
    train = train[train["fold"] != fold]
    language = str(train["language"].iloc[0]) if "language" in train and len(train) else ""
    return _stratified_keep(
        train,
        "description_id",
        fraction,
        seed,
        "subset-descriptions",
        language,
        fold,
        TrainingFraction.of(fraction).path,
    )


def fold_training_images(
    images: pd.DataFrame, folds: pd.DataFrame, fraction: float, seed: int
) -> dict[int, np.ndarray]:
    """Per fold, the training image ids kept at `fraction`."""
    merged = _with_folds(images, folds)
    return {int(k): _training_images(merged, int(k), fraction, seed) for k in sorted(folds["fold"].unique())}


def job_folds(train_ids: dict, fold: int | None, folds_file) -> dict:
    """A job's folds of `fold_training_images`: every fold, or a fold job's one
    (`scale_out.fold_jobs`; a fold's ids do not depend on the others)."""
    if fold is None:
        return train_ids
    if fold not in train_ids:
        raise InputError(folds_file, f"no fold {fold} (folds {sorted(train_ids)})")
    return {fold: train_ids[fold]}


def at_fraction(df: pd.DataFrame, fraction: float) -> pd.DataFrame:
    """The rows of a labels or negatives artifact at one training fraction,
    without the fraction column."""
    return by_fraction(df)(fraction)


def by_fraction(df: pd.DataFrame) -> Callable[[float], pd.DataFrame]:
    """`at_fraction` of a labels or negatives artifact for each fraction asked,
    the table grouped by fraction once instead of scanned once per fraction."""
    parts = df.groupby("fraction", sort=False).indices
    empty = df.iloc[:0].drop(columns="fraction")

    def at(fraction: float) -> pd.DataFrame:
        found = [pos for value, pos in parts.items() if np.isclose(float(value), fraction)]
        if not found:
            return empty.reset_index(drop=True)
        pos = np.sort(np.concatenate(found))
        return df.iloc[pos].drop(columns="fraction").reset_index(drop=True)

    return at
