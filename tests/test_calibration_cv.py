"""The calibration's own cross-validation (rules select_calibration_negatives
and cross_validate_final_models): each fold's labels and negatives under the
final models' label rule from the training folds only, and the setting the
cross-validation trains (udm.text.final_labels, udm.core.deploy)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from test_negatives import LABELS, PV, make_dataset

from udm.core.config import validated
from udm.core.deploy import Deploy
from udm.core.plan import Plan
from udm.text.final_labels import FinalLabelRule, cv_labels_and_negatives
from udm.text.negatives import labels_and_negatives
from udm.text.tokenize import tokenize_descriptions

DEFAULT = Path(__file__).resolve().parents[1] / "config" / "config.yaml"


def cv(tokens, folds, share):
    rule = FinalLabelRule(
        label_params=LABELS, pvdm_params=PV, keep_fraction=0.5, strategy="pvdm", deploy_labels={"min_share": share}
    )
    return cv_labels_and_negatives(tokens, folds, "en", 11, rule)


def test_under_the_experiments_rule_the_folds_are_the_experiments_own():
    desc, folds = make_dataset()
    tokens = tokenize_descriptions(desc, "en")
    labels, negatives = cv(tokens, folds, None)
    theirs, their_negatives, _ = labels_and_negatives(
        tokens, folds, desc, 1.0, 11, label_params=LABELS, pvdm_params=PV, keep_fraction=0.5, strategies=["pvdm"]
    )
    # the same fold labels and the same PV-DM (the experiments' seed of the fold at full data)
    pd.testing.assert_frame_equal(labels, theirs)
    pd.testing.assert_frame_equal(negatives, their_negatives)


def test_a_held_out_fold_never_reaches_its_training_side():
    desc, folds = make_dataset()
    tokens = tokenize_descriptions(desc, "en")
    labels, negatives = cv(tokens, folds, 0.3)
    test_fold = int(folds["fold"].iloc[0])
    held = set(folds.loc[folds["fold"] == test_fold, "instance_id"])
    # the held-out instances say something else entirely: fold 0's concepts, training labels and negatives stay
    other = tokens.copy()
    other.loc[other["instance_id"].isin(held), "tokens"] = pd.Series(
        [["purple", "wedge", "purple"]] * int(other["instance_id"].isin(held).sum()),
        index=other.index[other["instance_id"].isin(held)],
    )
    labels2, negatives2 = cv(other, folds, 0.3)
    train = labels[(labels["fold"] == test_fold) & (labels["split"] == "train")].reset_index(drop=True)
    train2 = labels2[(labels2["fold"] == test_fold) & (labels2["split"] == "train")].reset_index(drop=True)
    pd.testing.assert_frame_equal(train, train2)
    pd.testing.assert_frame_equal(
        negatives[negatives["fold"] == test_fold].reset_index(drop=True),
        negatives2[negatives2["fold"] == test_fold].reset_index(drop=True),
    )
    assert not set(negatives.loc[negatives["fold"] == test_fold, "instance_id"]) & held


def test_the_share_rule_labels_both_sides_of_every_fold():
    desc, folds = make_dataset()
    tokens = tokenize_descriptions(desc, "en")
    labels, _ = cv(tokens, folds, 0.5)
    n = tokens.groupby("instance_id")["description_id"].nunique()
    share = labels["n_mentions"] / labels["instance_id"].map(n)
    want = np.where(share >= 0.5, 1, np.where(labels["n_mentions"] == 0, 0, -1))
    assert set(labels["fold"]) == set(folds["fold"]) and set(labels["split"]) == {"train", "test"}
    np.testing.assert_array_equal(labels["label"].to_numpy(), want)


@pytest.mark.parametrize(("latents", "methods"), [([50], ["lr", "udm"]), ([12], ["lr"])])
def test_udm_is_cross_validated_only_on_the_experiments_vaes_of_its_latent_size(latents, methods):
    config = yaml.safe_load(DEFAULT.read_text())
    config["experiments"]["table1"]["latent_dims"] = latents
    config["run_experiments"] = ["table1"]
    config = validated(config)
    deploy = Deploy(config, Plan(config))
    fs = deploy.feature_sets("synthetic")[0]
    settings = deploy.cv_settings("synthetic", fs)
    assert settings["methods"] == methods
    assert settings["embedding_methods"] == [m for m in methods if m == "udm"]
    assert deploy.cv_settings("synthetic", fs)["latent_dim"] == config["models"]["latent_dim"]
