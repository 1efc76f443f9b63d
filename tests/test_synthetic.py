"""Tests of the embedded synthetic RGB-D dataset generator."""

from __future__ import annotations

import unicodedata
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

from udm.core.artifacts import SCHEMAS
from udm.core.errors import InputError
from udm.data.synthetic.generate import generate_synthetic, instance_colours
from udm.data.synthetic.lexicon import inflect
from udm.data.synthetic.params import default_params, resolve_params
from udm.data.synthetic.realism import description_stats, filler_words, instance_reach, instances_using, spread_stats
from udm.report.contact_sheet import write_contact_sheet
from udm.text.tokenize import tokenize_descriptions

LANGS = ["en", "es", "hi"]
SMALL = {
    "classes": ["banana", "cube", "cabbage", "eggplant"],
    "n_instances": 16,
    "views": {"min": 2, "mean": 3, "max": 4},
    "descriptions_per_instance": {"en": [5, 8, 10], "es": [5, 8, 10], "hi": [5, 8, 10]},
    "image_size": 64,
}


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    out_dir = tmp_path_factory.mktemp("default")
    return out_dir, generate_synthetic({}, LANGS, 11, out_dir / "images")


def _small(tmp_path: Path, name: str, seed: int = 3):
    return generate_synthetic(SMALL, LANGS, seed, tmp_path / name)


def test_tables_have_schema_columns(default_run):
    _, out = default_run
    for name in ("instances", "images", "descriptions", "ground_truth", "concept_categories"):
        assert tuple(out[name].columns) == SCHEMAS[name][0], name


def test_default_counts(default_run):
    _, out = default_run
    inst = out["instances"]
    assert len(inst) == 72 and inst["class"].nunique() == 18
    assert (inst.groupby("class").size() == 4).all()
    views = out["images"].groupby("instance_id").size()
    assert views.min() >= 2 and views.max() <= 6
    assert abs(views.mean() - 4.5) < 0.1
    assert len(out["images"]) == 324
    assert set(inst["class"]) >= {"arch", "semicylinder", "banana", "tomato"}


def test_ids_consistent_and_files_exist(default_run):
    _, out = default_run
    inst_ids = set(out["instances"].instance_id)
    images = out["images"]
    assert images.image_id.is_unique
    assert set(images.instance_id) == inst_ids
    for path in list(images.rgb_path) + list(images.depth_path):
        assert Path(path).is_file(), path
    d = out["descriptions"]
    assert d.description_id.is_unique
    assert set(d.instance_id) <= inst_ids
    for iid, image_id in zip(images.instance_id, images.image_id):
        assert image_id.startswith(iid + "_")
    assert set(out["ground_truth"].instance_id) == inst_ids


def test_images_differ_across_views_and_depth_is_sane(default_run):
    _, out = default_run
    banana = out["images"][out["images"].instance_id == "banana_1"].sort_values("view")
    rgbs = [cv2.imread(p, cv2.IMREAD_COLOR) for p in banana.rgb_path]
    assert rgbs[0].shape == (128, 128, 3) and rgbs[0].dtype == np.uint8
    assert np.abs(rgbs[0].astype(int) - rgbs[1].astype(int)).mean() > 5
    for path in out["images"].depth_path[:40]:
        depth = cv2.imread(path, cv2.IMREAD_UNCHANGED)
        assert depth.dtype == np.uint16 and depth.shape == (128, 128)
        valid = depth[depth > 0]
        near = valid[valid < 1200]
        assert 0.05 < len(near) / depth.size < 0.9, path  # the object fills part of the crop
        assert 550 <= near.min() and near.max() <= 1000, path
        assert valid.max() >= 1400  # far background
        assert (depth == 0).sum() > 0  # holes exist


def test_every_language_present_and_devanagari_nfc(default_run):
    _, out = default_run
    d = out["descriptions"]
    assert set(d.language) == set(LANGS)
    hi = d[d.language == "hi"].text
    assert all(unicodedata.is_normalized("NFC", t) for t in hi)
    assert all(any("\u0900" <= ch <= "\u097f" for ch in t) for t in hi)
    assert not any("{" in t for t in d.text)  # no unfilled template markers


def test_inflection_agrees_with_gender():
    assert [inflect("हर{aa}", "hi", g, o) for g, o in (("m", False), ("f", False), ("m", True))] == ["हरा", "हरी", "हरे"]
    assert inflect("लाल", "hi", "f") == "लाल"
    assert [inflect("roj{o}", "es", g) for g in "mf"] == ["rojo", "roja"]


def test_ground_truth_agreement_and_categories(default_run):
    _, out = default_run
    gt = out["ground_truth"]
    eggplant = gt[(gt.language == "es") & gt.instance_id.str.startswith("eggplant_")]
    assert set(eggplant.colour) == {"morada"} and set(eggplant.object) == {"berenjena"}
    cabbage_hi = gt[(gt.language == "hi") & gt.instance_id.str.startswith("cabbage_")]
    assert set(cabbage_hi.colour) <= {"हरी", "बैंगनी"}  # गोभी is feminine
    banana_hi = gt[(gt.language == "hi") & gt.instance_id.str.startswith("banana_")]
    assert set(banana_hi.colour) <= {"हरा", "पीला"}  # केला is masculine
    assert set(gt[gt.language == "en"].colour) <= {
        "yellow",
        "blue",
        "green",
        "red",
        "orange",
        "purple",
        "white",
        "brown",
    }
    cats = out["concept_categories"]
    assert cats.groupby("language").token.apply(lambda s: s.is_unique).all()
    assert set(cats.category) == {"colour", "shape", "object"}
    known = set(zip(cats.language, cats.token))
    for col in ("colour", "object", "shape"):
        for lang, word in zip(gt.language, gt[col]):
            assert (lang, word) in known, (lang, word)
            assert len(word.split()) == 1
    # colour alone does not identify a class: every colour but brown (potatoes,
    # as in the real data) is worn by several classes
    colours = instance_colours(out["instances"], 11)
    cls = dict(zip(out["instances"].instance_id, out["instances"]["class"]))
    classes_per_colour = pd.Series({c: {cls[i] for i, v in colours.items() if v == c} for c in set(colours.values())})
    assert (classes_per_colour.drop("brown").apply(len) >= 2).all()
    assert len(classes_per_colour["yellow"]) >= 5 and len(classes_per_colour["green"]) >= 5


def test_description_statistics_match_config(default_run):
    _, out = default_run
    p = default_params("default")
    colours = instance_colours(out["instances"], 11)
    stats = {lang: description_stats(out["descriptions"], out["instances"], colours, lang) for lang in LANGS}
    en = stats["en"]
    assert abs(en["share_name_class"] - p["p_name_class"]) < 0.06
    assert abs(en["share_true_colour"] - p["p_true_colour"]) < 0.06
    assert abs(en["share_wrong_colour"] - p["p_wrong_colour"]) < 0.05
    for lang in LANGS:
        lo, mean, hi = p["descriptions_per_instance"][lang]
        assert lo <= stats[lang]["per_instance_min"] and stats[lang]["per_instance_max"] <= hi
        assert abs(stats[lang]["per_instance_mean"] - mean) < 3
        assert abs(stats[lang]["words_per_description"] - p["words_per_description"][lang]) < 0.35
        assert 0.3 < stats[lang]["hapax_share"] < 0.6
    # annotators describe several instances and differ in habits
    d = out["descriptions"][out["descriptions"].language == "en"]
    per_annotator = d.groupby("annotator").instance_id.nunique()
    assert per_annotator.median() >= 3
    assert d.text.str.contains(r"\bapple\b").any()  # class confusions happen


def test_per_instance_spread_resembles_real_data(default_run):
    """DATA-FACTS: "red" reaches 25 of 72 instances, "yellow" 28, "cube" 23;
    filler words do not reach every instance; wrong colours concentrate."""
    _, out = default_run
    d = out["descriptions"]
    tokens = tokenize_descriptions(d[d.language == "en"], "en")
    s = spread_stats(tokens, ("red", "yellow", "cube"), filler_words("en"))
    assert 18 <= s["instances_using_red"] <= 32, s
    assert 20 <= s["instances_using_yellow"] <= 36, s
    assert 15 <= s["instances_using_cube"] <= 30, s
    assert s["max_filler_instances"] <= 55, s
    assert 300 <= s["types_on_3_or_more_instances"] <= 550, s
    assert s["instances_using_red"] == instances_using(tokens, "red")
    # wrong colours are concentrated: the quarter of instances given a wrong
    # colour most often carries most of the wrong-colour descriptions
    colours = instance_colours(out["instances"], 11)
    palette = {"yellow", "blue", "green", "red", "orange", "purple", "white", "brown", "black", "grey", "pink"}
    wrong = tokens.apply(lambda r: bool(set(r.tokens) & (palette - {colours[r.instance_id]})), axis=1)
    per_instance = wrong.groupby(tokens.instance_id).sum().sort_values(ascending=False)
    assert per_instance.iloc[:18].sum() > 0.5 * per_instance.sum()
    assert (per_instance <= 2).sum() >= 15  # many instances are (almost) never given a wrong colour


def test_instances_using_counts_instances_not_descriptions():
    tokens = pd.DataFrame(
        {
            "description_id": ["d1", "d2", "d3", "d4"],
            "instance_id": ["a_1", "a_1", "b_1", "c_1"],
            "tokens": [["red", "cube"], ["red"], ["blue"], []],
        }
    )
    assert instances_using(tokens, "red") == 1
    assert instances_using(tokens, "green") == 0
    reach = instance_reach(tokens)
    assert reach.to_dict() == {"blue": 1, "cube": 1, "red": 1}
    s = spread_stats(tokens, ("red",), fillers=("cube", "blue"))
    assert s["instances_using_red"] == 1 and s["max_filler_instances"] == 1
    assert s["types_on_3_or_more_instances"] == 0


def test_same_seed_identical_other_seed_differs(tmp_path):
    a, b, c = _small(tmp_path, "a"), _small(tmp_path, "b"), _small(tmp_path, "c", seed=4)
    for name in a:
        left, right = a[name].copy(), b[name].copy()
        if name == "images":
            for col in ("rgb_path", "depth_path"):
                left[col] = [Path(p).relative_to(tmp_path / "a").as_posix() for p in left[col]]
                right[col] = [Path(p).relative_to(tmp_path / "b").as_posix() for p in right[col]]
        pd.testing.assert_frame_equal(left, right)
    for pa, pb in zip(
        a["images"].rgb_path.tolist() + a["images"].depth_path.tolist(),
        b["images"].rgb_path.tolist() + b["images"].depth_path.tolist(),
    ):
        assert Path(pa).read_bytes() == Path(pb).read_bytes()
    assert not a["descriptions"].text.equals(c["descriptions"].text)
    first_a, first_c = a["images"].rgb_path[0], c["images"].rgb_path[0]
    assert Path(first_a).read_bytes() != Path(first_c).read_bytes()


def test_small_custom_params(tmp_path):
    out = _small(tmp_path, "s")
    assert sorted(out["instances"]["class"].unique()) == sorted(SMALL["classes"])
    assert len(out["images"]) == 48
    img = cv2.imread(out["images"].rgb_path[0], cv2.IMREAD_COLOR)
    assert img.shape == (64, 64, 3)
    counts = out["descriptions"].groupby(["language", "instance_id"]).size()
    assert counts.min() >= 5 and counts.max() <= 10


def test_relative_image_dir_gives_relative_paths(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = generate_synthetic({**SMALL, "classes": ["cube"], "n_instances": 4}, ["en"], 1, "imgs")
    assert all(not Path(p).is_absolute() and p.startswith("imgs") for p in out["images"].rgb_path)
    assert set(out["descriptions"].language) == {"en"}


def test_unknown_or_bad_params_raise_input_error():
    with pytest.raises(InputError, match="colour_noise"):
        resolve_params({"colour_noise": 0.3})
    with pytest.raises(InputError, match="de"):
        resolve_params({"words_per_description": {"de": 5.0}})
    with pytest.raises(InputError, match="preset"):
        resolve_params({"preset": "huge"})
    with pytest.raises(InputError, match="p_wrong_colour"):
        resolve_params({"p_wrong_colour": 1.5})
    with pytest.raises(InputError, match="classes"):
        resolve_params({"classes": ["unicorn"]})
    with pytest.raises(InputError, match="confusable_colours_max"):
        resolve_params({"confusable_colours_max": 2.5})
    with pytest.raises(InputError, match="wrong_colour_instance_concentration"):
        resolve_params({"wrong_colour_instance_concentration": 0})
    with pytest.raises(InputError, match="p_wrong_colour_random"):
        resolve_params({"p_wrong_colour_random": -0.1})
    with pytest.raises(InputError, match="languages"):
        generate_synthetic({}, ["fr"], 1, "unused")


def test_large_preset_defaults():
    p = default_params("large")
    assert p["n_instances"] == 300 and p["views"] == {"min": 5, "mean": 5.0, "max": 5}
    assert len(resolve_params({"preset": "large"})) == len(default_params("default"))


def test_contact_sheet(tmp_path):
    out = _small(tmp_path, "sheet")
    path = tmp_path / "sheet" / "contact.png"
    write_contact_sheet(out["images"], out["instances"], path, columns=4)
    sheet = cv2.imread(str(path), cv2.IMREAD_COLOR)
    assert sheet.shape == ((128 + 14) * 4, 2 * 128 * 4, 3)
    assert not list(path.parent.glob(".*.tmp"))
    # the depth half of the first tile shows a colour-mapped object, not a flat image
    assert sheet[14:142, 128:256].std() > 20


@pytest.mark.parametrize("shape", [(480, 640), (128, 128), (97, 301), (20, 20)])
def test_depth_tile_is_the_full_rendering_sampled(shape):
    from udm.report.contact_sheet import TILE, depth_colormap

    rng = np.random.default_rng(shape[0])
    depth = rng.integers(600, 1100, size=shape).astype(np.uint16)  # object relief
    depth[rng.random(shape) < 0.2] = 0  # missing
    depth[rng.random(shape) < 0.3] = 2500  # background
    full = cv2.resize(depth_colormap(depth), (TILE, TILE), interpolation=cv2.INTER_NEAREST)
    np.testing.assert_array_equal(depth_colormap(depth, size=TILE), full)
    empty = np.zeros(shape, np.uint16)
    assert not depth_colormap(empty, size=TILE).any()


@pytest.mark.parametrize("n", [1, 2, 3, 7, 8, 9, 16, 40])
def test_pick_draws_exactly_what_generator_choice_draws(n):
    from udm.data.synthetic.annotators import _pick

    weights = np.random.default_rng(n).gamma(0.3, size=n) + 1e-9
    items = [f"w{i}" for i in range(n)]
    fast, reference = np.random.default_rng(7), np.random.default_rng(7)
    for w in (weights, list(weights * 3.7)):
        for _ in range(200):
            ref = np.asarray(w, float)
            assert _pick(fast, items, w) == items[int(reference.choice(n, p=ref / ref.sum()))]
    assert fast.random() == reference.random()  # the same number of draws
