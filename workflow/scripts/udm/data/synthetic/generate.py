"""Orchestration: params -> instances, rendered views, descriptions, ground truth.

Every random choice is seeded from (seed, what, name) with `udm.core.seeds.rng`, so an
instance's images and descriptions do not depend on the order of generation,
and the same seed gives byte-identical PNGs and identical tables.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from udm.core.artifacts import write_bytes_atomic
from udm.core.errors import InputError
from udm.core.seeds import rng
from udm.data.synthetic.annotators import describe_instances
from udm.data.synthetic.classes import ALL_CLASSES, PALETTE, PRESET_CLASSES, ClassSpec
from udm.data.synthetic.lexicon import COLOURS, NOUNS, SHAPES, head_word, inflect, lexeme_forms, nfc
from udm.data.synthetic.params import LANGUAGES, resolve_params
from udm.data.synthetic.render import render_view, sample_view
from udm.data.synthetic.shapes import MODELS
from udm.data.synthetic.textures import Noise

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


# Huffman-only deflate: the same pixels as the former level-1 default in about
# 30% less encoding time, and smaller files (noisy renders gain little from LZ77)
PNG_OPTIONS = [cv2.IMWRITE_PNG_COMPRESSION, 1, cv2.IMWRITE_PNG_STRATEGY, cv2.IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY]


def _write_png(path: Path, image: np.ndarray) -> None:
    ok, buf = cv2.imencode(".png", image, PNG_OPTIONS)
    if not ok:
        raise OSError(f"could not encode {path}")
    write_bytes_atomic(buf.tobytes(), path)


def instance_model(cls: str, colour: str, seed: int, iid: str):
    """Geometry, texture noise and albedo of one instance (one seeded stream,
    so the description stage can see the same albedo the renderer uses)."""
    g = rng(seed, "instance", iid)
    solids, radius = MODELS[cls](g)
    noise = Noise(g, radius)
    return solids, radius, noise, _albedo(ALL_CLASSES[cls], colour, g)


def instance_albedos(instances: pd.DataFrame, colours: dict[str, str], seed: int) -> dict[str, np.ndarray]:
    """The rendered base albedo (RGB 0..1) of every instance."""
    return {
        iid: instance_model(cls, colours[iid], seed, iid)[3]
        for iid, cls in zip(instances.instance_id, instances["class"])
    }


def render_instances(
    instances: pd.DataFrame, colours: dict[str, str], p: dict, seed: int, image_dir: str | Path
) -> pd.DataFrame:
    """Render and write every view; returns the images table."""
    image_dir = Path(image_dir)
    counts = view_counts(instances, p["views"], seed)
    rows = []
    for iid, cls in zip(instances.instance_id, instances["class"]):
        solids, radius, noise, albedo = instance_model(cls, colours[iid], seed, iid)
        folder = image_dir / cls / iid
        folder.mkdir(parents=True, exist_ok=True)
        for view in range(1, counts[iid] + 1):
            image_id = f"{iid}_1_{view}"
            gv = rng(seed, "view", image_id)
            v = sample_view(
                gv,
                tuple(p["object_distance_mm"]),
                tuple(p["background_mm"]),
                p["rgb_noise"],
                p["depth_edge_holes"],
                p["depth_dropout"],
            )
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


def generate_synthetic(params: dict, languages: list[str], seed: int, image_dir: str | Path) -> dict[str, pd.DataFrame]:
    """Generate the synthetic RGB-D dataset; PNGs go under ``image_dir``.

    Returns the tables "instances", "images", "descriptions", "ground_truth"
    and "concept_categories" with the columns of `udm.core.artifacts.SCHEMAS`.
    """
    p = resolve_params(params)
    languages = list(languages)
    bad = [lang for lang in languages if lang not in LANGUAGES]
    if bad or not languages:
        raise InputError(None, f"synthetic dataset languages must be among {LANGUAGES}, got {languages}")
    missing = [
        lang
        for lang in languages
        if lang not in p["descriptions_per_instance"] or lang not in p["words_per_description"]
    ]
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
        ignore_index=True,
    )
    return {
        "instances": instances,
        "images": images,
        "descriptions": descriptions,
        "ground_truth": ground_truth(instances, colours, languages),
        "concept_categories": concept_categories(instances, colours, languages),
    }
