"""Cross-validation folds: stratified by class, seeded, and coping with classes
smaller than the fold count (the public 300-object set has classes of 3)."""

from __future__ import annotations

import logging

import pandas as pd
import pytest

from udm.core.errors import InputError
from udm.data.folds import assign_folds


def instances(sizes: dict[str, int]) -> pd.DataFrame:
    rows = [(f"{c}_{i}", c) for c, n in sizes.items() for i in range(1, n + 1)]
    return pd.DataFrame(rows, columns=["instance_id", "class"])


def test_four_instances_per_class_one_per_fold():
    folds = assign_folds(instances({"apple": 4, "bowl": 4, "cap": 4}), 4, seed=1)
    assert (folds.groupby("class")["fold"].nunique() == 4).all()
    assert folds.equals(assign_folds(instances({"apple": 4, "bowl": 4, "cap": 4}), 4, seed=1))


def test_small_classes_go_to_distinct_folds_with_a_warning(caplog):
    sizes = {"apple": 4, "binder": 3, "camera": 3, "mug": 5, "peach": 1}
    with caplog.at_level(logging.WARNING):
        folds = assign_folds(instances(sizes), 4, seed=7)
    per_class = folds.groupby("class")["fold"]
    assert (per_class.nunique() == pd.Series(sizes).clip(upper=4).sort_index()).all()
    assert sorted(folds["fold"].unique()) == [0, 1, 2, 3]
    warning = " ".join(r.getMessage() for r in caplog.records)
    assert "binder (3)" in warning and "camera (3)" in warning and "peach (1)" in warning
    assert "apple" not in warning


def test_a_fold_without_instances_is_an_error():
    with pytest.raises(InputError, match=r"cv.n_folds=4 is too large .*3 instances.*needs at least 4 instances"):
        assign_folds(instances({"apple": 1, "binder": 1, "camera": 1}), 4, seed=0)


def test_folds_of_fewer_than_two_instances_are_an_error_naming_the_largest_value():
    """8 instances: 4 folds of 2 work, 5 folds would leave folds of one."""
    assert len(assign_folds(instances({"apple": 4, "binder": 4}), 4, seed=0)) == 8
    with pytest.raises(InputError, match=r"cv.n_folds=5 is too large .*8 instances.*largest workable value is 4"):
        assign_folds(instances({"apple": 4, "binder": 4}), 5, seed=0)
