"""Per-fold concept labels on a hand-made example."""

import pandas as pd
import pytest

from udm.core.artifacts import write_table
from udm.core.errors import InputError
from udm.text.labels import build_fold_labels, build_labels

# fold 0 = test side (T1, T2), fold 1 = training side when fold 0 is evaluated
FOLDS = pd.DataFrame(
    {
        "instance_id": ["P1", "P2", "P3", "P4", "N1", "N2", "T1", "T2"],
        "class": ["c"] * 8,
        "fold": pd.Series([1, 1, 1, 1, 1, 1, 0, 0], dtype="int16"),
    }
)
DOCS = {
    "P1": [["red", "cube", "object"], ["red", "object"], ["cube", "object"]],
    "P2": [["red", "object"], ["red", "red", "object"]],
    "P3": [["red", "object"], ["red", "block", "object"]],
    "P4": [["red", "object"], ["green", "object"]],
    "N1": [["blue", "object"], ["blue", "object"], []],
    # N2 has no description at all
    "T1": [["red"], ["red"], ["blue"], ["blue"], ["green"], ["green"]],
    "T2": [["blue"], ["blue"], ["green"], ["green"], ["green"]],
}


def make_tokens(docs=DOCS):
    rows = [(f"en-{i}-{k:03d}", i, toks) for i, ds in docs.items() for k, toks in enumerate(ds)]
    return pd.DataFrame(rows, columns=["description_id", "instance_id", "tokens"])


def as_dict(labels, split):
    part = labels[labels["split"] == split]
    return {
        (c, i): (int(lab), int(n))
        for c, i, lab, n in part[["concept", "instance_id", "label", "n_mentions"]].itertuples(index=False)
    }


def test_min_mentions_2_leaves_single_mentions_neither():
    labels = build_fold_labels(make_tokens(), FOLDS, 0, None, min_mentions=2, min_positive_instances=3)
    assert sorted(labels["concept"].unique()) == ["red"]  # blue/cube: too few positives; object: no negative
    train = as_dict(labels, "train")
    assert train == {
        ("red", "P1"): (1, 2),
        ("red", "P2"): (1, 2),
        ("red", "P3"): (1, 2),
        ("red", "P4"): (-1, 1),
        ("red", "N1"): (0, 0),
    }  # N2 has no description: no row
    assert as_dict(labels, "test") == {("red", "T1"): (1, 2), ("red", "T2"): (0, 0)}
    assert labels["label"].dtype == "int8" and labels["fold"].dtype == "int16"
    assert set(labels["fold"]) == {0}


def test_min_mentions_1_has_no_neither_labels():
    labels = build_fold_labels(make_tokens(), FOLDS, 0, None, min_mentions=1, min_positive_instances=4)
    assert sorted(labels["concept"].unique()) == ["red"]
    train = as_dict(labels, "train")
    assert train[("red", "P4")] == (1, 1)
    assert (labels["label"] != -1).all()


def test_min_positive_instances_filters_concepts():
    tokens = make_tokens()
    assert build_fold_labels(tokens, FOLDS, 0, None, min_mentions=2, min_positive_instances=4).empty
    low = build_fold_labels(tokens, FOLDS, 0, None, min_mentions=2, min_positive_instances=1)
    # object is used by every training instance: never a concept
    assert sorted(low["concept"].unique()) == ["blue", "cube", "red"]


def test_a_concept_needs_a_training_negative_candidate():
    labels = build_fold_labels(make_tokens(), FOLDS, 0, None, min_mentions=1, min_positive_instances=1)
    assert "object" not in set(labels["concept"])  # every training instance uses it
    # once N1 stops using it, N1 is a negative candidate and object is a concept
    docs = dict(DOCS, N1=[["blue"], ["blue"], []])
    labels = build_fold_labels(make_tokens(docs), FOLDS, 0, None, min_mentions=1, min_positive_instances=1)
    assert as_dict(labels, "train")[("object", "N1")] == (0, 0)


def test_test_descriptions_never_create_concepts():
    # blue and green are heavy on the test side; with a threshold of 2 training
    # positives only red qualifies, whatever the test fold says.
    labels = build_fold_labels(make_tokens(), FOLDS, 0, None, min_mentions=2, min_positive_instances=2)
    assert "green" not in set(labels["concept"]) and "blue" not in set(labels["concept"])


def test_changing_test_text_leaves_training_labels_byte_identical(tmp_path):
    # green: one training positive (P4) plus both test instances in DOCS, none after the change
    changed = dict(DOCS, T1=[["cube"]] * 9, T2=[["cube"]] * 9)
    out = []
    for docs in (DOCS, changed):
        labels = build_fold_labels(make_tokens(docs), FOLDS, 0, None, min_mentions=1, min_positive_instances=2)
        path = tmp_path / f"l{len(out)}.parquet"
        write_table(labels[labels["split"] == "train"], path, "labels")
        out.append((labels, path.read_bytes()))
    assert out[0][1] == out[1][1]
    assert not out[0][0].equals(out[1][0])  # the test side did change


def test_kept_training_descriptions():
    tokens = make_tokens()
    kept = tokens.loc[~tokens["instance_id"].isin(["P3", "T1", "T2"]), "description_id"]
    assert build_fold_labels(tokens, FOLDS, 0, kept, min_mentions=2, min_positive_instances=3).empty
    labels = build_fold_labels(tokens, FOLDS, 0, kept, min_mentions=2, min_positive_instances=2)
    train = as_dict(labels, "train")
    assert ("red", "P3") not in train  # no kept description: no evidence, no row
    assert train[("red", "P1")] == (1, 2) and train[("red", "N1")] == (0, 0)
    # the test side still uses all its own descriptions
    assert as_dict(labels, "test")[("red", "T1")] == (1, 2)
    # dropping one of P2's two red descriptions makes it "neither"
    kept2 = kept[kept != "en-P2-001"]
    train2 = as_dict(build_fold_labels(tokens, FOLDS, 0, kept2, min_mentions=2, min_positive_instances=1), "train")
    assert train2[("red", "P2")] == (-1, 1)


def test_kept_ids_from_the_test_fold_are_rejected():
    tokens = make_tokens()
    with pytest.raises(InputError, match="en-T1-000"):
        build_fold_labels(tokens, FOLDS, 0, ["en-P1-000", "en-T1-000"])
    with pytest.raises(InputError, match="at least 1"):
        build_fold_labels(tokens, FOLDS, 0, None, min_mentions=0)


def test_unknown_instance_is_rejected():
    tokens = make_tokens(dict(DOCS, X9=[["red"]]))
    with pytest.raises(InputError, match="X9"):
        build_fold_labels(tokens, FOLDS, 0, None)


def test_build_labels_all_folds(tmp_path):
    tokens = make_tokens()
    labels = build_labels(tokens, FOLDS, {0: None, 1: None}, min_mentions=1, min_positive_instances=1)
    assert set(labels["fold"]) == {0, 1}
    fold1 = labels[labels["fold"] == 1]
    assert set(fold1.loc[fold1["split"] == "train", "instance_id"]) == {"T1", "T2"}
    assert set(fold1["concept"]) <= {"red", "blue", "green"}
    write_table(labels, tmp_path / "labels.parquet", "labels")  # schema-valid
    assert len(pd.read_parquet(tmp_path / "labels.parquet")) == len(labels)
