"""The per-job classifier driver on small hand-built frames."""

import numpy as np
import pandas as pd
import pytest
from threadpoolctl import threadpool_limits

from udm.core.artifacts import frame_of
from udm.core.config import defaults
from udm.core.errors import InputError
from udm.models.training.driver import TrainingRequest, train
from udm.models.training.folds import cross_validation_folds
from udm.models.training.saved import FEATURES_INPUT

GROUPS = {"color": 3, "shape": 4, "object": 5}
CLASSES = ["apple", "banana", "cube", "lime"]
# concept -> classes whose instances are positive
CONCEPTS = {"red": ["apple", "cube"], "round": ["apple", "lime"], "banana": ["banana"], "thing": ["cube", "lime"]}
CATEGORIES = {"red": "colour", "round": "shape", "banana": "object"}  # "thing": none
LATENT = [2, 3]
CLASSIFIER = defaults("classifier")  # batched solver, C=1, balanced


def train_and_predict(*, images, folds, train_image_ids, sources=None, return_models=False, **request):
    """One cross-validation run through the fold driver, as the train_classifiers
    stage makes it: (predictions, summary), with return_models also
    (classifiers, standardization)."""
    fold_images = cross_validation_folds(images, folds, train_image_ids, sources)
    result = train(TrainingRequest(images=images, folds=fold_images, sources=sources, **request))
    out = (result.predictions, result.summary)
    return (*out, result.classifiers, result.standardization) if return_models else out


@pytest.fixture(autouse=True)
def one_thread():
    with threadpool_limits(1):
        yield


def make_inputs(seed=0):
    g = np.random.default_rng(seed)
    inst = pd.DataFrame([(f"{c}_{i}", c) for c in CLASSES for i in range(1, 5)], columns=["instance_id", "class"])
    folds = inst.assign(fold=np.tile(np.arange(4), len(CLASSES)).astype("int16"))
    rows = [(f"{i}_1_{v}", i, v) for i in inst["instance_id"] for v in range(1, 4)]
    images = pd.DataFrame(rows, columns=["image_id", "instance_id", "view"])
    images["rgb_path"] = "x.png"
    images["depth_path"] = None
    cls_of = dict(zip(inst["instance_id"], inst["class"]))
    centres = {c: g.normal(size=sum(GROUPS.values())) for c in CLASSES}
    values = np.stack([centres[cls_of[i]] + 0.7 * g.normal(size=sum(GROUPS.values())) for i in images["instance_id"]])
    cols = [f"{grp}__{k}" for grp, n in GROUPS.items() for k in range(n)]
    features = pd.DataFrame(values.astype(np.float32), columns=cols)
    features.insert(0, "instance_id", images["instance_id"].to_numpy())
    features.insert(0, "image_id", images["image_id"].to_numpy())
    fold_of = dict(zip(folds["instance_id"], folds["fold"]))

    embeddings = {}
    for dim in LATENT:
        parts = []
        for f in range(4):
            P = g.normal(size=(values.shape[1], 2 * dim))
            Z = values @ P / 4
            df = pd.DataFrame(
                Z.astype(np.float32), columns=[f"mu__{k}" for k in range(dim)] + [f"sigma__{k}" for k in range(dim)]
            )
            df.insert(0, "train", [fold_of[i] != f for i in images["instance_id"]])
            df.insert(0, "image_id", images["image_id"].to_numpy())
            df.insert(0, "vae_seed", np.int16(0))
            df.insert(0, "latent_dim", np.int16(dim))
            df.insert(0, "fold", np.int16(f))
            parts.append(df)
        embeddings[dim] = pd.concat(parts, ignore_index=True)

    lab, neg = [], []
    for f in range(4):
        for concept, pos_classes in CONCEPTS.items():
            for i in inst["instance_id"]:
                split = "test" if fold_of[i] == f else "train"
                label = int(cls_of[i] in pos_classes)
                lab.append((f, concept, i, split, label, int(g.integers(2, 6)) if label else int(g.integers(0, 2))))
                if split == "train" and not label:
                    for strategy in ("all", "pvdm"):
                        sel = strategy == "all" or (g.random() < 0.6)
                        neg.append((f, strategy, concept, i, float(g.random()), bool(sel)))
    labels = pd.DataFrame(lab, columns=["fold", "concept", "instance_id", "split", "label", "n_mentions"])
    negatives = pd.DataFrame(neg, columns=["fold", "strategy", "concept", "instance_id", "similarity", "selected"])
    # guarantee at least one pvdm negative per (fold, concept)
    first = negatives[negatives["strategy"] == "pvdm"].groupby(["fold", "concept"]).head(1).index
    negatives.loc[first, "selected"] = True
    categories = pd.DataFrame([("en", t, c) for t, c in CATEGORIES.items()], columns=["language", "token", "category"])
    train_image_ids = {
        f: images.loc[[fold_of[i] != f for i in images["instance_id"]], "image_id"].to_numpy() for f in range(4)
    }
    return dict(
        features=features,
        groups=dict(GROUPS),
        embeddings=embeddings,
        images=images,
        folds=folds,
        labels={"en": labels},
        negatives={"en": negatives},
        categories=categories,
        train_image_ids=train_image_ids,
        settings=[
            {"language": "en", "negatives": "pvdm", "methods": ["predefined", "lr", "udm"], "latent_dims": LATENT},
            {"language": "en", "negatives": "all", "methods": ["lr", "udm"], "latent_dims": [2]},
        ],
        params=CLASSIFIER,
        feature_set="classical",
        fraction=1.0,
    )


def predict(**args):
    """`train_and_predict`, with its predictions (an Arrow table) as a frame."""
    pred, *rest = train_and_predict(**args)
    return (frame_of(pred), *rest)


def run(**overrides):
    args = make_inputs()
    args.update(overrides)
    return predict(**args)


@pytest.fixture(scope="module")
def baseline():
    with threadpool_limits(1):
        return run()


def test_every_test_image_and_only_test_images(baseline):
    pred, _ = baseline
    args = make_inputs()
    fold_of = dict(zip(args["folds"]["instance_id"], args["folds"]["fold"]))
    inst_of = dict(zip(args["images"]["image_id"], args["images"]["instance_id"]))
    keys = ["language", "negatives", "fold", "concept", "method", "latent_dim"]
    for (_lang, _strategy, fold, _concept, _method, _dim), g in pred.groupby(keys, dropna=False):
        expected = sorted(i for i, inst in inst_of.items() if fold_of[inst] == fold)
        assert sorted(g["image_id"]) == expected
    # every fold x concept x method of the pvdm setting is there
    pv = pred[pred["negatives"] == "pvdm"]
    got = set(map(tuple, pv[["fold", "concept", "method", "latent_dim"]].astype(str).drop_duplicates().to_numpy()))
    assert len(got) == 4 * (3 * 4 + 3)  # 3 categorized concepts x (pre, lr, udm2, udm3), thing x (lr, udm2, udm3)
    assert len(pred[pred["negatives"] == "all"][["method", "latent_dim"]].drop_duplicates()) == 2


def test_types_and_ranges(baseline):
    pred, summary = baseline
    assert pred["probability"].dtype == np.float32
    assert pred["probability"].between(0, 1).all()
    assert str(pred["latent_dim"].dtype) == "Int16"
    assert pred.loc[pred["method"] != "udm", "latent_dim"].isna().all()
    assert set(pred.loc[pred["method"] == "udm", "latent_dim"]) == {2, 3}
    assert pred["fold"].dtype == np.int16
    assert (pred["fraction"] == 1.0).all() and (pred["features"] == "classical").all()
    # spread: the classifiers learned something, not a constant
    assert pred["probability"].std() > 0.1
    assert len(summary) == 2 * 4 * len(CONCEPTS)
    keys = ["language", "negatives", "fold", "concept"]
    assert summary.equals(summary.sort_values(keys).reset_index(drop=True))
    assert not summary.duplicated(keys).any()


def test_concept_without_category_has_no_predefined(baseline):
    pred, summary = baseline
    assert not ((pred["concept"] == "thing") & (pred["method"] == "predefined")).any()
    row = summary[summary["concept"] == "thing"]
    assert not row["predefined_available"].any() and row["category"].isna().all()
    red = summary[summary["concept"] == "red"]
    assert red["predefined_available"].all() and (red["category"] == "colour").all()


def test_missing_group_makes_predefined_unavailable():
    args = make_inputs()
    args["features"] = args["features"].drop(columns=[f"shape__{k}" for k in range(4)])
    args["groups"] = {"color": 3, "object": 5}
    pred, summary = predict(**args)
    assert not ((pred["concept"] == "round") & (pred["method"] == "predefined")).any()
    assert ((pred["concept"] == "red") & (pred["method"] == "predefined")).any()
    assert not summary.loc[summary["concept"] == "round", "predefined_available"].any()


def test_summary_counts(baseline):
    _, summary = baseline
    args = make_inputs()
    row = summary[(summary["negatives"] == "all") & (summary["fold"] == 0) & (summary["concept"] == "red")].iloc[0]
    # training folds 1-3: apple and cube have 3 training instances each, 3 images each
    assert row["n_pos_instances"] == 6 and row["n_train_pos"] == 18
    assert row["n_train_neg"] == 18  # all 6 training non-positives, 3 images each
    lab = args["labels"]["en"]
    expected = lab[(lab["fold"] == 0) & (lab["concept"] == "red") & (lab["split"] == "train")]["n_mentions"].sum()
    assert row["n_train_mentions"] == expected
    assert summary["trained"].all()


def test_changing_the_test_fold_leaves_training_unchanged(baseline):
    pred, _ = baseline
    args = make_inputs()
    fold_of = dict(zip(args["folds"]["instance_id"], args["folds"]["fold"]))
    changed = [i for i in args["images"]["image_id"] if i.startswith("apple_1_")]  # apple_1 is in fold 0
    assert all(fold_of["apple_1"] == 0 for _ in changed)
    feat = args["features"].copy()
    cols = [c for c in feat.columns if "__" in c]
    feat.loc[feat["image_id"].isin(changed), cols] += 50.0
    emb = {}
    for dim, e in args["embeddings"].items():
        e = e.copy()
        hit = (e["fold"] == 0) & e["image_id"].isin(changed)
        e.loc[hit, [c for c in e.columns if "__" in c]] *= -3.0
        emb[dim] = e
    lab = args["labels"]["en"].copy()  # test-side labels must not matter either
    test_side = lab["split"] == "test"
    lab.loc[test_side, "label"] = 1 - lab.loc[test_side, "label"]
    args.update(features=feat, embeddings=emb, labels={"en": lab})
    new, _ = predict(**args)
    # fold 0's models saw none of it (in folds 1-3 apple_1 is a training image, so those moved)
    fold0 = pred["fold"] == 0
    keep = fold0 & ~pred["image_id"].isin(changed)
    pd.testing.assert_frame_equal(new[keep].reset_index(drop=True), pred[keep].reset_index(drop=True))
    # the changed images' own predictions did move (so the comparison above can fail)
    own = fold0 & ~keep
    assert np.abs(new.loc[own, "probability"].to_numpy() - pred.loc[own, "probability"].to_numpy()).max() > 1e-3


def test_changing_training_features_changes_predictions(baseline):
    pred, _ = baseline
    args = make_inputs()
    feat = args["features"].copy()
    train0 = set(args["train_image_ids"][0])
    hit = feat["image_id"].isin(train0)
    feat.loc[hit, "object__0"] = (np.random.default_rng(9).normal(size=hit.sum()) * 5).astype(np.float32)
    args["features"] = feat
    new, _ = predict(**args)
    sel = (pred["fold"] == 0) & (pred["method"] == "lr")
    assert np.abs(new.loc[sel, "probability"].to_numpy() - pred.loc[sel, "probability"].to_numpy()).max() > 1e-4


def test_predefined_uses_only_its_group(baseline):
    pred, _ = baseline
    args = make_inputs()
    feat = args["features"].copy()
    other = [c for c in feat.columns if c.startswith(("shape__", "object__"))]
    feat[other] = np.random.default_rng(7).normal(size=(len(feat), len(other))).astype(np.float32)
    args["features"] = feat
    new, _ = predict(**args)
    red_pre = (pred["concept"] == "red") & (pred["method"] == "predefined")
    np.testing.assert_array_equal(new.loc[red_pre, "probability"], pred.loc[red_pre, "probability"])
    red_lr = (pred["concept"] == "red") & (pred["method"] == "lr")
    assert np.abs(new.loc[red_lr, "probability"].to_numpy() - pred.loc[red_lr, "probability"].to_numpy()).max() > 1e-3


def test_batched_and_sklearn_solvers_agree(baseline):
    pred, _ = baseline
    ref, _ = run(params={**CLASSIFIER, "solver": "sklearn"})
    assert ref[["concept", "method", "image_id"]].equals(pred[["concept", "method", "image_id"]])
    assert np.abs(ref["probability"].to_numpy(np.float64) - pred["probability"].to_numpy(np.float64)).max() < 1e-4


def test_concept_without_negatives_is_skipped():
    args = make_inputs()
    neg = args["negatives"]["en"].copy()
    neg.loc[(neg["concept"] == "banana") & (neg["fold"] == 1), "selected"] = False
    args["negatives"] = {"en": neg}
    pred, summary = predict(**args)
    assert not ((pred["concept"] == "banana") & (pred["fold"] == 1)).any()
    assert ((pred["concept"] == "banana") & (pred["fold"] == 2)).any()
    row = summary[(summary["concept"] == "banana") & (summary["fold"] == 1)]
    assert (~row["trained"]).sum() == 2 and (row["n_train_neg"] == 0).all()


def test_training_fraction_limits_training_images():
    args = make_inputs()
    kept = {f: ids[::2] for f, ids in args["train_image_ids"].items()}
    args["train_image_ids"] = kept
    args["fraction"] = 0.5
    pred, summary = predict(**args)
    row = summary[(summary["negatives"] == "all") & (summary["fold"] == 0) & (summary["concept"] == "red")].iloc[0]
    inst_of = dict(zip(args["images"]["image_id"], args["images"]["instance_id"]))
    assert row["n_train_pos"] == sum(inst_of[i].split("_")[0] in ("apple", "cube") for i in kept[0])
    assert (pred["fraction"] == 0.5).all()
    # the test side is untouched by the fraction
    assert pred.groupby(["fold", "concept", "method", "latent_dim"], dropna=False).size().min() == 12


def test_test_image_in_training_set_is_rejected():
    args = make_inputs()
    ids = dict(args["train_image_ids"])
    ids[0] = np.append(ids[0], "apple_1_1_1")  # apple_1 is a fold-0 (test) instance
    args["train_image_ids"] = ids
    with pytest.raises(InputError, match="belongs to the test fold"):
        train_and_predict(**args)


def test_bad_params_are_rejected():
    with pytest.raises(InputError, match="solver"):
        run(params={**CLASSIFIER, "solver": "magic"})
    with pytest.raises(InputError, match="C must be"):
        run(params={**CLASSIFIER, "C": 0})


def test_predictions_round_trip_as_artifact(baseline, tmp_path):
    from udm.core.artifacts import read_table, write_table

    pred, _ = baseline
    path = tmp_path / "predictions.parquet"
    write_table(pred, path, "predictions")
    back = read_table(path, "predictions")
    assert back["probability"].dtype == np.float32
    # nulls of the baselines' latent_dim survive (the nullable dtype itself is not
    # stored: write_table drops the pandas metadata, so it reads back as float)
    np.testing.assert_array_equal(back["latent_dim"].isna(), pred["latent_dim"].isna())
    udm = pred["latent_dim"].notna().to_numpy()
    np.testing.assert_array_equal(back["latent_dim"][udm].astype(int), pred["latent_dim"][udm].astype(int))
    np.testing.assert_array_equal(back["probability"].to_numpy(), pred["probability"].to_numpy())
    assert back["image_id"].tolist() == pred["image_id"].tolist()


def test_the_jobs_thread_limit_covers_the_solvers_blas():
    """train_and_predict limits BLAS to one thread per solver call with threadpoolctl,
    which only reaches libraries already loaded: importing the driver must load
    every BLAS the solver uses (scipy's, for the compiled Newton solver).  A
    fresh interpreter, so that no other test has loaded them first."""
    import subprocess
    import sys
    from pathlib import Path

    script = (
        "import numpy as np\n"
        "from udm.models.training import driver as classify\n"
        "from threadpoolctl import threadpool_info, threadpool_limits\n"
        "with threadpool_limits(1):\n"  # as train_and_predict does, then a fit
        "    classify.fit_logistic_batched(np.eye(4), np.array([[1.0, 0, 1, 0]]), np.ones((1, 4)), C=1.0)\n"
        "    print([i['filepath'] for i in threadpool_info() if i['num_threads'] != 1])\n"
    )
    scripts = Path(__file__).resolve().parents[1] / "workflow" / "scripts"
    out = subprocess.run([sys.executable, "-c", script], cwd=scripts, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_predictions_are_in_the_artifacts_row_order(baseline):
    """Built in order (classifiers sorted, then their test images), not sorted:
    the rows must be those of sorting by the artifact's keys."""
    from udm.core.artifacts import order_table

    pred, _ = baseline
    assert pred.equals(order_table(pred.sample(frac=1, random_state=0), "predictions"))


def test_concat_predictions_orders_runs_of_several_fractions():
    from udm.core.artifacts import order_table
    from udm.models.training.layout import concat_predictions

    args = make_inputs()
    parts = []
    for fraction in (1.0, 0.5):  # the stage's order of runs: p100 before p50
        kept = {f: ids[:: int(1 / fraction)] for f, ids in args["train_image_ids"].items()}
        pred, _ = train_and_predict(**{**args, "train_image_ids": kept, "fraction": fraction})
        parts.append(pred)
    merged = frame_of(concat_predictions(parts))
    joined = pd.concat([frame_of(part) for part in parts], ignore_index=True)
    assert not merged.equals(joined)  # the runs did move
    assert merged.equals(order_table(joined, "predictions"))


def test_a_setting_listed_twice_is_rejected():
    args = make_inputs()
    with pytest.raises(InputError, match="listed twice"):
        train_and_predict(**{**args, "settings": [args["settings"][1], args["settings"][1]]})
    twice = {**args["settings"][1], "methods": ["lr", "lr"]}
    with pytest.raises(InputError, match="listed twice"):
        train_and_predict(**{**args, "settings": [twice]})


def test_two_threads_fit_exactly_what_one_thread_fits(baseline):
    """Threads fit several solver calls at once; each call is independent and its
    BLAS stays on one thread, so nothing may change, bit for bit."""
    pred, summary = baseline
    pred2, summary2 = run(threads=2)
    assert pred2.equals(pred)
    assert summary2.equals(summary)


def test_classifier_rows_of_fits_whose_column_lists_have_one_length():
    """Every fit's `columns` list as one cell per classifier, even when numpy
    could read the lists as a 2-D array (all of one length)."""
    from udm.models.training.saved import Fit, classifier_frame

    def fit(concepts, group, fold, columns):
        k = len(concepts)
        return Fit(
            rows=[("en", "pvdm", c) for c in concepts],
            method="predefined",
            group=group,
            latent_dim=None,
            vae_seed=None,
            fold=fold,
            coef=np.ones((k, 2)),
            intercept=np.zeros(k),
            n_pos=np.full(k, 3),
            n_neg=np.full(k, 5),
            columns=columns,
        )

    fits = [fit(["red", "box"], "color", 0, ["c0", "c1"]), fit(["cup"], "shape", 1, ["c2", "c3"])]
    df = classifier_frame(
        fits, feature_set="kernel", fraction=1.0, categories={("en", "red"): "color"}, vae_subset=None
    )
    by_concept = df.set_index("concept")
    assert by_concept.loc["red", "columns"] == ["c0", "c1"]
    assert by_concept.loc["cup", "columns"] == ["c2", "c3"]
    assert by_concept.loc["cup", "group"] == "shape" and by_concept.loc["red", "category"] == "color"
    assert df["fold"].tolist() == [0, 0, 1] and df["latent_dim"].isna().all()


def test_unscaled_features_reach_the_solver_unscaled(baseline, monkeypatch):
    """`classifier.standardize_features: false` gives LR and the predefined
    baseline the features as extracted (the research code's LR); UDM's input
    is untouched, so its probabilities stay bit for bit."""
    import udm.models.methods.interface as mth

    seen = []
    fit = mth.fit_logistic

    def recording(Xtr, pos, neg, classifier):
        seen.append(Xtr.copy())
        return fit(Xtr, pos, neg, classifier)

    monkeypatch.setattr(mth, "fit_logistic", recording)
    args = make_inputs()
    raw = args["features"].set_index("image_id").loc[np.sort(args["train_image_ids"][0].astype(str))]
    columns = [c for c in raw.columns if "__" in c]
    pred, _, _, scaling = train_and_predict(
        **{**args, "params": {**CLASSIFIER, "standardize_features": False}}, return_models=True
    )
    first = raw[columns].to_numpy(np.float64)
    assert any(X.shape == first.shape and np.array_equal(X, first) for X in seen)  # fold 0's LR, unscaled
    colour = raw[[c for c in columns if c.startswith("color__")]].to_numpy(np.float64)
    assert any(X.shape == colour.shape and np.array_equal(X, colour) for X in seen)  # the colour group's
    rows = scaling[scaling["input"] == FEATURES_INPUT]
    assert len(rows) == 4  # one identity per fold
    assert all((np.asarray(m) == 0).all() and (np.asarray(s) == 1).all() for m, s in zip(rows["mean"], rows["scale"]))
    new, base = frame_of(pred), baseline[0]
    udm = (base["method"] == "udm").to_numpy()
    np.testing.assert_array_equal(new.loc[udm, "probability"], base.loc[udm, "probability"])
    lr = (base["method"] == "lr").to_numpy()
    assert np.abs(new.loc[lr, "probability"].to_numpy() - base.loc[lr, "probability"].to_numpy()).max() > 1e-4


def test_default_settings_standardize_the_features(baseline):
    """The defaults (standardized features, balanced weights) are today's
    results: naming them explicitly changes nothing."""
    pred, _ = run(params={**CLASSIFIER, "standardize_features": True, "class_weight": "balanced"})
    np.testing.assert_array_equal(pred["probability"], baseline[0]["probability"])
    with pytest.raises(InputError, match="classifier.standardize_features"):
        run(params={**CLASSIFIER, "standardize_features": "no"})
    with pytest.raises(InputError, match="classifier.class_weight"):
        run(params={**CLASSIFIER, "class_weight": "tiles"})
