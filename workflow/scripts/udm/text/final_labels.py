"""Concept labels and negatives on every instance of a dataset, for the final
models (no held-out fold).

The same rules as per fold (`udm.text.labels`, `udm.text.negatives`), with every
described instance on the training side: a token is a concept when at least
`min_positive_instances` instances are positive and one is a negative
candidate; PV-DM is trained on every instance's descriptions. Rows carry
``fold = FINAL_FOLD``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from udm.core.deploy import FINAL_FOLD
from udm.core.errors import InputError
from udm.core.seeds import derive_seed
from udm.text.deploy_labels import deployed_labels
from udm.text.deploy_labels import label_params as rule_params
from udm.text.labels import build_fold_labels
from udm.text.negatives import select_negatives
from udm.text.pvdm import train_paragraph_vectors


def final_labels_and_negatives(
    tokens: pd.DataFrame,
    language: str,
    seed: int,
    *,
    label_params: Mapping[str, object],
    pvdm_params: Mapping[str, object],
    keep_fraction: float,
    strategy: str,
    deploy_labels: Mapping[str, object] | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(labels, negatives) artifact rows of one language on all instances.

    PV-DM (strategy ``pvdm``) is seeded with ``derive_seed(seed, "pvdm",
    language, "final")``. `deploy_labels`: the final models' own label rule
    (config ``models.labels``, `udm.text.deploy_labels`); None or no
    ``min_share``: the experiments' rule."""
    if tokens.empty:
        raise InputError(None, f"no descriptions in language '{language}'")
    instances = np.sort(tokens["instance_id"].astype(str).unique())
    # every instance on the training side: none is in the (absent) held-out fold
    folds = pd.DataFrame({"instance_id": instances, "fold": np.int16(FINAL_FOLD + 1)})
    deploy_labels = dict(deploy_labels or {})
    labels = build_fold_labels(tokens, folds, FINAL_FOLD, **rule_params(dict(label_params), deploy_labels))
    labels = deployed_labels(
        labels,
        tokens,
        min_share=deploy_labels.get("min_share"),
        min_positive_instances=int(label_params["min_positive_instances"]),
    )
    vectors = None
    if strategy == "pvdm":
        vectors = train_paragraph_vectors(
            tokens, list(instances), seed=derive_seed(seed, "pvdm", language, "final"), **pvdm_params
        )
    negatives = select_negatives(labels, vectors, strategy=strategy, keep_fraction=keep_fraction)
    return labels, negatives
