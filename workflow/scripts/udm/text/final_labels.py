"""Concept labels and negatives under the final models' label rule: on every
instance of a dataset, for the final models (no held-out fold), and per
cross-validation fold, for their calibration.

The same rules as per fold (`udm.text.labels`, `udm.text.negatives`). For the
final models every described instance is on the training side: a token is a
concept when at least `min_positive_instances` instances are positive and one
is a negative candidate; PV-DM is trained on every instance's descriptions;
rows carry ``fold = FINAL_FOLD``. For the calibration's cross-validation each
fold is the experiments' fold at full data: concepts, positives and PV-DM come
from the training folds' descriptions only (PV-DM with the experiments' seed of
the fold, so its vectors are theirs), and the held-out fold's instances are
labelled by the same rule from their own descriptions.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from udm.core.deploy import FINAL_FOLD
from udm.core.errors import InputError
from udm.core.seeds import derive_seed
from udm.core.vocab import TrainingFraction
from udm.text.deploy_labels import deployed_labels
from udm.text.deploy_labels import label_params as rule_params
from udm.text.labels import build_fold_labels
from udm.text.negatives import select_negatives
from udm.text.pvdm import train_paragraph_vectors


@dataclass(frozen=True)
class FinalLabelRule:
    """How the final models' labels and negatives are made: the experiments'
    label rule (config ``labels``) under the final models' own
    (``models.labels``, `udm.text.deploy_labels`; None or no ``min_share``: the
    experiments' rule), and the negatives (``negatives``: PV-DM settings and
    kept fraction; `strategy` from ``models.negatives``). One object, because
    the final models and their calibration's cross-validation must use the
    very same rule."""

    label_params: Mapping[str, object]
    pvdm_params: Mapping[str, object]
    keep_fraction: float
    strategy: str
    deploy_labels: Mapping[str, object] | None = None

    @classmethod
    def from_params(cls, params: Mapping[str, object]) -> FinalLabelRule:
        """The rule of a job's params (rules select_final_negatives and
        select_calibration_negatives, which carry the same keys)."""
        return cls(
            label_params=params["labels"],
            pvdm_params=params["negatives"]["pvdm"],
            keep_fraction=params["negatives"]["keep_fraction"],
            strategy=params["strategy"],
            deploy_labels=params.get("deploy_labels"),
        )


def final_labels_and_negatives(
    tokens: pd.DataFrame, language: str, seed: int, rule: FinalLabelRule
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(labels, negatives) artifact rows of one language on all instances.

    PV-DM (strategy ``pvdm``) is seeded with ``derive_seed(seed, "pvdm",
    language, "final")``."""
    if tokens.empty:
        raise InputError(None, f"no descriptions in language '{language}'")
    instances = np.sort(tokens["instance_id"].astype(str).unique())
    # every instance on the training side: none is in the (absent) held-out fold
    folds = pd.DataFrame({"instance_id": instances, "fold": np.int16(FINAL_FOLD + 1)})
    return _fold_labels_and_negatives(tokens, folds, FINAL_FOLD, derive_seed(seed, "pvdm", language, "final"), rule)


def cv_labels_and_negatives(
    tokens: pd.DataFrame, folds: pd.DataFrame, language: str, seed: int, rule: FinalLabelRule
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(labels, negatives) artifact rows of one language for every fold of
    `folds` (the ``folds`` artifact): the final models' rule on each fold's
    training side, its test side labelled for the fold's concepts.

    PV-DM is seeded with ``derive_seed(seed, "pvdm", language, fold, "p100")``,
    the experiments' seed of the fold at full data (`udm.text.negatives`)."""
    if tokens.empty:
        raise InputError(None, f"no descriptions in language '{language}'")
    full = TrainingFraction.of(1.0).path
    parts = [
        _fold_labels_and_negatives(tokens, folds, fold, derive_seed(seed, "pvdm", language, fold, full), rule)
        for fold in sorted(int(f) for f in folds["fold"].unique())
    ]
    return (
        pd.concat([labels for labels, _ in parts], ignore_index=True),
        pd.concat([negatives for _, negatives in parts], ignore_index=True),
    )


def _fold_labels_and_negatives(
    tokens: pd.DataFrame, folds: pd.DataFrame, fold: int, pvdm_seed: int, rule: FinalLabelRule
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """One fold's labels under the final models' rule and its negatives, with
    PV-DM on the training side's descriptions only."""
    label_params = rule.label_params
    deploy_labels = dict(rule.deploy_labels or {})
    labels = build_fold_labels(tokens, folds, fold, **rule_params(dict(label_params), deploy_labels))
    labels = deployed_labels(
        labels,
        tokens,
        min_share=deploy_labels.get("min_share"),
        min_positive_instances=int(label_params["min_positive_instances"]),
        below_share=str(deploy_labels.get("below_share", "excluded")),
    )
    vectors = None
    if rule.strategy == "pvdm":
        fold_of = folds.set_index("instance_id")["fold"]
        train = tokens[tokens["instance_id"].map(fold_of).to_numpy() != fold]
        vectors = train_paragraph_vectors(
            train, sorted(train["instance_id"].astype(str).unique()), seed=pvdm_seed, **rule.pvdm_params
        )
    negatives = select_negatives(labels, vectors, strategy=rule.strategy, keep_fraction=rule.keep_fraction)
    return labels, negatives
