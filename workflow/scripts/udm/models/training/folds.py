"""The images a fold driver trains and scores on: per fold, its training ids
and its test ids (empty for the final models, which hold nothing out)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from udm.core.errors import InputError
from udm.models.training.views import source_name


@dataclass(frozen=True)
class FoldImages:
    """One fold's image ids: `train` (sorted) and `test` (sorted; may be empty)."""

    train: np.ndarray
    test: np.ndarray


def cross_validation_folds(
    images: pd.DataFrame,
    folds: pd.DataFrame,
    train_image_ids: Mapping[int, np.ndarray],
    sources: Mapping[str, str] | None = None,
) -> dict[int, FoldImages]:
    """Per fold of `train_image_ids`: its training images and every image of the
    fold's own instances (`folds`) as its test images. A training image must
    be in `images` and not of the test fold; neither side may be empty."""
    inst_of = dict(zip(images["image_id"].astype(str), images["instance_id"].astype(str)))
    fold_of = dict(zip(folds["instance_id"].astype(str), folds["fold"].astype(int)))
    out = {}
    for fold in sorted(int(f) for f in train_image_ids):
        train_ids = np.sort(np.asarray(train_image_ids[fold], dtype=str))
        unknown = [i for i in train_ids if i not in inst_of]
        if unknown:
            raise InputError(
                source_name(sources, "images"), f"fold {fold}: training image '{unknown[0]}' is not in the images table"
            )
        leaked = [i for i in train_ids if fold_of.get(inst_of[i]) == fold]
        if leaked:
            raise InputError(None, f"fold {fold}: training image '{leaked[0]}' belongs to the test fold")
        test_ids = np.sort(np.array([i for i, inst in inst_of.items() if fold_of.get(inst) == fold], dtype=str))
        if len(train_ids) == 0 or len(test_ids) == 0:
            raise InputError(None, f"fold {fold}: {len(train_ids)} training and {len(test_ids)} test images")
        out[fold] = FoldImages(train_ids, test_ids)
    return out
