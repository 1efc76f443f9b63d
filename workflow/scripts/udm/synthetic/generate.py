"""Orchestration: params -> instances, rendered views, descriptions, ground truth.

Every random choice is seeded from (seed, what, name) with `udm.seeds.rng`, so an
instance's images and descriptions do not depend on the order of generation,
and the same seed gives byte-identical PNGs and identical tables.
"""

from __future__ import annotations

import copy
import os
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from ..artifacts import atomic_path
from ..errors import InputError
from ..seeds import rng
from .annotators import describe_instances
from .classes import ALL_CLASSES, PALETTE, PRESET_CLASSES, ClassSpec
from .lexicon import COLOURS, NOUNS, SHAPES, head_word, inflect, lexeme_forms, nfc
from .render import sample_view, render_view
from .shapes import MODELS
from .textures import Noise

LANGUAGES = ("en", "es", "hi")

_DEFAULTS: dict = {
    "preset": "default",
    "classes": None,  # None = the preset's classes
    "n_instances": 72,
    "min_instances_per_class": 4,
    "views": {"min": 2, "mean": 4.5, "max": 6},
    "image_size": 128,
    "object_distance_mm": [650, 850],
    "background_mm": [1500, 2000],
    "rgb_noise": 3.0,
    "depth_edge_holes": 0.5,
    "depth_dropout": 0.005,
    "descriptions_per_instance": {"en": [77, 84.0, 87], "es": [54, 70.9, 101], "hi": [63, 79.7, 117]},
    "words_per_description": {"en": 6.2, "es": 5.4, "hi": 7.1},
    "words_sd": 2.0,
    "descriptions_per_annotator": 40,
    "p_name_class": 0.62,
    "p_true_colour": 0.62,
    "p_wrong_colour": 0.16,
    "p_shape_word_block": 0.45,
    "p_shape_word_other": 0.15,
    "p_confusion": 0.08,
    "p_generic_noun": 0.5,
    "p_annotator_no_colour": 0.05,
    "annotator_concentration": 8.0,
    "frame_habit_concentration": 3.0,
    "typo_rate": 0.03,
    "p_habitual_typo": 0.5,
    "p_rare_word": 0.3,
    "rare_word_zipf": 0.3,
    "rare_vocabulary_size": 10,  # unusual words per annotator, drawn Zipf(rare_word_zipf) from the list
    # per-instance spread (DATA-FACTS: "red" in >= 1 description of 25 of 72 instances)
    "wrong_colour_instance_concentration": 2.0,  # Beta concentration of instance wrong-colour propensity
    "confusable_colours_max": 3,  # an instance is mistaken for 1..this many neighbour colours
    "p_wrong_colour_random": 0.01,  # share of wrong colours that are slips to any palette colour
    "word_salience_shape": 0.25,  # Gamma shape of instance weights on fillers / confusion names
    "filler_habit_shape": 0.5,  # Gamma shape of annotator weights on filler words
    "p_capitalized": 0.3,
    "p_full_stop": 0.15,
}

_LARGE = {
    "preset": "large",
    "n_instances": 300,
    "views": {"min": 5, "mean": 5.0, "max": 5},
    "descriptions_per_instance": {"en": [6, 24.9, 34], "es": [6, 24.9, 34], "hi": [6, 24.9, 34]},
    "words_per_description": {"en": 6.9, "es": 6.0, "hi": 7.9},
}

_RANGES = {  # key -> (low, high) for numbers
    "n_instances": (1, 100000), "min_instances_per_class": (1, 1000), "image_size": (32, 1024),
    "rgb_noise": (0, 50), "depth_edge_holes": (0, 1), "depth_dropout": (0, 1), "words_sd": (0, 20),
    "descriptions_per_annotator": (1, 100000), "annotator_concentration": (0.1, 1e6),
    "frame_habit_concentration": (0.01, 1e6), "typo_rate": (0, 0.5), "rare_word_zipf": (0, 5),
    "wrong_colour_instance_concentration": (0.05, 1e6), "confusable_colours_max": (1, 10), "rare_vocabulary_size": (1, 10000),
    "word_salience_shape": (0.01, 1e6), "filler_habit_shape": (0.01, 1e6),
}


def default_params(preset: str = "default") -> dict:
    """The documented defaults of a preset ("default": 72 objects like the
    paper's set; "large": 300 objects / 51 classes like the UW subset)."""
    if preset not in PRESET_CLASSES:
        raise InputError(None, f"synthetic.preset must be one of {sorted(PRESET_CLASSES)}, got {preset!r}")
    out = copy.deepcopy(_DEFAULTS)
    if preset == "large":
        out.update(copy.deepcopy(_LARGE))
    return out


def resolve_params(params: dict | None) -> dict:
    """User overrides merged over the preset's defaults, validated."""
    params = dict(params or {})
    merged = default_params(params.get("preset", "default"))
    unknown = sorted(set(params) - set(merged))
    if unknown:
        raise InputError(None, f"unknown synthetic dataset parameter(s): {', '.join(unknown)}; "
                               f"known: {', '.join(sorted(merged))}")
    for key, value in params.items():
        if isinstance(merged[key], dict):
            if not isinstance(value, dict):
                raise InputError(None, f"synthetic.{key} must be a mapping, got {value!r}")
            bad = sorted(set(value) - set(merged[key]))
            if bad:
                raise InputError(None, f"unknown key(s) in synthetic.{key}: {', '.join(bad)}")
            merged[key] = {**merged[key], **value}
        else:
            merged[key] = value
    _validate(merged)
    return merged


def _validate(p: dict) -> None:
    for key, value in p.items():
        if key.startswith("p_") and not (isinstance(value, (int, float)) and 0 <= value <= 1):
            raise InputError(None, f"synthetic.{key} must be a probability in [0, 1], got {value!r}")
        if key in _RANGES:
            lo, hi = _RANGES[key]
            if not (isinstance(value, (int, float)) and lo <= value <= hi):
                raise InputError(None, f"synthetic.{key} must be a number in [{lo}, {hi}], got {value!r}")
    for key in ("confusable_colours_max", "rare_vocabulary_size"):
        if isinstance(p[key], bool) or not isinstance(p[key], int):
            raise InputError(None, f"synthetic.{key} must be an integer, got {p[key]!r}")
    if p["p_annotator_no_colour"] >= 1:
        raise InputError(None, "synthetic.p_annotator_no_colour must be below 1 (someone has to name colours)")
    for lang, words in p["words_per_description"].items():
        if not (isinstance(words, (int, float)) and 1 <= words <= 100):
            raise InputError(None, f"synthetic.words_per_description.{lang} must be in [1, 100], got {words!r}")
    if p["p_name_class"] + p["p_confusion"] > 1:
        raise InputError(None, "synthetic.p_name_class + synthetic.p_confusion must not exceed 1")
    if p["classes"] is not None:
        bad = [c for c in p["classes"] if c not in ALL_CLASSES]
        if bad or not p["classes"]:
            raise InputError(None, f"synthetic.classes: unknown class(es) {bad}; known: {sorted(ALL_CLASSES)}")
    v = p["views"]
    if not (1 <= v["min"] <= v["mean"] <= v["max"]):
        raise InputError(None, f"synthetic.views needs 1 <= min <= mean <= max, got {v}")
    for lang, triple in p["descriptions_per_instance"].items():
        if len(triple) != 3 or not (1 <= triple[0] <= triple[1] <= triple[2]):
            raise InputError(None, f"synthetic.descriptions_per_instance.{lang} must be [min, mean, max], got {triple}")
    for name in ("object_distance_mm", "background_mm"):
        lo, hi = p[name]
        if not (0 < lo <= hi < 65535):
            raise InputError(None, f"synthetic.{name} must be [low, high] mm, got {p[name]}")
    if p["object_distance_mm"][1] + 300 > p["background_mm"][0]:
        raise InputError(None, "synthetic.background_mm must start at least 300 mm behind the object")


# ---- instances and views ----------------------------------------------------

def make_instances(p: dict, seed: int) -> pd.DataFrame:
    classes = list(p["classes"] or PRESET_CLASSES[p["preset"]])
    n_min = p["min_instances_per_class"]
    total = max(p["n_instances"], n_min * len(classes))
    counts = dict.fromkeys(classes, n_min)
    extra = rng(seed, "instances_per_class").choice(len(classes), size=total - n_min * len(classes))
    for i in extra:
        counts[classes[int(i)]] += 1
    rows = [(f"{c}_{k}", c) for c in classes for k in range(1, counts[c] + 1)]
    return pd.DataFrame(rows, columns=["instance_id", "class"])


def instance_colours(instances: pd.DataFrame, seed: int) -> dict[str, str]:
    """Deal colours within a class by the class's weights (largest remainder),
    so four blocks come out one yellow, blue, green, red; order is seeded."""
    out = {}
    for cls, group in instances.groupby("class", sort=True):
        spec = ALL_CLASSES[cls]
        names = [c for c, _, _ in spec.colours]
        w = np.array([w for _, w, _ in spec.colours], float)
        quota = w / w.sum() * len(group)
        base = np.floor(quota).astype(int)
        order = np.argsort(-(quota - base), kind="stable")
        base[order[: len(group) - base.sum()]] += 1
        deck = [n for n, k in zip(names, base) for _ in range(k)]
        perm = rng(seed, "colours", cls).permutation(len(deck))
        for iid, j in zip(sorted(group.instance_id), perm):
            out[iid] = deck[j]
    return out


def view_counts(instances: pd.DataFrame, views: dict, seed: int) -> dict[str, int]:
    """Views per instance in [min, max] summing to round(mean * n)."""
    lo, mean, hi = views["min"], views["mean"], views["max"]
    ids = list(instances.instance_id)
    g = rng(seed, "view_counts")
    counts = np.array([int(g.integers(lo, hi + 1)) for _ in ids])
    target = int(round(mean * len(ids)))
    while counts.sum() != target:
        step = 1 if counts.sum() < target else -1
        ok = np.flatnonzero((counts + step >= lo) & (counts + step <= hi))
        if not len(ok):
            break
        counts[ok[int(g.integers(len(ok)))]] += step
    return dict(zip(ids, counts.tolist()))


def _albedo(spec: ClassSpec, colour: str, g: np.random.Generator) -> np.ndarray:
    override = next(o for c, _, o in spec.colours if c == colour)
    base = np.array(override if override is not None else PALETTE[colour])
    hsv = cv2.cvtColor(base.astype(np.float32)[None, None], cv2.COLOR_RGB2HSV)[0, 0]
    hsv[0] = (hsv[0] + g.uniform(-6, 6)) % 360
    hsv[1] = np.clip(hsv[1] * g.uniform(0.85, 1.1), 0, 1)
    hsv[2] = np.clip(hsv[2] * g.uniform(0.85, 1.1), 0, 1)
    return cv2.cvtColor(hsv[None, None], cv2.COLOR_HSV2RGB)[0, 0].astype(float)


def _write_png(path: Path, image: np.ndarray) -> None:
    ok, buf = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, 1])
    if not ok:
        raise OSError(f"could not encode {path}")
    tmp = atomic_path(path)
    tmp.write_bytes(buf.tobytes())
    os.replace(tmp, path)


def _instance_model(cls: str, colour: str, seed: int, iid: str):
    """Geometry, texture noise and albedo of one instance (one seeded stream,
    so the description stage can see the same albedo the renderer uses)."""
    g = rng(seed, "instance", iid)
    solids, radius = MODELS[cls](g)
    noise = Noise(g, radius)
    return solids, radius, noise, _albedo(ALL_CLASSES[cls], colour, g)


def instance_albedos(instances: pd.DataFrame, colours: dict[str, str], seed: int) -> dict[str, np.ndarray]:
    """The rendered base albedo (RGB 0..1) of every instance."""
    return {iid: _instance_model(cls, colours[iid], seed, iid)[3]
            for iid, cls in zip(instances.instance_id, instances["class"])}


def render_instances(instances: pd.DataFrame, colours: dict[str, str], p: dict, seed: int,
                     image_dir: str | Path) -> pd.DataFrame:
    """Render and write every view; returns the images table."""
    image_dir = Path(image_dir)
    counts = view_counts(instances, p["views"], seed)
    rows = []
    for iid, cls in zip(instances.instance_id, instances["class"]):
        solids, radius, noise, albedo = _instance_model(cls, colours[iid], seed, iid)
        folder = image_dir / cls / iid
        folder.mkdir(parents=True, exist_ok=True)
        for view in range(1, counts[iid] + 1):
            image_id = f"{iid}_1_{view}"
            gv = rng(seed, "view", image_id)
            v = sample_view(gv, tuple(p["object_distance_mm"]), tuple(p["background_mm"]),
                            p["rgb_noise"], p["depth_edge_holes"], p["depth_dropout"])
            bgr, depth = render_view(solids, radius, albedo, noise, v, gv, p["image_size"])
            rgb_path, depth_path = folder / f"{image_id}_rgb.png", folder / f"{image_id}_depth.png"
            _write_png(rgb_path, bgr)
            _write_png(depth_path, depth)
            rows.append((image_id, iid, view, str(rgb_path), str(depth_path)))
    images = pd.DataFrame(rows, columns=["image_id", "instance_id", "view", "rgb_path", "depth_path"])
    images["view"] = images["view"].astype("int64")
    return images


# ---- ground truth -------------------------------------------------------------

def ground_truth(instances: pd.DataFrame, colours: dict[str, str], languages: list[str]) -> pd.DataFrame:
    """One colour, object and shape word per instance and language, agreeing
    with the canonical noun's gender (es: plátano amarillo; hi: पीला केला)."""
    rows = []
    for lang in languages:
        for iid, cls in zip(instances.instance_id, instances["class"]):
            spec = ALL_CLASSES[cls]
            noun, gender, _ = NOUNS[lang][cls][0]
            colour = inflect(COLOURS[lang][colours[iid]][0], lang, gender)
            obj = head_word(inflect(noun, lang, gender), lang)
            shape = inflect(SHAPES[lang][spec.shape].removeprefix("pre:"), lang, gender)
            rows.append((iid, lang, nfc(colour), nfc(obj), nfc(shape)))
    return pd.DataFrame(rows, columns=["instance_id", "language", "colour", "object", "shape"])


def concept_categories(instances: pd.DataFrame, colours: dict[str, str], languages: list[str]) -> pd.DataFrame:
    """Every ground-truth word with its category, in all its inflected forms
    (rojo/roja, हरा/हरी/हरे, केला/केले).  A word in two categories (en/es
    "orange"/"naranja" is a colour and a fruit) keeps the first of colour,
    shape, object."""
    rows = {}
    for lang in languages:
        for iid, cls in zip(instances.instance_id, instances["class"]):
            spec = ALL_CLASSES[cls]
            noun = NOUNS[lang][cls][0][0]
            head = head_word(noun, lang)
            gender = NOUNS[lang][cls][0][1]
            forms = [("colour", f) for f in lexeme_forms(COLOURS[lang][colours[iid]][0], lang)]
            forms += [("shape", f) for f in lexeme_forms(SHAPES[lang][spec.shape].removeprefix("pre:"), lang)]
            forms += [("object", inflect(head, lang, gender, o)) for o in (False, True)]  # केला, केले
            for category, form in forms:
                rows.setdefault((lang, nfc(form).lower()), []).append(category)
    order = {"colour": 0, "shape": 1, "object": 2}
    out = [(lang, tok, min(cats, key=order.get)) for (lang, tok), cats in sorted(rows.items())]
    return pd.DataFrame(out, columns=["language", "token", "category"])


# ---- entry point --------------------------------------------------------------

def generate_synthetic(params: dict, languages: list[str], seed: int,
                       image_dir: str | Path) -> dict[str, pd.DataFrame]:
    """Generate the synthetic RGB-D dataset; PNGs go under ``image_dir``.

    Returns the tables "instances", "images", "descriptions", "ground_truth"
    and "concept_categories" with the columns of `udm.artifacts.SCHEMAS`.
    """
    p = resolve_params(params)
    languages = list(languages)
    bad = [lang for lang in languages if lang not in LANGUAGES]
    if bad or not languages:
        raise InputError(None, f"synthetic dataset languages must be among {LANGUAGES}, got {languages}")
    missing = [lang for lang in languages if lang not in p["descriptions_per_instance"]
               or lang not in p["words_per_description"]]
    if missing:
        raise InputError(None, f"synthetic: no description settings for language(s) {missing}")
    instances = make_instances(p, seed)
    colours = instance_colours(instances, seed)
    images = render_instances(instances, colours, p, seed, image_dir)
    albedos = instance_albedos(instances, colours, seed)
    palette = tuple(sorted({c for cls in instances["class"].unique() for c, _, _ in ALL_CLASSES[cls].colours}))
    specs = {c: ALL_CLASSES[c] for c in instances["class"].unique()}
    descriptions = pd.concat(
        [describe_instances(instances, colours, specs, lang, p, seed, palette, albedos) for lang in languages],
        ignore_index=True)
    return {
        "instances": instances,
        "images": images,
        "descriptions": descriptions,
        "ground_truth": ground_truth(instances, colours, languages),
        "concept_categories": concept_categories(instances, colours, languages),
    }
