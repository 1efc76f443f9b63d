"""Cross-validation folds over instances, stratified by class."""

from __future__ import annotations

import logging

import pandas as pd

from udm.core.seeds import rng
from udm.data.fold_count import check_n_folds

log = logging.getLogger(__name__)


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
