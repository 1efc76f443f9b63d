"""Calibration of the final models from out-of-fold probabilities, and the
word rankings of `predict` (udm.models.calibration, udm.evaluation.calibration,
udm.models.deploy.word_ranking)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import minimize

from udm.evaluation.calibration import base_rates, fold_priors, held_out, out_of_fold, scores
from udm.models.calibration import (
    apply_map,
    calibrate,
    expected_calibration_error,
    fit_maps,
    fit_platt,
    logit,
    smoothed_targets,
)
from udm.models.deploy.word_ranking import category_tops, rank_words, ranking_score


def test_platt_fits_every_group_at_once_as_a_one_group_optimizer_does():
    rng = np.random.default_rng(0)
    xs, ts, gs = [], [], []
    for g, (slope, shift) in enumerate([(0.3, 0.5), (2.0, -1.0), (0.05, 0.0)]):
        x = rng.normal(size=150) * 6
        y = (rng.random(150) < 1 / (1 + np.exp(-(slope * x + shift)))).astype(int)
        xs.append(x)
        ts.append(smoothed_targets(y, np.ones(150)))
        gs.append(np.full(150, g))
    x, t, groups = np.concatenate(xs), np.concatenate(ts), np.concatenate(gs)
    a, b = fit_platt(x, t, np.ones(len(x)), groups, 3)
    for g in range(3):
        sel = groups == g

        def loss(v, sel=sel):
            m = v[0] * x[sel] + v[1]
            return np.sum(t[sel] * np.logaddexp(0, -m) + (1 - t[sel]) * np.logaddexp(0, m))

        ref = minimize(loss, [0.0, 0.0], method="BFGS", options={"gtol": 1e-10}).x
        assert a[g] == pytest.approx(ref[0], abs=1e-5) and b[g] == pytest.approx(ref[1], abs=1e-5)


def test_a_perfectly_separated_concept_gets_a_finite_increasing_map():
    p = np.array([0.001, 0.01, 0.02, 0.98, 0.99, 0.999])
    y = np.array([0, 0, 0, 1, 1, 1])
    a, b = fit_platt(logit(p), smoothed_targets(y, np.ones(6)), np.ones(6), np.zeros(6, int), 1)
    assert np.isfinite(a[0]) and a[0] > 0
    out = apply_map(p, "platt", a[0], b[0], None, None)
    assert np.all(np.diff(out) > 0) and out.max() < 1 and out.min() > 0


def oof_rows(concept, fold, probabilities, labels, method="lr"):
    n = len(probabilities)
    return pd.DataFrame(
        {
            "language": "en",
            "method": method,
            "latent_dim": pd.array([None] * n, dtype="Int16"),
            "fraction": 1.0,
            "fold": fold,
            "concept": concept,
            "image_id": [f"{concept}_{fold}_{i}" for i in range(n)],
            "probability": probabilities,
            "label": np.asarray(labels, dtype=np.int8),
            "weight": 1.0,
        }
    )


def test_too_few_out_of_fold_positives_fall_back_to_the_pooled_map_and_no_predictions_to_identity():
    rng = np.random.default_rng(1)
    many = oof_rows("red", 0, rng.random(40), rng.random(40) < 0.5)
    few = oof_rows("banana", 0, rng.random(12), [1, 1] + [0] * 10)
    wanted = pd.DataFrame(
        {
            "language": "en",
            "method": ["lr", "lr", "lr", "udm"],
            "latent_dim": pd.array([None, None, None, 50], dtype="Int16"),
            "concept": ["red", "banana", "unseen", "red"],
        }
    )
    maps = fit_maps(pd.concat([many, few]), wanted, kind="platt", min_positives=5, min_negatives=5)
    source = dict(zip(maps["method"] + "/" + maps["concept"], maps["source"]))
    assert source == {"lr/red": "concept", "lr/banana": "pooled", "lr/unseen": "pooled", "udm/red": "none"}
    pooled = maps[maps["concept"].isin(["banana", "unseen"])]
    assert pooled["a"].nunique() == 1 and pooled["b"].nunique() == 1
    udm = maps[maps["method"] == "udm"].iloc[0]
    assert apply_map(np.array([0.3]), udm["kind"], udm["a"], udm["b"], udm["x"], udm["y"])[0] == 0.3
    # a concept's own map reads its own rows only
    other = fit_maps(
        pd.concat([many, few.assign(probability=0.5)]), wanted, kind="platt", min_positives=5, min_negatives=5
    )
    assert other.loc[0, "a"] == maps.loc[0, "a"] and other.loc[0, "b"] == maps.loc[0, "b"]


def test_a_pooled_map_moves_to_the_concept_prior_so_a_rare_word_is_not_an_average_one():
    rng = np.random.default_rng(3)
    # ten common-ish concepts with their own out-of-fold positives, and a rare
    # word whose out-of-fold rows are all negatives (its positives were never held out)
    parts = [oof_rows(f"c{i}", 0, rng.random(60), rng.random(60) < 0.3) for i in range(10)]
    rare = oof_rows("speckled", 0, rng.random(60), [0] * 60)
    oof = pd.concat([*parts, rare], ignore_index=True)
    wanted = pd.DataFrame(
        {
            "language": "en",
            "method": "lr",
            "latent_dim": pd.array([None] * 2, dtype="Int16"),
            "concept": ["c0", "speckled"],
        }
    )
    priors = pd.DataFrame({"language": "en", "concept": ["c0", "speckled"], "prior": [0.3, 0.04]})
    plain = fit_maps(oof, wanted, kind="platt", min_positives=5, min_negatives=5).set_index("concept")
    moved = fit_maps(oof, wanted, kind="platt", min_positives=5, min_negatives=5, priors=priors).set_index("concept")
    # an own map ignores the prior; the pooled one keeps its slope and moves its intercept by the prior odds
    assert moved.loc["c0", "b"] == plain.loc["c0", "b"] and moved.loc["speckled", "source"] == "pooled"
    assert moved.loc["speckled", "a"] == plain.loc["speckled", "a"]
    pool_prior = float(oof["label"].mean())
    expected = plain.loc["speckled", "b"] + logit(np.array([0.04]))[0] - logit(np.array([pool_prior]))[0]
    assert moved.loc["speckled", "b"] == pytest.approx(expected)
    p = rng.random(200)
    mean_moved = apply_map(p, "platt", moved.loc["speckled", "a"], moved.loc["speckled", "b"], None, None).mean()
    mean_plain = apply_map(p, "platt", plain.loc["speckled", "a"], plain.loc["speckled", "b"], None, None).mean()
    assert mean_moved < 0.1 < mean_plain


def test_held_out_pooled_maps_take_the_prior_of_the_scored_fold_training_set():
    rng = np.random.default_rng(4)
    parts = [oof_rows(f"c{i}", f, rng.random(40), rng.random(40) < 0.3) for i in range(6) for f in (0, 1)]
    parts += [oof_rows("rare", f, rng.random(40), [0] * 40) for f in (0, 1)]
    oof = pd.concat(parts, ignore_index=True)
    priors = pd.DataFrame({"language": "en", "fold": [0, 1], "concept": "rare", "prior": [0.02, 0.2]})
    held = held_out(oof, kind="platt", min_positives=5, min_negatives=5, priors=priors)
    rare = held[held["concept"] == "rare"].groupby("fold")["calibrated"].mean()
    assert rare[0] < rare[1]
    # a concept on its own map is not touched by the priors
    plain = held_out(oof, kind="platt", min_positives=5, min_negatives=5)
    own = held["concept"] != "rare"
    assert np.array_equal(held.loc[own, "calibrated"].to_numpy(), plain.loc[own, "calibrated"].to_numpy())


def test_fold_priors_read_the_training_side_only():
    lab = pd.DataFrame(
        {
            "fold": [0, 0, 0, 0, 0, 1],
            "concept": "red",
            "instance_id": ["a", "b", "c", "d", "e", "a"],
            "split": ["train", "train", "train", "test", "train", "test"],
            "label": [1, 0, -1, 1, 0, 1],
            "n_mentions": 0,
        }
    )
    priors = fold_priors({"en": lab})
    # fold 0's train rows labelled 0/1: a (1), b (0), e (0); the test rows and the ambiguous one do not count
    assert priors.to_dict("records") == [{"language": "en", "fold": 0, "concept": "red", "prior": pytest.approx(1 / 3)}]


def test_held_out_calibration_never_sees_the_fold_it_scores():
    rng = np.random.default_rng(2)
    oof = pd.concat([oof_rows("red", f, rng.random(30), rng.random(30) < 0.4) for f in range(4)], ignore_index=True)
    first = held_out(oof, kind="platt", min_positives=3, min_negatives=3)
    flipped = oof.copy()
    flipped.loc[flipped["fold"] == 0, "label"] = 1 - flipped.loc[flipped["fold"] == 0, "label"]
    second = held_out(flipped, kind="platt", min_positives=3, min_negatives=3)
    f0 = first["fold"] == 0
    np.testing.assert_array_equal(first.loc[f0, "calibrated"], second.loc[second["fold"] == 0, "calibrated"])
    assert not np.array_equal(first.loc[~f0, "calibrated"], second.loc[second["fold"] != 0, "calibrated"])


def test_calibration_lowers_the_held_out_ece_of_overconfident_probabilities():
    rng = np.random.default_rng(3)
    parts = []
    for f in range(4):
        truth = rng.random(200)  # the real chance; the classifier claims it far more sharply
        y = (rng.random(200) < truth).astype(int)
        parts.append(oof_rows("red", f, 1 / (1 + np.exp(-12 * (truth - 0.5))), y))
    held = held_out(pd.concat(parts, ignore_index=True), kind="platt", min_positives=5, min_negatives=5)
    row = scores(held).iloc[0]
    assert row["ece_calibrated"] < row["ece_raw"] / 2, row


def test_expected_calibration_error_by_hand():
    # bin 0.1-0.2: p 0.15, 0.15 with one positive (|0.15 - 0.5| = 0.35); bin 0.9-1: p 0.95, positive (0.05)
    p, y = np.array([0.15, 0.15, 0.95]), np.array([0, 1, 1])
    assert expected_calibration_error(p, y, np.ones(3)) == pytest.approx((2 * 0.35 + 0.05) / 3)


def test_out_of_fold_joins_the_held_out_labels_and_weighs_vae_seeds():
    images = pd.DataFrame({"image_id": ["a1", "a2", "b1", "c1"], "instance_id": ["a", "a", "b", "c"]})
    rows = []
    for method, latent, seed in [("lr", None, None), ("udm", 50, 0), ("udm", 50, 1)]:
        for image, fold in [("a1", 0), ("a2", 0), ("b1", 1), ("c1", 0)]:
            rows.append(("en", "pvdm", 1.0, fold, "red", method, latent, seed, image, 0.9))
    columns = ["language", "negatives", "fraction", "fold", "concept", "method", "latent_dim", "vae_seed", "image_id"]
    predictions = pd.DataFrame(rows, columns=[*columns, "probability"])
    # c's label is its fold 1's: a prediction of fold 0 finds no held-out label for it
    labels = {
        "en": pd.DataFrame({"fold": [0, 1, 1], "concept": "red", "instance_id": ["a", "b", "c"], "label": [1, -1, 0]})
    }
    oof = out_of_fold(predictions, labels, images)
    assert set(oof["image_id"]) == {"a1", "a2"}  # b is ambiguous (-1) for red
    assert oof.groupby("method")["weight"].sum().to_dict() == {"lr": 2.0, "udm": 2.0}
    assert out_of_fold(predictions.iloc[:0], labels, images).empty


def test_base_rates_count_labelled_instances_only():
    lab = pd.DataFrame({"concept": ["red"] * 4, "instance_id": list("abcd"), "label": [1, 0, -1, 1]})
    rates = base_rates({"en": lab})
    assert rates.iloc[0]["base_rate"] == pytest.approx(2 / 3) and rates.iloc[0]["n_instances"] == 3


def word_rows():
    """Two images, four words: 'image' is common, 'purple' rare."""
    words = {"image": ("", 0.9), "purple": ("colour", 0.05), "red": ("colour", 0.3), "eggplant": ("object", 0.06)}
    raw = {"x": [0.999, 0.98, 0.99, 0.97], "y": [0.999, 0.2, 0.95, 0.1]}
    calibrated = {"x": [0.9, 0.6, 0.5, 0.5], "y": [0.9, 0.05, 0.6, 0.02]}
    rows = []
    for image in ("x", "y"):
        for i, (w, (category, base)) in enumerate(words.items()):
            rows.append(
                (
                    "en",
                    "kernel",
                    "udm",
                    50,
                    image,
                    image,
                    w,
                    category or None,
                    raw[image][i],
                    calibrated[image][i],
                    base,
                )
            )
    columns = ["language", "features", "method", "latent_dim", "image_id", "instance_id", "concept", "category"]
    out = pd.DataFrame(rows, columns=[*columns, "probability", "calibrated", "base_rate"])
    out["latent_dim"] = pd.array(out["latent_dim"], dtype="Int16")
    return out.assign(rank=0, image_rank=0)


def test_lift_and_log_odds_put_the_rare_true_words_above_the_common_one():
    rows = word_rows()
    ranked = rank_words(rows, "lift", common_base_rate=0.5)
    x = ranked[ranked["image_id"] == "x"].set_index("concept")
    assert x.loc["purple", "rank"] == 1 and x.loc["eggplant", "rank"] == 2 and x.loc["image", "rank"] == 4
    assert x.loc["purple", "score"] == pytest.approx(0.6 / 0.05)
    assert (
        ranked.loc[ranked["concept"] == "image", "common"].all()
        and not ranked.loc[ranked["concept"] != "image", "common"].any()
    )
    raw = rank_words(rows, "probability", common_base_rate=0.5)
    assert raw[(raw["image_id"] == "x") & (raw["rank"] == 1)]["concept"].item() == "image"
    odds = ranking_score(rows["probability"], rows["calibrated"], rows["base_rate"], "log_odds")
    assert odds[1] == pytest.approx(np.log(0.6 / 0.4) - np.log(0.05 / 0.95))


def test_left_out_words_rank_last_but_stay_and_category_tops_skip_them():
    ranked = rank_words(word_rows(), "calibrated", common_base_rate=0.5, leave_out=["purple"], leave_out_common=True)
    x = ranked[ranked["image_id"] == "x"].set_index("concept")
    assert sorted(x["rank"]) == [1, 2, 3, 4]
    assert set(x.index[x["rank"] > 2]) == {"image", "purple"} and x.loc[["image", "purple"], "left_out"].all()
    tops = category_tops(ranked, ("colour", "shape", "object")).set_index("image_id")
    assert tops.loc["x", "top_colour"] == "red" and tops.loc["x", "top_object"] == "eggplant"
    assert "top_shape" not in tops.columns  # no word is a shape


def test_a_words_order_of_images_is_the_raw_one_under_platt_maps():
    rng = np.random.default_rng(4)
    n = 30
    rows = pd.DataFrame(
        {
            "language": "en",
            "features": "kernel",
            "method": "lr",
            "latent_dim": pd.array([None] * n, dtype="Int16"),
            "image_id": [f"i{i:02d}" for i in range(n)],
            "instance_id": [f"i{i:02d}" for i in range(n)],
            "concept": "red",
            "category": "colour",
            "probability": rng.random(n).astype(np.float32),
        }
    )
    maps = pd.DataFrame(
        {"language": ["en"], "method": ["lr"], "latent_dim": pd.array([None], dtype="Int16"), "concept": ["red"]}
    ).assign(kind="platt", a=0.4, b=-1.0, x=None, y=None)
    rows["calibrated"] = calibrate(rows, maps)
    rows["base_rate"] = 0.2
    orders = {}
    for rank_by in ("probability", "calibrated", "lift", "log_odds"):
        ranked = rank_words(rows.assign(rank=0, image_rank=0), rank_by, common_base_rate=0.5)
        orders[rank_by] = ranked.sort_values("image_rank")["image_id"].tolist()
    assert all(o == orders["probability"] for o in orders.values())


def test_isotonic_maps_are_non_decreasing_and_stay_inside_the_smoothed_targets():
    rng = np.random.default_rng(5)
    oof = oof_rows("red", 0, rng.random(60), rng.random(60) < 0.5)
    wanted = oof[["language", "method", "latent_dim", "concept"]].drop_duplicates()
    m = fit_maps(oof, wanted, kind="isotonic", min_positives=5, min_negatives=5).iloc[0]
    out = apply_map(np.linspace(0, 1, 101), m["kind"], m["a"], m["b"], m["x"], m["y"])
    assert m["source"] == "concept" and np.all(np.diff(out) >= 0)
    assert out.min() > 0 and out.max() < 1  # smoothed targets: never a certain 0 or 1


def test_described_precision_counts_the_top_words_the_object_own_descriptions_use():
    from udm.evaluation.ranking import described_precision

    words = ["image", "yellow", "banana", "green", "round"]
    probabilities = pd.DataFrame(
        {
            "method": "lr",
            "image_id": "b_1_1",
            "instance_id": "b_1",
            "concept": words,
            "category": [None, "colour", "object", "colour", "shape"],
            "probability": [0.99, 0.9, 0.8, 0.7, 0.6],
            "calibrated": [0.99, 0.9, 0.8, 0.7, 0.6],
            "base_rate": 0.2,
        }
    )
    summary = pd.DataFrame({"concept": words, "n_pos_instances": [50, 9, 4, 8, 20], "category": None})
    # people said "yellow" (3 descriptions), "banana" (2) and "green" once: below the label rule
    mentions = pd.DataFrame({"instance_id": "b_1", "token": ["yellow", "banana", "green"], "n_descriptions": [3, 2, 1]})
    (row,) = described_precision(probabilities, summary, mentions, "calibrated", min_mentions=2, k=2)
    assert row["precision"] == 0.5 and row["colour_hit"] == 1.0  # image, yellow
    # the two most frequent words: image (not said) and round (not said)
    assert row["frequency_precision"] == 0.0
    (row,) = described_precision(
        probabilities, summary, mentions, "calibrated", min_mentions=2, k=2, leave_out={"image"}
    )
    assert row["precision"] == 1.0 and row["frequency_precision"] == 0.5  # yellow, banana; round, yellow


def test_clean_label_accuracy_learns_from_the_training_truth_and_only_scores_the_new():
    from udm.evaluation.ranking import clean_label_accuracy

    g = np.random.default_rng(0)
    colours = np.array(["red", "green", "blue"])

    def table(n, prefix):
        k = np.arange(n) % 3
        x = np.eye(3)[k] * 4 + g.normal(0, 0.5, (n, 3))  # column k says colour k
        ids = [f"{prefix}{i}" for i in range(n)]
        features = pd.DataFrame(x, columns=[f"color__{j}" for j in range(3)]).assign(image_id=ids, instance_id=ids)
        return features, pd.DataFrame({"instance_id": ids, "colour": colours[k], "shape": "cube"})

    train, train_truth = table(60, "t")
    new, new_truth = table(30, "n")
    (row,) = clean_label_accuracy(train, train_truth, new, new_truth)  # one shape word: nothing to tell
    assert row["category"] == "colour" and row["n_classes"] == 3
    assert row["top_1"] == 1.0 and row["top_k"] == 1.0
    # the new objects' labels are only scored: shifted by one colour, no first choice is right
    shifted = new_truth.assign(colour=colours[(np.arange(30) + 1) % 3])
    (row,) = clean_label_accuracy(train, train_truth, new, shifted)
    assert row["top_1"] == 0.0
