"""What people said: the deployed models' share label rule and the measure of
`predict` against the new objects' own descriptions, on hand-computed cases."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import pytest
import yaml

from udm.core.config import validated
from udm.core.errors import InputError
from udm.evaluation.predict_quality import image_scores, reference_rankings, summarise
from udm.text.deploy_labels import deployed_labels, label_params, share_labels

DEFAULT = Path(__file__).resolve().parents[1] / "config" / "config.yaml"


def _labels(rows):
    return pd.DataFrame(rows, columns=["concept", "instance_id", "split", "label", "n_mentions"])


def test_share_rule_labels_by_share_of_descriptions():
    # a: 10 descriptions, b: 4; "red" used by 3 of a's (0.3) and 1 of b's (0.25)
    labels = _labels(
        [
            ("red", "a", "train", 1, 3),
            ("red", "b", "train", 1, 1),
            ("red", "c", "train", 0, 0),
        ]
    )
    counts = pd.Series({"a": 10, "b": 4, "c": 5})
    out = share_labels(labels, counts, 0.3).set_index("instance_id")["label"]
    assert out.to_dict() == {"a": 1, "b": -1, "c": 0}  # 0.3 of 10 is exactly 3: positive
    assert share_labels(labels, counts, 0.25).set_index("instance_id")["label"]["b"] == 1
    # below the share: a negative candidate instead of left out, when asked
    negative = share_labels(labels, counts, 0.3, "negative").set_index("instance_id")["label"]
    assert negative.to_dict() == {"a": 1, "b": 0, "c": 0}
    with pytest.raises(ValueError, match="below_share 'never'"):
        share_labels(labels, counts, 0.3, "never")


def test_deployed_labels_drop_concepts_without_enough_positives():
    tokens = pd.DataFrame(
        {"instance_id": ["a"] * 2 + ["b"] * 2 + ["c"] * 2, "description_id": ["1", "2", "3", "4", "5", "6"]}
    )
    labels = _labels(
        [("red", i, "train", 1, 2) for i in "abc"] + [("big", "a", "train", 1, 1), ("big", "b", "train", 1, 2)]
    )
    out = deployed_labels(labels, tokens, min_share=0.6, min_positive_instances=3)
    assert set(out["concept"]) == {"red"}
    with pytest.raises(InputError, match=r"models.labels.min_share 0.6: no word is positive for 4 objects.*red 3"):
        deployed_labels(labels, tokens, min_share=0.6, min_positive_instances=4)
    assert deployed_labels(labels, tokens, min_share=None, min_positive_instances=3) is labels
    assert label_params({"min_mentions": 2, "min_positive_instances": 3}, {"min_share": 0.2})["min_mentions"] == 1
    assert label_params({"min_mentions": 2}, {"min_share": None}) == {"min_mentions": 2}


@pytest.mark.parametrize("share", [0, 1.5, "a lot"])
def test_a_bad_share_fails_naming_the_key(share):
    config = yaml.safe_load(DEFAULT.read_text())
    for labels, key in (
        ({"min_share": share}, "min_share"),
        ({"min_shares": 0.2}, "min_shares"),
        ({"below_share": "dropped"}, "below_share"),
    ):
        with pytest.raises(Exception) as info:  # the schema's message names the key
            validated({**config, "models": {"labels": labels}})
        assert key in str(info.value)


def _case():
    # one image of object o; its descriptions: red 5, apple 3, round 2, green 1
    ranked = pd.DataFrame(
        {
            "image_id": "i",
            "instance_id": "o",
            "concept": ["green", "apple", "cube", "red", "round", "big"],
            "score": [6.0, 5.0, 4.0, 3.0, 2.0, 1.0],
        }
    )
    mentions = pd.DataFrame(
        {"instance_id": "o", "token": ["red", "apple", "round", "green"], "n_descriptions": [5, 3, 2, 1]}
    )
    categories = pd.DataFrame(
        {
            "concept": ["green", "red", "apple", "cube", "round", "big"],
            "category": ["colour", "colour", "object", "shape", "shape", "size"],
        }
    )
    return ranked, mentions, categories


def test_image_scores_by_hand():
    ranked, mentions, categories = _case()
    s = image_scores(ranked, mentions, categories).iloc[0]
    # top 5: green, apple, cube, red, round - 4 described
    assert s["precision_at_5"] == pytest.approx(0.8)
    d = [1 / math.log2(p + 2) for p in range(6)]
    dcg = 1 * d[0] + 3 * d[1] + 0 * d[2] + 5 * d[3] + 2 * d[4]
    ideal = 5 * d[0] + 3 * d[1] + 2 * d[2] + 1 * d[3]
    assert s["ndcg_at_10"] == pytest.approx(dcg / ideal)
    assert s["top_colour"] == 0.0  # green first, red said most
    assert s["top_object"] == 1.0
    assert s["top_shape"] == 0.0  # cube first, round said
    assert summarise(image_scores(ranked, mentions, categories))["n_images"] == 1


def test_references_rank_by_frequency_and_by_class():
    images = pd.DataFrame({"image_id": ["i"], "instance_id": ["o"]})
    summary = pd.DataFrame({"concept": ["red", "green", "apple"], "n_pos_instances": [1, 5, 2]})
    train_mentions = pd.DataFrame({"instance_id": ["t1", "t1", "t2"], "token": ["red", "apple", "green"]})
    train_mentions["n_descriptions"] = [4, 2, 4]
    classes = pd.DataFrame({"instance_id": ["t1", "t2"], "class": ["apple", "lime"]})
    counts = pd.Series({"t1": 4, "t2": 4})
    new = pd.DataFrame({"instance_id": ["o"], "class": ["apple"]})
    refs = reference_rankings(images, summary, train_mentions, classes, counts, new)
    freq = refs["frequency"].sort_values("score", ascending=False)["concept"].tolist()
    oracle = refs["class oracle"].sort_values("score", ascending=False)["concept"].tolist()
    assert freq == ["green", "apple", "red"]
    assert oracle == ["red", "apple", "green"]  # apple objects: red 1.0, apple 0.5
