"""Training-fraction subsets: stratified by class, seeded, test fold untouched."""

import numpy as np
import pandas as pd
import pytest

from udm.core.seeds import rng
from udm.core.vocab import TrainingFraction
from udm.data.subsets import fold_training_images, training_images


def _dataset(n_classes: int = 5, seed: int = 0) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Classes of 1-7 instances over 3 folds, 1-4 images each, ids shuffled."""
    g = np.random.default_rng(seed)
    instances, images = [], []
    for c in range(n_classes):
        for i in range(int(g.integers(1, 8))):
            instance = f"cls{c}_{i}"
            instances.append({"instance_id": instance, "class": f"cls{c}", "fold": int(g.integers(0, 3))})
            images += [{"image_id": f"{instance}_1_{k}", "instance_id": instance} for k in range(int(g.integers(1, 5)))]
    folds = pd.DataFrame(instances).astype({"instance_id": "str", "class": "str", "fold": "int16"})
    images = pd.DataFrame(images).astype("str").sample(frac=1, random_state=seed).reset_index(drop=True)
    return images, folds


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("fraction", [0.1, 0.3, 0.5, 0.7])
def test_each_class_keeps_its_seeded_share_of_the_training_images(seed, fraction):
    images, folds = _dataset(seed=seed)
    kept = fold_training_images(images, folds, fraction, seed=11)
    merged = images.merge(folds, on="instance_id")
    for fold, ids in kept.items():
        assert list(ids) == sorted(ids)
        train = merged[merged["fold"] != fold]
        assert set(ids) <= set(train["image_id"])  # nothing of the test fold
        np.testing.assert_array_equal(ids, training_images(images, folds, fold, fraction, seed=11))
        # the documented rule, class by class in sorted order
        expected = []
        for cls in sorted(train["class"].unique()):
            class_ids = np.sort(train.loc[train["class"] == cls, "image_id"].to_numpy())
            n_keep = min(len(class_ids), max(1, round(fraction * len(class_ids))))
            pick = rng(11, "subset-images", fold, TrainingFraction.of(fraction).path, cls).choice(
                len(class_ids), size=n_keep, replace=False
            )
            expected += list(class_ids[np.sort(pick)])
        assert list(ids) == sorted(expected)


def test_the_full_fraction_keeps_every_training_image():
    images, folds = _dataset()
    merged = images.merge(folds, on="instance_id")
    for fold, ids in fold_training_images(images, folds, 1.0, seed=3).items():
        assert list(ids) == sorted(merged.loc[merged["fold"] != fold, "image_id"])
