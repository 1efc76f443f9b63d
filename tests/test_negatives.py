"""Negative selection (all / pvdm), PV-DM determinism and the no-leakage promise."""

import math
import os
import subprocess
import sys
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from udm.core.artifacts import write_table
from udm.core.errors import InputError
from udm.core.workers import unit_map
from udm.data.folds import assign_folds
from udm.text.negatives import labels_and_negatives, n_selected, select_negatives
from udm.text.pvdm import train_paragraph_vectors
from udm.text.tokenize import tokenize_descriptions

SCRIPTS = Path(__file__).resolve().parents[1] / "workflow" / "scripts"
PV = dict(vector_size=8, window=3, epochs=5, min_count=1, negative=3, hs=0, sample=0)
LABELS = dict(min_mentions=2, min_positive_instances=2)


def labels_fold(rows):
    """labels rows of fold 0 from (concept, instance_id, label) triples (training side)."""
    df = pd.DataFrame(rows, columns=["concept", "instance_id", "label"])
    df.insert(0, "fold", np.int16(0))
    df["split"] = "train"
    df["label"] = df["label"].astype("int8")
    df["n_mentions"] = np.where(df["label"] == 1, 2, np.where(df["label"] == 0, 0, 1)).astype("int32")
    return df


def vectors(mapping):
    return pd.DataFrame(
        {"instance_id": list(mapping), "vector": [np.asarray(v, dtype=np.float32) for v in mapping.values()]}
    )


def test_n_selected_rounds_half_up_and_keeps_at_least_one():
    assert [n_selected(n, 0.5) for n in (0, 1, 2, 3, 5, 6)] == [0, 1, 1, 2, 3, 3]
    assert n_selected(10, 0.01) == 1 and n_selected(4, 1.0) == 4


def test_strategy_all_takes_every_non_positive_training_instance():
    lab = labels_fold([("red", "a", 1), ("red", "b", 0), ("red", "c", -1), ("red", "d", 1)])
    lab = pd.concat([lab, labels_fold([("red", "t", 0)]).assign(split="test")], ignore_index=True)
    neg = select_negatives(lab, None, strategy="all")
    assert list(neg["instance_id"]) == ["b", "c"]  # label -1 included, test side excluded
    assert neg["selected"].all() and neg["similarity"].isna().all()
    assert list(neg.columns) == ["fold", "strategy", "concept", "instance_id", "similarity", "selected"]


def test_pvdm_keeps_the_least_similar_candidates():
    angles = {"p1": 0.0, "p2": 0.2, "c1": 0.1, "c2": 1.0, "c3": 2.0, "c4": 3.0, "c5": 1.5, "x": 3.1}
    vecs = vectors({k: [math.cos(a), math.sin(a)] for k, a in angles.items()})
    lab = labels_fold(
        [("red", "p1", 1), ("red", "p2", 1), ("red", "x", -1)] + [("red", c, 0) for c in ["c1", "c2", "c3", "c4", "c5"]]
    )
    neg = select_negatives(lab, vecs, strategy="pvdm", keep_fraction=0.5)
    assert set(neg["instance_id"]) == {"c1", "c2", "c3", "c4", "c5"}  # no positive, no -1
    assert set(neg.loc[neg["selected"], "instance_id"]) == {"c3", "c4", "c5"}  # round(2.5) -> 3
    expected = np.mean([[math.cos(angles[c] - angles[p]) for p in ("p1", "p2")] for c in neg["instance_id"]], axis=1)
    np.testing.assert_allclose(neg["similarity"], expected, rtol=1e-6)
    one = select_negatives(lab, vecs, strategy="pvdm", keep_fraction=0.01)
    assert list(one.loc[one["selected"], "instance_id"]) == ["c4"]  # at least one: the least similar


def test_pvdm_concepts_in_any_row_order_give_the_per_concept_result():
    rng = np.random.default_rng(3)
    ids = [f"i{k}" for k in range(12)]
    vecs = vectors({i: rng.normal(size=4) for i in ids})
    rows = [(c, i, int(rng.integers(-1, 2))) for c in ("red", "blue", "cube") for i in ids]
    lab = labels_fold(rows)
    shuffled = lab.sample(frac=1.0, random_state=1)
    together = select_negatives(shuffled, vecs, strategy="pvdm", keep_fraction=0.5)
    one_by_one = pd.concat(
        [
            select_negatives(lab[lab["concept"] == c], vecs, strategy="pvdm", keep_fraction=0.5)
            for c in sorted(lab["concept"].unique())
        ],
        ignore_index=True,
    )
    pd.testing.assert_frame_equal(together, one_by_one)
    assert list(together["concept"].unique()) == ["blue", "cube", "red"]


def test_pvdm_needs_vectors_for_every_candidate():
    lab = labels_fold([("red", "p1", 1), ("red", "c1", 0)])
    with pytest.raises(InputError, match="c1"):
        select_negatives(lab, vectors({"p1": [1.0, 0.0]}), strategy="pvdm")
    with pytest.raises(InputError, match="strategy"):
        select_negatives(lab, None, strategy="random")
    with pytest.raises(InputError, match="keep_fraction"):
        select_negatives(lab, None, strategy="all", keep_fraction=0.0)


# ---------------------------------------------------------------- synthetic corpus

CLASSES = {"cube": "red", "banana": "yellow", "lime": "green"}


def make_dataset(seed=0, per_instance=10):
    r = np.random.default_rng(seed)
    inst = pd.DataFrame([(f"{c}_{k}", c) for c in CLASSES for k in range(1, 5)], columns=["instance_id", "class"])
    folds = assign_folds(inst, 4, seed=3)
    noise = ["shiny", "small", "round", "toy", "fruit", "smooth", "dark", "bright"]
    rows = []
    for iid, cls in inst.itertuples(index=False):
        for j in range(per_instance):
            words = ["this", "is", "a", CLASSES[cls], cls] + list(r.choice(noise, size=2))
            if r.random() < 0.3:
                words.remove(cls)
            rows.append((f"en-{iid}-{j:03d}", iid, "en", "a1", " ".join(words)))
    desc = pd.DataFrame(rows, columns=["description_id", "instance_id", "language", "annotator", "text"])
    return desc, folds


def run(desc, folds, fraction=1.0, strategies=("all", "pvdm")):
    tokens = tokenize_descriptions(desc, "en")
    return labels_and_negatives(
        tokens,
        folds,
        desc,
        fraction,
        11,
        label_params=LABELS,
        pvdm_params=PV,
        keep_fraction=0.5,
        strategies=list(strategies),
    )


def parquet_bytes(df, artifact, tmp_path, name):
    path = tmp_path / f"{name}.parquet"
    write_table(df, path, artifact)
    return path.read_bytes()


def test_driver_outputs_are_consistent():
    desc, folds = make_dataset()
    labels, negatives, vecs = run(desc, folds)
    assert set(labels["fold"]) == set(negatives["fold"]) == set(vecs["fold"]) == {0, 1, 2, 3}
    merged = negatives.merge(labels, on=["fold", "concept", "instance_id"], how="left")
    assert (merged["split"] == "train").all()
    assert (merged["label"] != 1).all()  # a positive is never a negative
    assert (merged.loc[merged["strategy"] == "pvdm", "label"] == 0).all()
    for (_fold, _concept), grp in merged[merged["strategy"] == "pvdm"].groupby(["fold", "concept"]):
        k = n_selected(len(grp), 0.5)
        assert grp["selected"].sum() == k >= 1
        if k < len(grp):
            assert grp.loc[grp["selected"], "similarity"].max() <= grp.loc[~grp["selected"], "similarity"].min()
    # paragraph vectors exist for exactly the fold's training instances
    for fold in range(4):
        train = set(folds.loc[folds["fold"] != fold, "instance_id"])
        assert set(vecs.loc[vecs["fold"] == fold, "instance_id"]) == train
    assert {"red", "yellow", "green"} <= set(labels["concept"])


def test_no_pvdm_training_without_the_pvdm_strategy():
    desc, folds = make_dataset()
    _, negatives, vecs = run(desc, folds, strategies=["all"])
    assert vecs.empty and set(negatives["strategy"]) == {"all"}


@pytest.mark.parametrize("fraction", [1.0, 0.5])
def test_changing_a_test_description_leaves_the_training_side_byte_identical(tmp_path, fraction):
    desc, folds = make_dataset()
    test_instance = folds.loc[folds["fold"] == 0, "instance_id"].iloc[0]
    changed = desc.copy()
    rows = changed.index[changed["instance_id"] == test_instance]
    changed.loc[rows, "text"] = "purple purple wedge wedge prism shiny toy"
    outputs = []
    for d in (desc, changed):
        labels, negatives, vecs = run(d, folds, fraction=fraction)
        outputs.append(
            {
                "labels": labels[(labels["fold"] == 0) & (labels["split"] == "train")],
                "negatives": negatives[negatives["fold"] == 0],
                "paragraph_vectors": vecs[vecs["fold"] == 0],
                "other_vectors": vecs[vecs["fold"] == 1],
                "test_labels": labels[(labels["fold"] == 0) & (labels["split"] == "test")],
            }
        )
    for artifact in ("labels", "negatives", "paragraph_vectors"):
        a, b = (parquet_bytes(o[artifact], artifact, tmp_path, f"{artifact}{k}") for k, o in enumerate(outputs))
        assert a == b, artifact
    # the change is real: where the instance trains, and its own test labels, do move
    assert not outputs[0]["test_labels"].equals(outputs[1]["test_labels"])
    assert not all(
        np.array_equal(x, y)
        for x, y in zip(outputs[0]["other_vectors"]["vector"], outputs[1]["other_vectors"]["vector"])
    )


TINY = [
    ["red", "cube", "toy"],
    ["yellow", "banana", "fruit"],
    ["green", "lime", "fruit", "round"],
    ["red", "toy", "block"],
]


def tiny_tokens():
    return pd.DataFrame(
        {"description_id": [f"d{k}" for k in range(len(TINY))], "instance_id": ["a", "b", "c", "a"], "tokens": TINY}
    )


def test_pvdm_is_deterministic_and_uses_only_the_given_instances():
    tokens = tiny_tokens()
    v1 = train_paragraph_vectors(tokens, ["a", "b", "c"], seed=5, **PV)
    v2 = train_paragraph_vectors(tokens.iloc[::-1], ["c", "b", "a"], seed=5, **PV)
    assert list(v1["instance_id"]) == ["a", "b", "c"]
    assert all(np.array_equal(x, y) for x, y in zip(v1["vector"], v2["vector"]))
    assert v1["vector"].iloc[0].dtype == np.float32 and len(v1["vector"].iloc[0]) == 8
    # rows of other instances are ignored
    extra = pd.concat(
        [tokens, pd.DataFrame({"description_id": ["d9"], "instance_id": ["z"], "tokens": [["purple", "wedge"]]})],
        ignore_index=True,
    )
    v3 = train_paragraph_vectors(extra, ["a", "b", "c"], seed=5, **PV)
    assert all(np.array_equal(x, y) for x, y in zip(v1["vector"], v3["vector"]))
    v4 = train_paragraph_vectors(tokens, ["a", "b", "c"], seed=6, **PV)
    assert not np.array_equal(v1["vector"].iloc[0], v4["vector"].iloc[0])
    with pytest.raises(InputError, match="'q'"):
        train_paragraph_vectors(tokens, ["a", "q"], seed=5, **PV)


CHILD = f"""
import sys
import pandas as pd
from udm.text.pvdm import train_paragraph_vectors
tokens = pd.DataFrame({{"description_id": ["d0", "d1", "d2", "d3"], "instance_id": ["a", "b", "c", "a"],
                       "tokens": {TINY!r}}})
v = train_paragraph_vectors(tokens, ["a", "b", "c"], seed=5, **{PV!r})
sys.stdout.write("".join(x.tobytes().hex() for x in v["vector"]))
"""


def test_pvdm_vectors_identical_across_processes_with_different_hash_seeds():
    here = "".join(
        x.tobytes().hex() for x in train_paragraph_vectors(tiny_tokens(), ["a", "b", "c"], seed=5, **PV)["vector"]
    )
    children = [
        subprocess.Popen(
            [sys.executable, "-c", CHILD],
            stdout=subprocess.PIPE,
            text=True,
            env=dict(os.environ, PYTHONHASHSEED=hash_seed, PYTHONPATH=str(SCRIPTS)),
        )
        for hash_seed in ("0", "4242")
    ]
    outs = [child.communicate(timeout=120)[0] for child in children]
    assert [child.returncode for child in children] == [0, 0]
    assert outs[0] == outs[1] == here


def test_no_concept_in_any_fold_stops_with_the_thresholds_and_counts():
    """Not an empty labels table (and later tables of zeros / "not run"): one
    error saying which thresholds no word reaches and how close the words come."""
    desc, folds = make_dataset(per_instance=1)  # one description per instance: no instance has 2 mentions
    tokens = tokenize_descriptions(desc, "en")
    with pytest.raises(InputError) as info:
        labels_and_negatives(
            tokens,
            folds,
            desc,
            0.5,
            11,
            label_params=LABELS,
            pvdm_params=PV,
            keep_fraction=0.5,
            strategies=["all"],
        )
    msg = str(info.value)
    for words in (
        "en at 50% training data: no word is a concept in any fold",
        "labels.min_positive_instances = 2",
        "labels.min_mentions = 2",
        "training instances",
        "Lower the thresholds",
    ):
        assert words in msg, msg


def test_closest_words_count_positive_instances():
    from udm.text.labels import closest_words

    desc, _ = make_dataset(per_instance=4)
    tokens = tokenize_descriptions(desc, "en")
    ranked = closest_words(tokens, min_mentions=2, n=50)
    words = dict(ranked)
    # all 4 descriptions of every cube instance say "red": positive for the 4 cubes
    assert words["red"] == words["yellow"] == words["green"] == 4
    assert [k for _, k in ranked] == sorted(words.values(), reverse=True)
    assert closest_words(tokens, min_mentions=5, n=3) == [("banana", 0), ("bright", 0), ("cube", 0)]


@pytest.fixture(scope="module")
def two_workers():
    with unit_map(2) as map_units:
        yield map_units


@pytest.mark.parametrize("fraction", [1.0, 0.5])
def test_folds_in_worker_processes_give_the_tables_made_here(fraction, two_workers):
    """Two workers, one fold's PV-DM at a time each: the same labels, negatives
    and paragraph vectors, bit for bit and in the same row order."""
    desc, folds = make_dataset()
    tokens = tokenize_descriptions(desc, "en")
    run = partial(
        labels_and_negatives,
        tokens,
        folds,
        desc,
        fraction,
        11,
        label_params=LABELS,
        pvdm_params=PV,
        keep_fraction=0.5,
        strategies=["all", "pvdm"],
    )
    here, pooled = run(), run(map_units=two_workers)
    for a, b in zip(here, pooled):
        assert a.equals(b) and (a.dtypes == b.dtypes).all()
    np.testing.assert_array_equal(np.stack(here[2]["vector"]), np.stack(pooled[2]["vector"]))


def test_a_bad_label_setting_found_in_a_worker_is_the_same_input_error(two_workers):
    desc, folds = make_dataset()
    tokens = tokenize_descriptions(desc, "en")
    with pytest.raises(InputError, match="labels.min_mentions must be at least 1"):
        labels_and_negatives(
            tokens,
            folds,
            desc,
            1.0,
            11,
            label_params={**LABELS, "min_mentions": 0},
            pvdm_params=PV,
            keep_fraction=0.5,
            strategies=["all", "pvdm"],
            map_units=two_workers,
        )
