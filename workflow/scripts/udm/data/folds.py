"""Cross-validation folds over instances, stratified by class."""

from __future__ import annotations

import logging

import pandas as pd

from udm.core.errors import InputError
from udm.core.seeds import rng

log = logging.getLogger(__name__)

# a fold's test instances must be able to hold a positive and a negative of a concept
MIN_TEST_INSTANCES = 2


def max_folds(n_instances: int) -> int:
    """The most folds that leave every fold at least MIN_TEST_INSTANCES test
    instances: `assign_folds` deals instances round-robin, so fold sizes differ
    by at most one and the smallest holds n_instances // n_folds."""
    return n_instances // MIN_TEST_INSTANCES


def check_n_folds(n_folds: int, n_instances: int, what: str) -> None:
    """cv.n_folds against a dataset's instance count, before any training: with
    fewer than two test instances in a fold no (concept, fold) has both test
    positives and negatives, and evaluation would have nothing to score."""
    if n_folds < 2:
        raise InputError(None, f"cv.n_folds must be at least 2, got {n_folds}")
    largest = max_folds(n_instances)
    if n_folds > largest:
        fix = f"the largest workable value is {largest}" if largest >= 2 else "the dataset needs at least 4 instances"
        raise InputError(
            None,
            f"cv.n_folds={n_folds} is too large for {what} ({n_instances} instances): some folds would hold fewer "
            f"than {MIN_TEST_INSTANCES} test instances, so no concept could have test positives and negatives "
            f"there; {fix}",
            "cv.n_folds",
        )


def assign_folds(instances: pd.DataFrame, n_folds: int, seed: int) -> pd.DataFrame:
    """Give every instance a fold in ``0..n_folds-1``.

    Within each class the instances are shuffled (seeded) and dealt round-robin,
    starting at a class-specific offset so that fold sizes stay balanced when
    classes have more instances than folds.  All images and descriptions of an
    instance follow it into its fold.  A class with fewer instances than folds
    (the public 300-object set has classes of 3 for 4 folds) still has its
    instances in distinct folds; it has no test instance in some folds, and a
    warning lists such classes.  Only a split that leaves a fold fewer than two
    test instances is an error (`check_n_folds`).
    """
    check_n_folds(n_folds, len(instances), "the dataset")
    sizes = instances.groupby("class", sort=True)["instance_id"].count()
    too_small = sizes[sizes < n_folds]
    if len(too_small):
        listed = ", ".join(f"{c} ({n})" for c, n in too_small.items())
        log.warning(
            "cv.n_folds=%d: %d class(es) have fewer instances than folds and no test instance in some folds: %s",
            n_folds,
            len(too_small),
            listed,
        )
    rows = []
    offset = 0
    for cls, group in instances.sort_values("instance_id").groupby("class", sort=True):
        ids = group["instance_id"].to_numpy()
        order = rng(seed, "folds", cls).permutation(len(ids))
        for rank, idx in enumerate(order):
            rows.append((ids[idx], cls, int((rank + offset) % n_folds)))
        offset += len(ids)
    out = pd.DataFrame(rows, columns=["instance_id", "class", "fold"])
    out["fold"] = out["fold"].astype("int16")
    return out.sort_values("instance_id").reset_index(drop=True)
