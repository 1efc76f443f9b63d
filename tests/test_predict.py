"""Using what was learned: the saved per-fold classifiers reproduce the stored
test probabilities, the final models (`models`) and predictions on freshly
generated objects (`predict`), and the errors bad prediction input gets."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
import yaml

from udm.core.artifacts import read_table
from udm.core.config import validated
from udm.core.deploy import FINAL_FOLD, Deploy
from udm.core.errors import InputError
from udm.core.plan import Plan
from udm.data.new_objects import check_columns, read_new_images, require_depth
from udm.data.synthetic.generate import generate_synthetic
from udm.evaluation.ranking import top_k_rates
from udm.models.deploy.apply import embed_with
from udm.models.training.saved import EMBEDDING_INPUT, FEATURES_INPUT, score

REPO = Path(__file__).resolve().parents[1]
TINY_CONFIG = REPO / ".test" / "config" / "config.yaml"
TINY = yaml.safe_load(TINY_CONFIG.read_text())
LAYOUT = {
    "root": "new_objects",
    "rgb_pattern": "{class}/{instance}/{image}_rgb.png",
    "depth_pattern": "{class}/{instance}/{image}_depth.png",
}
KEYS = ["language", "negatives", "fraction", "fold", "concept", "method", "latent_dim", "vae_seed"]


def snakemake(workdir: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "snakemake", *args, "--cores", "2", "--snakefile", str(REPO / "Snakefile")]
    cmd += ["--directory", str(workdir)]
    result = subprocess.run(cmd, capture_output=True, text=True, cwd=workdir)
    if check and result.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}")
    return result


def predict_config(workdir: Path, name: str, **spec) -> Path:
    path = workdir / f"{name}.yaml"
    path.write_text(yaml.safe_dump({"predict": {"name": name, "dataset": "tiny", **spec}}))
    return path


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The tiny config's classifiers, its final models, and predictions on
    new objects of the same classes drawn with another synthetic seed."""
    workdir = tmp_path_factory.mktemp("predict")
    spec = TINY["datasets"]["tiny"]
    new = generate_synthetic(spec["synthetic"], ["en"], TINY["seed"] + 1000, workdir / "new_objects")
    config = predict_config(workdir, "fresh", images=LAYOUT, words=["red", "yellow", "banana", "cube"])
    targets = ["results/tiny/classifiers/kernel.parquet", "models", "predict"]
    snakemake(workdir, *targets, "--configfile", str(TINY_CONFIG), str(config))
    return workdir, new


def test_saved_classifiers_reproduce_the_stored_test_probabilities(run):
    """Every full-data classifier, loaded from the saved artifacts (UDM: with the
    saved VAE state, encoding the features as the pretraining job does),
    scores its test images as the pipeline did, within 1e-6."""
    workdir, _ = run
    r = workdir / "results" / "tiny"
    classifiers = read_table(r / "classifiers" / "kernel.parquet", "classifiers")
    standardization = read_table(r / "classifiers" / "kernel_standardization.parquet", "standardization")
    predictions = read_table(r / "predictions" / "kernel.parquet", "predictions")
    features = read_table(r / "features" / "kernel.parquet", "feature_table")
    names = [c for c in features.columns if "__" in c]
    assert set(classifiers["method"]) == {"lr", "predefined", "udm"}
    torch.set_num_threads(1)  # as the pretraining job
    worst = {}
    full = classifiers[classifiers["fraction"] == 1.0]
    for fold, rows in full.groupby("fold"):
        # every image, in one batch and image_id order, as the pretraining job embedded them
        inputs = {(FEATURES_INPUT, None, None): (names, features[names].to_numpy(dtype=np.float32))}
        for (latent, seed, subset), _ in rows.dropna(subset=["latent_dim"]).groupby(
            ["latent_dim", "vae_seed", "vae_subset"]
        ):
            state = torch.load(r / "models" / "vae" / "kernel" / subset / f"latent{latent}.pt", weights_only=True)
            cols = [f"mu__{i}" for i in range(latent)] + [f"sigma__{i}" for i in range(latent)]
            inputs[(EMBEDDING_INPUT, int(latent), int(seed))] = (
                cols,
                embed_with(state[(fold, latent, seed)], features, "vae"),
            )
        rows = rows.reset_index(drop=True)
        P = score(rows, standardization[standardization["fraction"] == 1.0], inputs)
        got = pd.DataFrame({k: np.repeat(rows[k].to_numpy(), len(features)) for k in KEYS})
        got["image_id"] = np.tile(features["image_id"].to_numpy(), len(rows))
        got["reloaded"] = P.reshape(-1)
        stored = predictions[(predictions["fraction"] == 1.0) & (predictions["fold"] == fold)]
        both = stored.merge(got, on=[*KEYS, "image_id"], how="left")
        assert both["reloaded"].notna().all()
        for method, m in both.groupby("method"):
            worst[method] = max(worst.get(method, 0.0), float((m["probability"] - m["reloaded"]).abs().max()))
    assert max(worst.values()) < 1e-6, worst


def test_every_prediction_has_its_saved_classifier(run):
    workdir, _ = run
    r = workdir / "results" / "tiny"
    classifiers = read_table(r / "classifiers" / "kernel.parquet", "classifiers")
    predictions = read_table(r / "predictions" / "kernel.parquet", "predictions")
    predicted = predictions[KEYS].drop_duplicates()
    assert len(predicted) == len(classifiers)
    assert len(predicted.merge(classifiers[KEYS], on=KEYS)) == len(classifiers)
    udm = classifiers[classifiers["method"] == "udm"]
    assert (udm["vae_subset"] == "all").all() and udm["coef"].map(len).eq(2 * udm["latent_dim"]).all()
    predefined = classifiers[classifiers["method"] == "predefined"]
    assert predefined["group"].isin(["color", "shape", "object"]).all()


def test_final_models_learn_from_every_instance_and_never_from_new_images(run):
    workdir, _ = run
    final = workdir / "results" / "tiny" / "models" / "final" / "kernel"
    classifiers = read_table(final / "classifiers.parquet", "classifiers")
    standardization = read_table(final / "standardization.parquet", "standardization")
    labels = read_table(final.parent / "labels" / "en.parquet", "labels")
    assert set(classifiers["method"]) == {"lr", "udm"} and (classifiers["fold"] == FINAL_FOLD).all()
    assert set(classifiers.loc[classifiers["method"] == "udm", "latent_dim"]) == {50}
    assert set(classifiers["concept"]) == set(labels["concept"])
    assert labels["instance_id"].nunique() == TINY["datasets"]["tiny"]["synthetic"]["n_instances"]
    # the feature standardization is that of the dataset's own images, all of them
    features = read_table(workdir / "results" / "tiny" / "features" / "kernel.parquet", "feature_table")
    row = standardization[standardization["input"] == "features"].iloc[0]
    np.testing.assert_allclose(row["mean"], features[list(row["columns"])].to_numpy(np.float64).mean(axis=0))
    states = torch.load(final / "vae.pt", weights_only=True)
    assert list(states) == [(FINAL_FOLD, 50, 0)]


def test_predict_writes_probabilities_top_words_retrieval_and_figures(run):
    workdir, new = run
    out = workdir / "results" / "tiny" / "predict"
    probabilities = read_table(out / "fresh.parquet", "word_probabilities")
    n_images, n_concepts = len(new["images"]), probabilities["concept"].nunique()
    assert probabilities["image_id"].nunique() == n_images
    assert len(probabilities) == n_images * n_concepts * 2  # lr and UDM-50
    assert probabilities["probability"].between(0, 1).all()
    top = pd.read_csv(out / "fresh.csv")
    assert top.groupby(["image_id", "method"])["rank"].apply(lambda r: list(r) == [1, 2, 3, 4, 5]).all()
    # rank 1 is the best score of the configured ranking (predict.rank_by)
    first = probabilities[probabilities["rank"] == 1].set_index(["method", "image_id"])["score"]
    assert (probabilities.groupby(["method", "image_id"])["score"].max() == first).all()
    assert set(probabilities["rank_by"]) == {"log_odds"}
    # every image's best colour and object word, on each of its rows
    colour = (
        probabilities[probabilities["category"] == "colour"].sort_values("rank").drop_duplicates(["method", "image_id"])
    )
    best = colour.set_index(["method", "image_id"])["concept"]
    got = top.drop_duplicates(["method", "image_id"]).set_index(["method", "image_id"])["top_colour"]
    assert (got == best.reindex(got.index)).all()
    assert {"top_object", "top_shape", "calibrated", "base_rate", "common"} <= set(top.columns)
    ranked = pd.read_csv(out / "fresh_retrieval.csv")
    assert list(dict.fromkeys(ranked["concept"])) == ["red", "yellow", "banana", "cube"]
    assert (ranked["method"] == "udm").all() and len(ranked) == 4 * n_images
    for name in ("fresh_contact_sheet.png", "fresh_retrieval.png"):
        assert (out / name).stat().st_size > 10_000


def test_top5_rates_on_new_objects_beat_the_frequency_ranking(run):
    workdir, new = run
    r = workdir / "results" / "tiny"
    probabilities = read_table(r / "predict" / "fresh.parquet", "word_probabilities")
    summary = read_table(r / "models" / "final" / "kernel" / "summary.parquet", "classifier_summary")
    rates = top_k_rates(probabilities, summary, new["ground_truth"], k=5)
    (workdir / "top5.json").write_text(json.dumps(rates, indent=2))
    print("top-5 rates on new objects:", json.dumps(rates))
    frequency = (rates["frequency_colour"] + rates["frequency_object"]) / 2
    for method in ("lr", "udm"):
        assert (rates[f"{method}_colour"] + rates[f"{method}_object"]) / 2 > frequency, rates


def test_final_models_are_calibrated_on_out_of_fold_probabilities_only(run):
    """LR's maps come from the final setting's own cross-validation
    (cross_validate_final_models); the tiny config's experiments pretrain no
    VAE of UDM-50, so UDM keeps its raw probability (source none); the
    held-out ECE table covers what was calibrated."""
    workdir, _ = run
    r = workdir / "results" / "tiny"
    maps = read_table(r / "models" / "final" / "kernel" / "calibration.parquet", "calibration")
    lr, udm = maps[maps["method"] == "lr"], maps[maps["method"] == "udm"]
    assert set(lr["source"]) <= {"concept", "pooled"} and (lr["source"] == "concept").any()
    assert (udm["source"] == "none").all() and (udm["kind"] == "identity").all()
    assert (lr["n_oof"] > 0).any() and lr["base_rate"].between(0, 1, inclusive="neither").all()
    probabilities = read_table(r / "predict" / "fresh.parquet", "word_probabilities")
    rows = probabilities[probabilities["method"] == "udm"]
    np.testing.assert_allclose(rows["calibrated"], rows["probability"], rtol=1e-6)
    table = pd.read_csv(r / "tables" / "calibration.csv")
    assert table["method"].tolist() == ["lr"]
    assert table["ece_calibrated"].iloc[0] < table["ece_raw"].iloc[0], table
    assert (r / "figures" / "calibration.png").stat().st_size > 10_000


def test_predict_from_a_feature_table_and_column_errors(run, tmp_path):
    """A feature table instead of images: the training images' own features
    give their words; a table missing a column or with one too many stops
    with an error naming that column."""
    workdir, _ = run
    features = read_table(workdir / "results" / "tiny" / "features" / "kernel.parquet", "feature_table")
    table = features.drop(columns="instance_id").head(10)
    table.to_csv(workdir / "table.csv", index=False)
    spec = {"features": {"path": "table.csv", "id_column": "image_id"}, "leave_out": ["red"], "leave_out_common": True}
    config = predict_config(workdir, "table", **spec)
    snakemake(workdir, "predict", "--configfile", str(TINY_CONFIG), str(config))
    probabilities = read_table(workdir / "results" / "tiny" / "predict" / "table.parquet", "word_probabilities")
    assert probabilities["image_id"].nunique() == 10
    # left-out words stay, flagged and ranked last, and leave the top words
    left = probabilities[probabilities["left_out"]]
    assert set(left["concept"]) == {"red"} | set(probabilities.loc[probabilities["common"], "concept"])
    n_kept = probabilities.loc[~probabilities["left_out"], "concept"].nunique()
    assert (left["rank"] > n_kept).all()
    top = pd.read_csv(workdir / "results" / "tiny" / "predict" / "table.csv")
    assert not set(top["concept"]) & set(left["concept"]) and not set(top["top_colour"]) & set(left["concept"])
    assert not (workdir / "results" / "tiny" / "predict" / "table_contact_sheet.png").exists()

    table.drop(columns="shape__7").to_csv(workdir / "missing.csv", index=False)
    config = predict_config(workdir, "missing", features={"path": "missing.csv", "id_column": "image_id"})
    result = snakemake(workdir, "predict", "--configfile", str(TINY_CONFIG), str(config), check=False)
    assert result.returncode != 0
    assert "missing.csv:columns: column 'shape__7' of the 'kernel' training features is missing" in result.stderr


def test_unreadable_png_in_new_images_stops_with_the_file_named(run):
    workdir, _ = run
    bad = workdir / "bad_objects"
    bad.mkdir()
    for src in sorted((workdir / "new_objects").rglob("*.png"))[:6]:
        dst = bad / src.relative_to(workdir / "new_objects")
        dst.parent.mkdir(parents=True, exist_ok=True)
        dst.write_bytes(src.read_bytes())
    victim = sorted(bad.rglob("*_rgb.png"))[0]
    victim.write_bytes(victim.read_bytes()[:100])  # truncated
    config = predict_config(workdir, "bad", images={**LAYOUT, "root": "bad_objects"})
    result = snakemake(workdir, "predict", "--configfile", str(TINY_CONFIG), str(config), check=False)
    assert result.returncode != 0
    assert f"{victim.relative_to(workdir)}: image file cannot be read" in result.stderr


def test_predict_target_without_a_prediction_config_says_what_to_set(tmp_path):
    result = snakemake(tmp_path, "predict", "-n", "--configfile", str(TINY_CONFIG), check=False)
    assert result.returncode != 0
    assert "the predict target needs config key 'predict'" in result.stdout + result.stderr


# ---- bad input, without the workflow -------------------------------------------------


@pytest.fixture(scope="module")
def new_images(tmp_path_factory):
    root = tmp_path_factory.mktemp("objects")
    params = {**TINY["datasets"]["tiny"]["synthetic"], "classes": ["cube", "lemon"], "n_instances": 8}
    generate_synthetic(params, ["en"], 5, root / "new_objects")
    return root


def test_missing_depth_file_is_named(new_images, tmp_path):
    import shutil

    shutil.copytree(new_images / "new_objects", tmp_path / "new_objects")
    depth = sorted((tmp_path / "new_objects").rglob("*_depth.png"))[3]
    depth.unlink()
    with pytest.raises(InputError, match=f"{depth}: depth file of image"):
        read_new_images({"images": LAYOUT}, base_dir=tmp_path)


def test_images_without_depth_are_refused_by_rgbd_kernel_models(new_images):
    images = read_new_images({"images": {**LAYOUT, "depth_pattern": None}}, base_dir=new_images)
    assert images["depth_path"].isna().all()
    with pytest.raises(InputError, match="trained on RGB-D views"):
        require_depth(images, trained_with_depth=True, feature_set="kernel")
    require_depth(images, trained_with_depth=True, feature_set="cnn")  # the CNN reads RGB only
    require_depth(images, trained_with_depth=False, feature_set="kernel")


def test_column_check_names_the_first_missing_extra_or_misplaced_column():
    expected = ["a__0", "a__1", "b__0"]
    check_columns(expected, expected, "t.csv", "the training table")
    with pytest.raises(InputError, match="column 'a__1' of the training table is missing"):
        check_columns(["a__0", "b__0"], expected, "t.csv", "the training table")
    with pytest.raises(InputError, match="column 'c__0' is not a column of the training table"):
        check_columns([*expected, "c__0"], expected, "t.csv", "the training table")
    with pytest.raises(InputError, match="column 'b__0' is column 2, where the training table has 'a__1'"):
        check_columns(["a__0", "b__0", "a__1"], expected, "t.csv", "the training table")
    # named columns (<group>__<i>): groups in any order, each group's columns in order
    check_columns(["b__0", "a__0", "a__1"], expected, "t.csv", "the training table", ordered=False)
    with pytest.raises(InputError, match="column 'a__1' is column 1 of group 'a'"):
        check_columns(["a__1", "b__0", "a__0"], expected, "t.csv", "the training table", ordered=False)


def deploy(predict: dict, models: dict | None = None) -> Deploy:
    config = validated({**TINY, "predict": {"name": "p", "dataset": "tiny", **predict}, "models": models or {}})
    return Deploy(config, Plan(config))


def test_predict_config_defaults_and_errors():
    spec = deploy({"images": LAYOUT}).predict
    assert (spec["feature_set"], spec["language"], spec["method"]) == ("kernel", "en", "udm")
    assert deploy({"images": LAYOUT}, {"methods": ["lr"]}).predict["method"] == "lr"
    with pytest.raises(InputError, match="exactly one of 'images'"):
        deploy({"images": LAYOUT, "features": {"path": "x.csv", "id_column": "id"}})
    with pytest.raises(InputError, match="predict.method"):
        deploy({"images": LAYOUT, "method": "predefined"})
    with pytest.raises(InputError, match="predict.dataset"):
        deploy({"images": LAYOUT, "dataset": "nope"})
    with pytest.raises(InputError, match="external feature table"):
        deploy({"images": LAYOUT, "feature_set": "external"})
