"""The synthetic generator's parameters: two documented presets ("default":
72 objects like the paper's set; "large": 300 objects / 51 classes like the UW
subset), user overrides merged over them, and their validation. Light on
purpose: the workflow checks these at DAG parse time."""

from __future__ import annotations

import copy

from udm.core.errors import InputError
from udm.data.synthetic.classes import ALL_CLASSES, PRESET_CLASSES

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
    "n_instances": (1, 100000),
    "min_instances_per_class": (1, 1000),
    "image_size": (32, 1024),
    "rgb_noise": (0, 50),
    "depth_edge_holes": (0, 1),
    "depth_dropout": (0, 1),
    "words_sd": (0, 20),
    "descriptions_per_annotator": (1, 100000),
    "annotator_concentration": (0.1, 1e6),
    "frame_habit_concentration": (0.01, 1e6),
    "typo_rate": (0, 0.5),
    "rare_word_zipf": (0, 5),
    "wrong_colour_instance_concentration": (0.05, 1e6),
    "confusable_colours_max": (1, 10),
    "rare_vocabulary_size": (1, 10000),
    "word_salience_shape": (0.01, 1e6),
    "filler_habit_shape": (0.01, 1e6),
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
        raise InputError(
            None, f"unknown synthetic dataset parameter(s): {', '.join(unknown)}; known: {', '.join(sorted(merged))}"
        )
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


def check_synthetic_datasets(datasets: dict, n_folds: int | None = None) -> None:
    """The generator's parameters of every synthetic dataset in the config,
    checked at DAG parse time so a typo stops the run before any job starts;
    and, given `n_folds`, that its instances fill that many folds (`check_n_folds`)."""
    from udm.data.fold_count import check_n_folds

    for name, spec in datasets.items():
        if spec["source"] != "synthetic":
            continue
        try:
            p = resolve_params(spec.get("synthetic", {}))
        except InputError as err:
            raise InputError(None, f"config key 'datasets.{name}.synthetic': {err.problem}") from None
        if n_folds is not None:
            check_n_folds(n_folds, synthetic_instance_count(p), f"dataset '{name}'")


def synthetic_instance_count(p: dict) -> int:
    """How many instances the generator makes (`generate.make_instances`)."""
    classes = p["classes"] or PRESET_CLASSES[p["preset"]]
    return max(int(p["n_instances"]), int(p["min_instances_per_class"]) * len(classes))
