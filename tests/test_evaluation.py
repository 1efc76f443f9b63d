"""The evaluation protocol: hand-computed metrics, sampling without replacement,
paired samples across methods and settings, skipped concepts."""

import numpy as np
import pandas as pd
import pytest

from udm.core.artifacts import order_table
from udm.core.errors import InputError
from udm.evaluation.coded import all_group_codes, dense_rank, group_codes, image_codes
from udm.evaluation.protocol import (
    binary_metrics,
    evaluate,
    image_pools,
    micro_f1,
    sample_trials,
)

SETTING = {"language": "en", "features": "classical", "negatives": "all", "fraction": 1.0}


def make_labels(rows):
    """rows: (fold, concept, instance_id, split, label)."""
    df = pd.DataFrame(rows, columns=["fold", "concept", "instance_id", "split", "label"])
    df["n_mentions"] = (df["label"] == 1).astype(int) * 2
    return df


def make_images(counts):
    """counts: instance_id -> number of views."""
    rows = [(f"{inst}_1_{v}", inst) for inst, n in counts.items() for v in range(1, n + 1)]
    return pd.DataFrame(rows, columns=["image_id", "instance_id"])


def make_predictions(probabilities, concept="red", fold=0, method="lr", latent_dim=None, **setting):
    """probabilities: image_id -> probability."""
    s = {**SETTING, **setting}
    n = len(probabilities)
    return pd.DataFrame(
        {
            **{k: [v] * n for k, v in s.items()},
            "fold": fold,
            "concept": concept,
            "method": method,
            "latent_dim": pd.array([latent_dim] * n, dtype="Int16"),
            "vae_seed": pd.array([None if latent_dim is None else 0] * n, dtype="Int16"),
            "image_id": list(probabilities),
            "probability": np.array(list(probabilities.values()), dtype="float32"),
        }
    )


def make_summary(keys, category="colour"):
    """keys: DataFrame with language, features, negatives, fraction, fold, concept."""
    out = keys[["language", "features", "negatives", "fraction", "fold", "concept"]].drop_duplicates().copy()
    out["category"] = category
    out["n_train_pos"], out["n_train_neg"] = 6, 20
    out["n_pos_instances"], out["n_train_mentions"] = 3, 9
    out["predefined_available"] = True
    return out.reset_index(drop=True)


# Fold 0 test side: a, b positive; c, d negative; e ambiguous.  Fold 0 train: t.
HAND_LABELS = make_labels(
    [
        (0, "red", "a", "test", 1),
        (0, "red", "b", "test", 1),
        (0, "red", "c", "test", 0),
        (0, "red", "d", "test", 0),
        (0, "red", "e", "test", -1),
        (0, "red", "t", "train", 1),
    ]
)
HAND_IMAGES = make_images({"a": 2, "b": 1, "c": 2, "d": 2, "e": 1, "t": 3})
# a_1_1 TP, a_1_2 FN, b_1_1 FN (0.5 is not > 0.5), c_1_1 FP, the rest TN; e and t
# are not in any pool and must not count.
HAND_PROBS = {
    "a_1_1": 0.9,
    "a_1_2": 0.4,
    "b_1_1": 0.5,
    "c_1_1": 0.7,
    "c_1_2": 0.1,
    "d_1_1": 0.2,
    "d_1_2": 0.3,
    "e_1_1": 0.99,
}


def test_binary_metrics_zero_where_undefined():
    p, r, f = binary_metrics([2, 0, 0], [2, 0, 3], [0, 4, 0])
    np.testing.assert_allclose(p, [0.5, 0.0, 0.0])
    np.testing.assert_allclose(r, [1.0, 0.0, 0.0])
    np.testing.assert_allclose(f, [2 / 3, 0.0, 0.0])
    assert micro_f1([1, 2], [1, 0], [0, 2]) == pytest.approx(2 * 3 / (2 * 3 + 1 + 2))


def test_hand_example_counts_and_scores():
    preds = pd.concat(
        [
            make_predictions(HAND_PROBS, method="lr"),
            make_predictions({k: 0.0 for k in HAND_PROBS}, method="udm", latent_dim=50),
        ],
        ignore_index=True,
    )
    # pools (3 positive, 4 negative images) are smaller than asked: every trial
    # takes all of them, so the counts are known exactly
    trials, scores, skipped = evaluate(
        preds, {"en": HAND_LABELS}, HAND_IMAGES, make_summary(preds), dataset="toy", seed=1, n_trials=3
    )
    assert len(skipped) == 0
    lr = trials[trials["method"] == "lr"]
    assert (lr[["n_pos", "n_neg", "tp", "fp", "fn", "tn"]].to_numpy() == [3, 4, 1, 1, 2, 3]).all()
    np.testing.assert_allclose(lr["precision"], 0.5)
    np.testing.assert_allclose(lr["recall"], 1 / 3)
    np.testing.assert_allclose(lr["f1"], 0.4)
    udm = scores[scores["method"] == "udm"].iloc[0]
    assert (udm["tp"], udm["fp"], udm["fn"], udm["tn"]) == (0, 0, 9, 12)
    assert udm["precision"] == 0 and udm["recall"] == 0 and udm["f1"] == 0
    lr_score = scores[scores["method"] == "lr"].iloc[0]
    assert (lr_score["tp"], lr_score["fp"], lr_score["fn"], lr_score["n_trials"]) == (3, 3, 6, 3)
    assert lr_score["f1"] == pytest.approx(0.4)
    assert lr_score["category"] == "colour" and lr_score["n_train_pos"] == 6
    assert pd.isna(lr_score["latent_dim"]) and udm["latent_dim"] == 50
    order_table(scores, "scores")  # has every schema column
    order_table(trials, "trials")


def big_case(n_pos_inst=5, n_neg_inst=6, views=3, concepts=("red", "cube")):
    insts = [f"p{i}" for i in range(n_pos_inst)] + [f"n{i}" for i in range(n_neg_inst)]
    rows = [(0, c, x, "test", 1 if x.startswith("p") else 0) for c in concepts for x in insts]
    images = make_images({x: views for x in insts})
    return make_labels(rows), images


def test_sampling_without_replacement_and_sizes():
    labels, images = big_case()
    pools = image_pools({"en": labels}, images)
    samples = sample_trials(pools, dataset="toy", seed=3, n_trials=10)
    for (_, _, _concept, _trial), g in samples.groupby(["language", "fold", "concept", "trial"]):
        assert g["image_id"].is_unique
        n_pos, n_neg = int((g["label"] == 1).sum()), int((g["label"] == 0).sum())
        assert n_pos in (3, 4) and n_neg in (4, 5, 6)
        assert (g["n_pos"] == n_pos).all() and (g["n_neg"] == n_neg).all()
        assert g.loc[g["label"] == 1, "image_id"].str.startswith("p").all()
    # both sizes of the ranges actually occur over 20 trials
    sizes = samples.drop_duplicates(["concept", "trial"])
    assert set(sizes["n_pos"]) == {3, 4} and set(sizes["n_neg"]) <= {4, 5, 6} and len(set(sizes["n_neg"])) > 1
    # another seed, another sample
    other = sample_trials(pools, dataset="toy", seed=4, n_trials=10)
    assert not samples["image_id"].equals(other["image_id"])


def test_small_pool_takes_everything_and_records_it():
    labels, images = big_case(n_pos_inst=2, views=1)
    samples = sample_trials(
        image_pools({"en": labels}, images), dataset="toy", seed=3, n_trials=5, positives=(3, 4), negatives=(4, 6)
    )
    pos = samples[samples["label"] == 1]
    assert (pos["n_pos"] == 2).all()
    assert (
        pos.groupby(["concept", "trial"])["image_id"].apply(lambda s: tuple(sorted(s))) == ("p0_1_1", "p1_1_1")
    ).all()


def test_sample_does_not_depend_on_other_concepts():
    labels, images = big_case(concepts=("red", "cube", "ball"))
    few = sample_trials(image_pools({"en": labels[labels["concept"] == "red"]}, images), dataset="toy", seed=3)
    many = sample_trials(image_pools({"en": labels}, images), dataset="toy", seed=3)
    pd.testing.assert_frame_equal(few, many[many["concept"] == "red"].reset_index(drop=True))


def test_methods_and_settings_are_paired():
    labels, images = big_case(n_pos_inst=8, n_neg_inst=8, views=4)
    probs = dict(zip(images["image_id"], np.random.default_rng(0).random(len(images))))
    preds = pd.concat(
        [
            make_predictions(probs, method="lr"),
            make_predictions(probs, method="udm", latent_dim=50, fraction=0.3),
            make_predictions(probs, method="predefined", features="cnn", negatives="pvdm"),
            make_predictions(
                dict(zip(images["image_id"], np.random.default_rng(1).random(len(images)))), method="udm", latent_dim=12
            ),
        ],
        ignore_index=True,
    )
    trials, _, _ = evaluate(preds, {"en": labels}, images, make_summary(preds), dataset="toy", seed=5)
    cols = ["n_pos", "n_neg", "tp", "fp", "fn", "tn"]
    trials["key"] = trials["method"] + trials["latent_dim"].astype("string").fillna("")
    by = {k: g.sort_values("trial")[cols].to_numpy() for k, g in trials.groupby("key")}
    assert sorted(by) == ["lr", "predefined", "udm12", "udm50"]
    # identical probabilities in other settings / methods -> identical counts
    assert (by["udm50"] == by["lr"]).all() and (by["predefined"] == by["lr"]).all()
    # other probabilities: same sample sizes, other counts
    assert (by["udm12"][:, :2] == by["lr"][:, :2]).all() and not (by["udm12"] == by["lr"]).all()
    # the counts vary over trials, so equal counts above are not an accident of a constant sample
    assert len({tuple(r) for r in by["lr"][:, 2:]}) > 1


def test_concept_without_test_positive_is_skipped_and_counted():
    labels, images = big_case(concepts=("red",))
    only_neg = labels.assign(concept="blue", label=0)
    all_labels = pd.concat([labels, only_neg], ignore_index=True)
    probs = dict(zip(images["image_id"], [0.6] * len(images)))
    preds = pd.concat(
        [
            make_predictions(probs, concept=c, method=m, latent_dim=d)
            for c in ("red", "blue")
            for m, d in (("lr", None), ("udm", 50))
        ],
        ignore_index=True,
    )
    trials, scores, skipped = evaluate(preds, {"en": all_labels}, images, make_summary(preds), dataset="toy", seed=1)
    assert set(scores["concept"]) == {"red"}
    assert skipped.to_dict("records") == [
        {
            "language": "en",
            "fold": 0,
            "concept": "blue",
            "reason": "no positive test image",
            "n_pos_pool": 0,
            "n_neg_pool": len(images),
            "n_classifiers": 2,
        }
    ]


def test_missing_prediction_for_sampled_image_is_an_error():
    preds = make_predictions({k: v for k, v in HAND_PROBS.items() if k != "a_1_2"})
    with pytest.raises(InputError, match="a_1_2"):
        evaluate(preds, {"en": HAND_LABELS}, HAND_IMAGES, make_summary(preds), dataset="toy", seed=1)


def test_bad_probability_and_missing_summary_are_errors():
    preds = make_predictions({**HAND_PROBS, "a_1_1": 1.5})
    with pytest.raises(InputError, match="row 0"):
        evaluate(preds, {"en": HAND_LABELS}, HAND_IMAGES, make_summary(preds), dataset="toy", seed=1)
    preds = make_predictions(HAND_PROBS)
    with pytest.raises(InputError, match="no training summary"):
        evaluate(preds, {"en": HAND_LABELS}, HAND_IMAGES, make_summary(preds).iloc[:0], dataset="toy", seed=1)


def test_second_probability_for_an_image_is_an_error_naming_the_row():
    preds = make_predictions(HAND_PROBS)
    preds = pd.concat([preds, preds.iloc[[3]]], ignore_index=True)  # c_1_1 again, from the same classifier
    with pytest.raises(InputError, match=r"row 8: second probability for image .c_1_1."):
        evaluate(preds, {"en": HAND_LABELS}, HAND_IMAGES, make_summary(preds), dataset="toy", seed=1)


@pytest.mark.parametrize("n, k", [(0, 1), (1, 1), (10, 3), (100_000, 50), (200_000, 5_000)])
def test_dense_rank_is_numpys_unique_inverse(n, k):
    rng = np.random.default_rng(n)
    distinct = rng.integers(-(2**41), 2**41, size=k)
    values = distinct[rng.integers(0, k, size=n)] if n else np.empty(0, dtype=np.int64)
    expected = np.unique(values, return_inverse=True)[1].astype(np.int64).ravel()
    np.testing.assert_array_equal(dense_rank(values), expected)


def _keyed_rows(rng, n: int) -> pd.DataFrame:
    latent = pd.array(rng.choice([12, 50], n), dtype="Int16")
    latent[rng.random(n) < 0.3] = pd.NA
    return pd.DataFrame(
        {
            "method": pd.Series(rng.choice(["lr", "udm", "predefined"], n), dtype="str"),
            "latent_dim": latent,
            "concept": pd.Series(rng.choice(["red", "box", "é"], n), dtype="str"),
            "image_id": pd.Series([f"i{i:05d}" for i in range(n)], dtype="str"),
        }
    )


@pytest.mark.parametrize("seed", range(6))
def test_group_codes_of_runs_are_those_of_every_row(tmp_path, seed):
    """Sorted (each group one run) or not, read back in many Arrow chunks: the
    codes, each code's first row and its keys are those of coding every row."""

    rng = np.random.default_rng(seed)
    keys = ["method", "latent_dim", "concept"]
    df = _keyed_rows(rng, int(rng.integers(1, 3000)))
    if seed % 2:  # grouped, in the order of first appearance rather than sorted
        df = df.iloc[np.argsort(all_group_codes(df, keys), kind="stable")]
    df = df.reset_index(drop=True)
    table = _read_back(tmp_path, df, row_group_size=97)
    code, first, groups, starts = group_codes(table, keys)
    frame = pd.read_parquet(tmp_path / "rows.parquet")
    expected = all_group_codes(frame, keys)
    np.testing.assert_array_equal(code, expected)
    np.testing.assert_array_equal(first, np.unique(expected, return_index=True)[1])
    pd.testing.assert_frame_equal(groups, frame[keys].iloc[first].reset_index(drop=True))
    runs = 1 + int((np.diff(expected) != 0).sum())
    assert (starts is not None) == (runs == len(first))  # run starts only where each group is one run


@pytest.mark.parametrize("dictionary", [False, True])
def test_image_codes_are_positions_among_the_sorted_ids(tmp_path, dictionary):
    rng = np.random.default_rng(3)
    df = _keyed_rows(rng, 1000).sample(frac=1.0, random_state=1).reset_index(drop=True)
    df.loc[::3, "image_id"] = "é_last"  # repeats, and a non-ASCII id
    table = _read_back(tmp_path, df, row_group_size=64, dictionaries=["image_id"] if dictionary else None)
    codes, ids = image_codes(table.column("image_id"))
    assert list(ids) == sorted(set(df["image_id"]))
    assert list(ids[codes]) == list(df["image_id"])


def _read_back(tmp_path, df: pd.DataFrame, row_group_size: int, dictionaries=None):
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = tmp_path / "rows.parquet"
    pq.write_table(pa.Table.from_pandas(df, preserve_index=False), path, row_group_size=row_group_size)
    table = pq.read_table(path, read_dictionary=dictionaries)
    assert table.column(0).num_chunks > 1 or len(df) <= row_group_size
    return table


@pytest.mark.parametrize("seed", range(4))
def test_join_on_keys_is_an_inner_merge(seed):
    from udm.evaluation.protocol import _join_on_keys

    rng = np.random.default_rng(seed)
    left = rng.integers(-5, 400, int(rng.integers(0, 5000)))
    right = rng.integers(0, 300, int(rng.integers(0, 200)))  # repeated keys: an image in several trials
    i, j = _join_on_keys(left, right)
    merged = pd.DataFrame({"key": left, "i": np.arange(len(left))}).merge(
        pd.DataFrame({"key": right, "j": np.arange(len(right))}), on="key"
    )
    assert sorted(zip(i, j)) == sorted(zip(merged["i"], merged["j"]))
    np.testing.assert_array_equal(left[i], right[j])
