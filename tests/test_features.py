"""Unit tests of udm.features: kernel features, CNN features, combining tables."""

from __future__ import annotations

import cv2
import numpy as np
import pandas as pd
import pytest

from udm.core.artifacts import read_feature_tables, write_table
from udm.core.config import defaults
from udm.core.errors import InputError
from udm.features import kernel
from udm.features.combine import combine_feature_tables, group_columns, parse_feature_set
from udm.features.segment import load_view, object_mask

KERNEL_PARAMS = defaults("features")["kernel"]
SIZE = 128
BACKGROUND_MM = 1800
OBJECT_MM = 700


def _scene(shape_kind: str, colour_bgr, size=(SIZE, SIZE), background_depth=BACKGROUND_MM, holes=False):
    """An RGB image and a depth map (mm) with one object on a grey background."""
    h, w = size
    rgb = np.full((h, w, 3), 128, np.uint8)
    mask = np.zeros((h, w), np.uint8)
    cy, cx = h // 2, w // 2
    if shape_kind == "disc":
        cv2.circle(mask, (cx, cy), 30, 1, -1)
    elif shape_kind == "square":
        mask[cy - 25 : cy + 25, cx - 25 : cx + 25] = 1
    elif shape_kind == "ellipse":
        cv2.ellipse(mask, (cx, cy), (45, 12), 30, 0, 360, 1, -1)
    rgb[mask > 0] = colour_bgr
    depth = np.full((h, w), background_depth, np.uint16)
    yy, xx = np.mgrid[:h, :w]
    bulge = OBJECT_MM - 0.02 * (900 - (yy - cy) ** 2 - (xx - cx) ** 2).clip(0)  # rounded surface
    depth[mask > 0] = bulge.astype(np.uint16)[mask > 0]
    if holes:
        depth[cy - 3 : cy + 3, cx - 3 : cx + 3] = 0
    return rgb, depth, mask.astype(bool)


def _write(tmp_path, image_id, rgb, depth, instance_id=None):
    rgb_path = tmp_path / f"{image_id}_crop.png"
    cv2.imwrite(str(rgb_path), rgb)
    depth_path = None
    if depth is not None:
        depth_path = tmp_path / f"{image_id}_depthcrop.png"
        cv2.imwrite(str(depth_path), depth)
    return {
        "image_id": image_id,
        "instance_id": instance_id or image_id.rsplit("_", 2)[0],
        "view": 1,
        "rgb_path": str(rgb_path),
        "depth_path": None if depth_path is None else str(depth_path),
    }


RED, BLUE, GREEN = (0, 0, 220), (220, 0, 0), (0, 200, 0)  # BGR


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("views")
    rows = [
        _write(tmp, "red_1_1_1", *_scene("disc", RED)[:2]),
        _write(tmp, "blue_1_1_1", *_scene("square", BLUE)[:2]),
        _write(tmp, "green_1_1_1", *_scene("ellipse", GREEN)[:2]),
        _write(tmp, "blank_1_1_1", np.zeros((SIZE, SIZE, 3), np.uint8), np.zeros((SIZE, SIZE), np.uint16)),
        _write(tmp, "rgbonly_1_1_1", _scene("disc", RED)[0], None),
        _write(tmp, "wide_1_1_1", *_scene("ellipse", GREEN, size=(90, 210))[:2]),
    ]
    images = pd.DataFrame(rows)
    features, groups = extract_kernel_features(images)
    return images, features.set_index("image_id"), groups


def _col(group, name):
    return f"{group}__{kernel.feature_names()[group].index(name)}"


def test_group_sizes_match_documented_layout(scenes):
    _, features, groups = scenes
    assert groups == {"color": 202, "shape": 226, "object": 275}
    assert sum(groups.values()) == 703
    for g, n in groups.items():
        cols = group_columns(features.columns, g)
        assert len(cols) == n == len(kernel.feature_names()[g])
        assert cols[-1] == f"{g}__{n - 1}"
    assert list(features.columns) == ["instance_id"] + [c for g in groups for c in group_columns(features.columns, g)]


def test_values_finite_float32_sorted(scenes):
    images, features, _ = scenes
    X = features.drop(columns="instance_id")
    assert (X.dtypes == np.float32).all()
    assert np.isfinite(X.to_numpy()).all()
    assert list(features.index) == sorted(images["image_id"])


def test_colour_features_separate_red_from_blue_object_only(scenes):
    _, f, _ = scenes
    r, g, b = (_col("color", f"rgb_mean_{i}") for i in range(3))
    # means over the object only: the grey background (0.5) must not leak in
    assert f.loc["red_1_1_1", r] > 0.8 and f.loc["red_1_1_1", b] < 0.05
    assert f.loc["blue_1_1_1", b] > 0.8 and f.loc["blue_1_1_1", r] < 0.05
    assert f.loc["green_1_1_1", g] > 0.7


def test_shape_features_tell_disc_from_elongated_ellipse(scenes):
    _, f, _ = scenes
    elong = _col("shape", "silhouette_12")  # minor / major axis
    assert f.loc["red_1_1_1", elong] > 0.95
    assert f.loc["green_1_1_1", elong] < 0.35
    # disc of radius 30 px at ~700 mm, 570 px focal length: major axis ~ 60*700/570 mm
    major_mm = np.expm1(f.loc["red_1_1_1", _col("shape", "silhouette_14")])
    assert major_mm == pytest.approx(60 * 690 / 570, rel=0.1)
    shape_cols = group_columns(f.columns, "shape")
    disc, ell = f.loc["red_1_1_1", shape_cols], f.loc["green_1_1_1", shape_cols]
    assert np.abs(disc - ell).sum() > 1.0


def test_missing_depth_gives_zero_depth_block_and_flag(scenes):
    _, f, _ = scenes
    has_depth = _col("shape", "has_depth_0")
    assert f.loc["red_1_1_1", has_depth] == 1.0
    assert f.loc["rgbonly_1_1_1", has_depth] == 0.0
    assert f.loc["blank_1_1_1", has_depth] == 0.0
    depth_hog = [_col("shape", f"depth_hog_{i}") for i in range(144)]
    assert (f.loc["rgbonly_1_1_1", depth_hog] == 0).all()
    assert (f.loc["red_1_1_1", depth_hog] != 0).any()
    # the RGB-only view still finds the red disc by colour
    assert f.loc["rgbonly_1_1_1", _col("color", "rgb_mean_0")] > 0.8
    assert f.loc["rgbonly_1_1_1", _col("shape", "silhouette_12")] > 0.95


def test_blank_image_is_finite_and_uses_whole_image(scenes):
    _, f, _ = scenes
    row = f.loc["blank_1_1_1"].drop("instance_id").to_numpy(dtype=np.float64)
    assert np.isfinite(row).all()
    assert f.loc["blank_1_1_1", _col("shape", "silhouette_7")] == pytest.approx(1.0)  # area share


def test_identical_inputs_identical_features(scenes, tmp_path):
    images, f, _ = scenes
    again, _ = extract_kernel_features(images.iloc[::-1].reset_index(drop=True))
    pd.testing.assert_frame_equal(again.set_index("image_id"), f)
    # a copy of the same files under another id gives the same numbers
    copy = images.iloc[[0]].assign(image_id="zcopy_1_1_1")
    twin, _ = extract_kernel_features(copy)
    np.testing.assert_array_equal(twin.iloc[0, 2:].to_numpy(), f.loc["red_1_1_1"].iloc[1:].to_numpy())


@pytest.mark.parametrize("background_depth,holes", [(BACKGROUND_MM, True), (0, False)])
def test_depth_mask_finds_object(tmp_path, background_depth, holes):
    rgb, depth, truth = _scene("ellipse", GREEN, background_depth=background_depth, holes=holes)
    row = _write(tmp_path, "x_1_1_1", rgb, depth)
    view = load_view(row["rgb_path"], row["depth_path"], SIZE)
    mask, source = object_mask(view, 30.0, 0.01)
    assert source == "depth"
    iou = (mask & truth).sum() / (mask | truth).sum()
    assert iou > 0.95


def test_work_size_makes_features_resolution_independent(tmp_path):
    small = _write(tmp_path, "s_1_1_1", *_scene("disc", RED)[:2])
    rgb, depth, _ = _scene("disc", RED)
    big = _write(
        tmp_path,
        "b_1_1_1",
        cv2.resize(rgb, (2 * SIZE, 2 * SIZE), interpolation=cv2.INTER_NEAREST),
        cv2.resize(depth, (2 * SIZE, 2 * SIZE), interpolation=cv2.INTER_NEAREST),
    )
    f, _ = extract_kernel_features(pd.DataFrame([small, big]))
    f = f.set_index("image_id")
    elong, area = _col("shape", "silhouette_12"), _col("shape", "silhouette_7")
    assert f.loc["b_1_1_1", elong] == pytest.approx(f.loc["s_1_1_1", elong], abs=0.02)
    assert f.loc["b_1_1_1", area] == pytest.approx(f.loc["s_1_1_1", area], rel=0.05)
    # the same depths over twice the original pixels: an object twice as large in mm
    major = np.expm1(f.loc[["s_1_1_1", "b_1_1_1"], _col("shape", "silhouette_14")].to_numpy())
    assert major[1] / major[0] == pytest.approx(2.0, rel=0.05)


def test_bad_inputs_raise_input_error(tmp_path, scenes):
    images, _, _ = scenes
    broken = images.iloc[[0]].assign(rgb_path=str(tmp_path / "nope.png"))
    with pytest.raises(InputError, match="nope.png"):
        extract_kernel_features(broken)
    with pytest.raises(InputError, match="expected exactly"):
        extract_kernel_features(images.iloc[[0]], params={"work_sise": 64})
    colour_depth = tmp_path / "depth3.png"
    cv2.imwrite(str(colour_depth), np.zeros((8, 8, 3), np.uint8))
    with pytest.raises(InputError, match="one channel"):
        extract_kernel_features(images.iloc[[0]].assign(depth_path=str(colour_depth)))


def test_relative_paths_resolve_against_base_dir(tmp_path):
    row = _write(tmp_path, "rel_1_1_1", *_scene("disc", RED)[:2])
    row["rgb_path"], row["depth_path"] = "rel_1_1_1_crop.png", "rel_1_1_1_depthcrop.png"
    f, _ = extract_kernel_features(pd.DataFrame([row]), base_dir=tmp_path)
    assert f.shape == (1, 2 + 703)


# ---------------------------------------------------------------- combine


def _table(ids, group, n, seed=0):
    rng = np.random.default_rng(seed)
    df = pd.DataFrame({"image_id": ids, "instance_id": [i.rsplit("_", 2)[0] for i in ids]})
    for j in range(n):
        df[f"{group}__{j}"] = rng.normal(size=len(ids)).astype(np.float32)
    return df, {group: n}


def test_parse_feature_set():
    assert parse_feature_set("kernel+cnn") == ["kernel", "cnn"]
    assert parse_feature_set("external") == ["external"]
    with pytest.raises(InputError, match="resnet"):
        parse_feature_set("kernel+resnet")
    with pytest.raises(InputError, match="twice"):
        parse_feature_set("cnn+cnn")


def test_group_columns_numeric_order():
    cols = ["image_id", "a__10", "a__2", "b__0", "a__0", "ab__1"]
    assert group_columns(cols, "a") == ["a__0", "a__2", "a__10"]


def test_combine_joins_on_image_id():
    ids = ["x_1_1_1", "x_1_1_2", "y_1_1_1"]
    a, ga = _table(ids, "kernelgrp", 3)
    b, gb = _table(ids[::-1], "cnn", 2, seed=1)
    out, groups = combine_feature_tables([(a, ga), (b, gb)])
    assert groups == {"kernelgrp": 3, "cnn": 2}
    assert list(out.columns) == [
        "image_id",
        "instance_id",
        "kernelgrp__0",
        "kernelgrp__1",
        "kernelgrp__2",
        "cnn__0",
        "cnn__1",
    ]
    assert list(out["image_id"]) == sorted(ids)
    # values travel with their image, not their row position
    expect = b.set_index("image_id").loc["y_1_1_1", "cnn__1"]
    assert out.set_index("image_id").loc["y_1_1_1", "cnn__1"] == expect


def test_combine_errors():
    a, ga = _table(["x_1_1_1", "x_1_1_2", "y_1_1_1"], "k", 2)
    b, gb = _table(["x_1_1_1", "z_1_1_9"], "c", 2)
    with pytest.raises(InputError, match=r"2 image\(s\) missing.*x_1_1_2.*1 extra.*z_1_1_9"):
        combine_feature_tables([(a, ga), (b, gb)])
    with pytest.raises(InputError, match="more than one table"):
        combine_feature_tables([(a, ga), (a.copy(), dict(ga))])
    with pytest.raises(InputError, match="should have 5 columns"):
        combine_feature_tables([(a, {"k": 5})])


def load_feature_set(paths):
    return combine_feature_tables(read_feature_tables(paths), names=[str(p) for p in paths])


def extract_kernel_features(images, *, params=None, base_dir=None):
    return kernel.extract_kernel_features(images, params={**KERNEL_PARAMS, **(params or {})}, base_dir=base_dir)


def test_load_feature_set_roundtrip(tmp_path):
    ids = ["x_1_1_1", "y_1_1_1"]
    paths = []
    for name, (df, groups) in {"kernel": _table(ids, "color", 2), "cnn": _table(ids, "cnn", 3, 1)}.items():
        path = tmp_path / f"{name}.parquet"
        write_table(df, path, "feature_table", metadata={"groups": groups})
        paths.append(path)
    out, groups = load_feature_set(paths)
    assert groups == {"color": 2, "cnn": 3}
    assert out.shape == (2, 7)
    bare = tmp_path / "bare.parquet"
    write_table(_table(ids, "color", 2)[0], bare, "feature_table")
    with pytest.raises(InputError, match="groups"):
        load_feature_set([bare])


# ---------------------------------------------------------------- CNN


def test_cnn_features_pretrained_deterministic(tmp_path, caplog):
    torch = pytest.importorskip("torch")
    from udm.features import cnn

    caplog.set_level("INFO", logger="udm.features.cnn")

    rows = [
        _write(tmp_path, "red_1_1_1", *_scene("disc", RED)[:2]),
        _write(tmp_path, "green_1_1_1", *_scene("ellipse", GREEN, size=(90, 210))[:2]),
        _write(tmp_path, "blank_1_1_1", np.zeros((SIZE, SIZE, 3), np.uint8), None),
    ]
    images = pd.DataFrame(rows)
    f1, groups = cnn.extract_cnn_features(images, batch_size=2)
    # the same features whatever the job's threads (the VAE would amplify
    # last-bit differences into different results)
    f2, _ = cnn.extract_cnn_features(images, batch_size=2, threads=2)
    assert groups == {"cnn": 1280}
    assert f1.shape == (3, 2 + 1280) and group_columns(f1.columns, "cnn")[-1] == "cnn__1279"
    X = f1.iloc[:, 2:].to_numpy()
    assert X.dtype == np.float32 and np.isfinite(X).all()
    pd.testing.assert_frame_equal(f1, f2)
    assert np.abs(X[0] - X[1]).mean() > 0.01  # different images, different features
    # progress in the job's log: batches as n of N images
    progress = [r.getMessage() for r in caplog.records if r.getMessage().startswith("cnn features:")]
    assert [m.split(" (")[0] for m in progress[:2]] == ["cnn features: 2 of 3 images", "cnn features: 3 of 3 images"]

    # the packaged ImageNet weights are what the model holds
    model = cnn.load_model()
    state = torch.load(cnn.weights_path(), map_location="cpu", weights_only=True)
    assert set(state) == set(model.state_dict())
    for key in ("_conv_stem.weight", "_conv_head.weight", "_bn1.running_mean"):
        assert torch.equal(model.state_dict()[key], state[key])
    # and, with the documented preprocessing, it recognises a real photo:
    # scikit-learn's sample photo of a Chinese temple -> a building class
    from sklearn.datasets import load_sample_image

    photo = cv2.cvtColor(load_sample_image("china.jpg"), cv2.COLOR_RGB2BGR)
    with torch.inference_mode():
        probs = torch.softmax(model(torch.from_numpy(cnn.preprocess(photo)[None])), dim=1)[0]
    buildings = {442, 497, 538, 663, 698, 832}  # bell cote, church, dome, monastery, palace, stupa
    assert int(probs.argmax()) in buildings and float(probs.max()) > 0.2


def test_feature_stage_stops_on_features_that_are_the_same_for_every_image(tmp_path):
    """Identical (here blank) images give identical kernel features: a clear
    error from the features stage (the merge of the shards, which sees every
    image), not classifiers that all say the same."""
    from udm.stages import extract_features, merge_features

    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((32, 32, 3), 128, np.uint8))
    images = pd.DataFrame(
        {
            "image_id": ["a_1_1_1", "b_1_1_1", "c_1_1_1"],
            "instance_id": ["a_1", "b_1", "c_1"],
            "view": [0, 0, 0],
            "rgb_path": [str(blank)] * 3,
            "depth_path": pd.Series([None] * 3, dtype="str"),
        }
    )
    write_table(images, tmp_path / "images.parquet", "images")
    out = tmp_path / "features" / "kernel.parquet"
    shards = [tmp_path / "features" / "shards" / "kernel" / name for name in ("0-2.parquet", "2-end.parquet")]
    for shard in shards:
        extract_features.main(
            inputs={"images": str(tmp_path / "images.parquet"), "feature_table": ""},
            outputs={"table": str(shard)},
            params={"options": KERNEL_PARAMS},
            wildcards={"base": "kernel", "shard": shard.stem},
        )
    with pytest.raises(InputError, match=r"kernel\.parquet: every one of the 703 feature columns has a single value"):
        merge_features.main(
            inputs={"shards": [str(s) for s in shards]},
            outputs={"table": str(out)},
            params={},
            wildcards={"base": "kernel"},
        )
    assert not out.exists()
