"""What limits a category's best word: the reference classifier under three
label sets, on a hand-made case where the final rule's exclusions decide."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from udm.evaluation.label_limits import label_sets, top_word_accuracy


def _features(positions: dict[str, tuple[float, float]], views: int, rng, noise: float) -> pd.DataFrame:
    rows = [
        {"image_id": f"{o}_{v}", "instance_id": o, "f0": x + noise * rng.standard_normal(), "f1": y}
        for o, (x, y) in positions.items()
        for v in range(views)
    ]
    return pd.DataFrame(rows)


@pytest.fixture
def case():
    rng = np.random.default_rng(0)
    # cubes next to cuboids, balls far off; a few people call a cuboid "cube"
    train_at = {**{f"cube{i}": (0.0, 0.0) for i in range(4)}, **{f"cuboid{i}": (0.3, 0.0) for i in range(4)}}
    train_at |= {f"ball{i}": (0.0, 5.0) for i in range(4)}
    train = _features(train_at, 6, rng, noise=0.2)
    truth = pd.DataFrame({"instance_id": list(train_at), "object": [o.rstrip("0123456789") for o in train_at]})

    def label(word, obj):  # (label under below_share: negative, descriptions that use the word)
        kind = obj.rstrip("0123456789")
        if kind == word:
            return 1, 9
        return (0, 2) if (word, kind) == ("cube", "cuboid") else (0, 0)  # said of it, too rarely

    labels = pd.DataFrame(
        [
            {"instance_id": o, "concept": w, "label": label(w, o)[0], "n_mentions": label(w, o)[1]}
            for w in ("cube", "cuboid", "ball")
            for o in train_at
        ]
    )
    new = _features({"new_cuboid0": (0.3, 0.0), "new_cuboid1": (0.3, 0.0)}, 2, rng, noise=0.0)
    # the new cuboids' own descriptions: mostly "cuboid", some "cube"
    mentions = pd.DataFrame(
        {
            "instance_id": ["new_cuboid0", "new_cuboid0", "new_cuboid1", "new_cuboid1"],
            "token": ["cuboid", "cube", "cuboid", "cube"],
            "n_descriptions": [9, 2, 8, 1],
        }
    )
    categories = pd.DataFrame({"concept": ["cube", "cuboid", "ball"], "category": "object"})
    return train, labels, truth, new, mentions, categories


def test_the_label_sets_differ_only_where_they_should(case):
    _, labels, truth, *_ = case
    said_too_rarely = (labels["label"] == 0) & (labels["n_mentions"] > 0)
    assert said_too_rarely.sum() == 4
    excluded_rule = labels.assign(label=labels["label"].where(~said_too_rarely, -1))  # below_share: excluded
    # the same two variants whichever rule made the final labels
    for rule in (labels, excluded_rule):
        sets = label_sets(rule, truth, "object")
        assert (sets["below share excluded"]["label"][said_too_rarely] == -1).all()
        assert (sets["below share as negative"]["label"][said_too_rarely] == 0).all()
        for name in ("below share excluded", "below share as negative"):
            assert sets[name]["label"][~said_too_rarely].tolist() == labels["label"][~said_too_rarely].tolist()
    assert (sets["true word"]["label"] >= 0).all()


def test_excluding_the_near_objects_names_the_wider_word(case):
    train, labels, truth, new, mentions, categories = case
    table = top_word_accuracy(train, labels, truth, new, mentions, categories)
    # the cube classifier never saw a cuboid as a negative, so it outbids "cuboid"
    assert table.loc["below share excluded", "object"] == 0.0
    assert table.loc["below share as negative", "object"] == 1.0
    assert table.loc["true word", "object"] == 1.0
    assert list(table.columns) == ["object"]  # no colour or shape word: no column


def test_a_category_without_two_classes_to_learn_from_is_left_out(case):
    train, labels, truth, new, mentions, categories = case
    only_positive = labels[labels["label"] == 1]  # no negative of any word
    assert top_word_accuracy(train, only_positive, truth, new, mentions, categories).empty
