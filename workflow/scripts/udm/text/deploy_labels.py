"""The deployed models' label rule (config ``models.labels``).

The experiments label an object positive for a word when ``labels.min_mentions``
of its descriptions use it (the paper's rule: one). The final models are a
product, not a reproduction, and may have a rule of their own: with
``models.labels.min_share`` set, an object is positive for a word when at
least that share of its descriptions use it, and a negative candidate when none
does. In between (some use it, fewer than the share), ``below_share`` decides:
``excluded`` leaves the object out of the word's training (-1); ``negative``
makes it a negative candidate, so a word's classifier also learns from the
objects it is only sometimes said of (a cuboid that a few people call a cube).
A word is a concept when at least ``labels.min_positive_instances`` objects are
positive under the rule.

The same rule labels the cross-validation's instances where the final
models' calibration reads them, so a map is fit to the labels the final
models learn.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from udm.core.errors import InputError

# a share is compared as a count: n >= min_share * n_descriptions, less this much
# (so 0.3 of 10 descriptions is 3, not 3.0000000000000004)
_TOLERANCE = 1e-9


def description_counts(tokens: pd.DataFrame) -> pd.Series:
    """Per instance: how many descriptions it has (a tokens artifact's rows)."""
    return tokens.groupby("instance_id")["description_id"].nunique()


BELOW_SHARE = ("excluded", "negative")


def share_labels(
    labels: pd.DataFrame, n_descriptions: pd.Series, min_share: float, below_share: str = "excluded"
) -> pd.DataFrame:
    """`labels` (a labels artifact's rows, with ``n_mentions``) relabelled by
    the share rule; an instance missing from `n_descriptions` keeps no row.
    `below_share`: the label of an instance some but too few of whose
    descriptions use the word (-1 ``excluded``, 0 ``negative``)."""
    if below_share not in BELOW_SHARE:
        raise ValueError(f"below_share {below_share!r}: expected one of {', '.join(BELOW_SHARE)}")
    n = labels["instance_id"].astype(str).map(n_descriptions.rename(index=str))
    out = labels[n.notna().to_numpy()].copy()
    n = n[n.notna()].to_numpy(np.float64)
    mentions = out["n_mentions"].to_numpy(np.float64)
    positive = mentions >= min_share * n - _TOLERANCE
    between = -1 if below_share == "excluded" else 0
    out["label"] = np.where(positive & (mentions > 0), 1, np.where(mentions == 0, 0, between)).astype("int8")
    return out.reset_index(drop=True)


def deployed_labels(
    labels: pd.DataFrame,
    tokens: pd.DataFrame,
    *,
    min_share: float | None,
    min_positive_instances: int,
    below_share: str = "excluded",
) -> pd.DataFrame:
    """The final models' labels: `labels` (built on every instance with one
    mention as the positive rule, so every candidate concept is there) under
    the share rule, keeping the concepts with at least
    `min_positive_instances` positive training instances. ``min_share`` None:
    `labels` unchanged (the experiments' rule)."""
    if min_share is None:
        return labels
    out = share_labels(labels, description_counts(tokens), min_share, below_share)
    train = out[out["split"] == "train"] if "split" in out.columns else out
    n_pos = (train["label"] == 1).groupby(train["concept"]).sum()
    concepts = n_pos[n_pos >= min_positive_instances].index
    if len(concepts) == 0:
        best = n_pos.sort_values(ascending=False).head(3)
        raise InputError(
            None,
            f"models.labels.min_share {min_share}: no word is positive for {min_positive_instances} objects "
            f"(labels.min_positive_instances); most: {', '.join(f'{w} {k}' for w, k in best.items()) or 'none'}",
        )
    return out[out["concept"].isin(concepts)].reset_index(drop=True)


def label_params(experiment_labels: dict, deploy_labels: dict) -> dict:
    """The experiments' label parameters the final labels are built with
    before the deployed rule: one mention marks a candidate under a share rule."""
    if deploy_labels.get("min_share") is None:
        return dict(experiment_labels)
    return {**experiment_labels, "min_mentions": 1}
