"""Object classes of the synthetic dataset: kind, colours, geometry, confusions.

Language-independent facts only; the words for them live in `lexicon.py`.
Colours are chosen so that no colour identifies a class (blocks come in the
same yellow / blue / green / red as produce) and no shape does either (cube vs
cuboid, lemon vs lime vs orange vs plum vs tomato are all roundish).
"""

from __future__ import annotations

from dataclasses import dataclass

# base albedo (linear-ish RGB in 0..1) of every colour name
PALETTE: dict[str, tuple[float, float, float]] = {
    "yellow": (0.95, 0.82, 0.10),
    "blue": (0.10, 0.30, 0.85),
    "green": (0.15, 0.60, 0.20),
    "red": (0.85, 0.10, 0.10),
    "orange": (0.97, 0.50, 0.05),
    "purple": (0.40, 0.10, 0.42),
    "white": (0.92, 0.90, 0.85),
    "brown": (0.55, 0.38, 0.20),
    "black": (0.08, 0.08, 0.09),
    "grey": (0.55, 0.55, 0.57),
    "pink": (0.95, 0.55, 0.70),
}

# colours people mix up (wrong-colour noise prefers these neighbours)
NEIGHBOURS: dict[str, tuple[str, ...]] = {
    "yellow": ("green", "orange", "white"),
    "blue": ("purple", "green", "black"),
    "green": ("yellow", "blue"),
    "red": ("orange", "purple", "pink"),
    "orange": ("red", "yellow", "brown"),
    "purple": ("red", "blue", "black"),
    "white": ("yellow", "grey"),
    "brown": ("red", "orange", "yellow"),  # "red potatoes"
    "black": ("purple", "grey", "blue"),
    "grey": ("white", "black"),
    "pink": ("red", "purple"),
}


@dataclass(frozen=True)
class ClassSpec:
    """One object class.

    colours: (colour name, weight, albedo override or None) - instance colours
      are dealt by these weights. shape: key of the class's ground-truth shape
      (see lexicon.SHAPES). shape_words: (shape key, weight) used in descriptions.
      confusions: (noun key, weight, only-if-colour or None) names people use
      wrongly. generic: generic noun keys ("fruit", "toy").
    """

    name: str
    kind: str  # "block", "produce" or "object"
    colours: tuple[tuple[str, float, tuple[float, float, float] | None], ...]
    shape: str
    shape_words: tuple[tuple[str, float], ...]
    confusions: tuple[tuple[str, float, str | None], ...] = ()
    generic: tuple[str, ...] = ("object",)


_BLOCK_COLOURS = (("yellow", 1, None), ("blue", 1, None), ("green", 1, None), ("red", 1, None))
# "cube" / "box" are what many people call any toy block
_BLOCK_GENERIC = ("block", "toy", "object", "shape", "piece", "cube", "box")
_FRUIT = ("fruit", "food", "object")
_VEG = ("vegetable", "food", "object")
_THING = ("object", "thing", "item")

DEFAULT_CLASSES: tuple[ClassSpec, ...] = (
    ClassSpec(
        "arch",
        "block",
        _BLOCK_COLOURS,
        "arched",
        (("arched", 3), ("arch_shaped", 3), ("curved", 2), ("semicircle", 1)),
        (("semicylinder", 6, None), ("cube", 4, None)),
        _BLOCK_GENERIC,
    ),
    ClassSpec(
        "cube",
        "block",
        _BLOCK_COLOURS,
        "square",
        (("square", 6), ("cubic", 1), ("block_shaped", 2), ("small", 1)),
        (("cuboid", 7, None), ("dice", 3, None)),
        _BLOCK_GENERIC,
    ),
    ClassSpec(
        "cuboid",
        "block",
        _BLOCK_COLOURS,
        "rectangular",
        (("rectangular", 7), ("long", 2), ("rectangle_shaped", 1)),
        (("cube", 1, None),),
        _BLOCK_GENERIC,
    ),
    ClassSpec(
        "cylinder",
        "block",
        _BLOCK_COLOURS,
        "cylindrical",
        (("round", 3), ("cylindrical", 4), ("long", 1), ("tube_shaped", 1)),
        (("semicylinder", 5, None), ("can", 5, None)),
        _BLOCK_GENERIC,
    ),
    ClassSpec(
        "semicylinder",
        "block",
        _BLOCK_COLOURS,
        "half",
        (("half", 4), ("semicircle", 2), ("half_round", 2), ("curved", 2)),
        (("cylinder", 6, None), ("arch", 4, None)),
        _BLOCK_GENERIC,
    ),
    ClassSpec(
        "triangle",
        "block",
        _BLOCK_COLOURS,
        "triangular",
        (("triangular", 6), ("wedge_shaped", 2), ("prism_shaped", 2)),
        (("pyramid", 7, None), ("arch", 3, None)),
        _BLOCK_GENERIC,
    ),
    ClassSpec(
        "banana",
        "produce",
        (("yellow", 3, (0.95, 0.83, 0.22)), ("green", 1, (0.50, 0.68, 0.18))),
        "curved",
        (("curved", 6), ("long", 4)),
        (("cucumber", 1, "green"),),
        _FRUIT,
    ),
    ClassSpec(
        "cabbage",
        "produce",
        (("purple", 1, (0.42, 0.14, 0.42)), ("green", 1, (0.55, 0.78, 0.40))),
        "round",
        (("round", 8), ("leafy", 2)),
        (("lettuce", 8, None), ("flower", 2, None)),
        _VEG,
    ),
    ClassSpec(
        "carrot",
        "produce",
        (("orange", 1, (0.95, 0.45, 0.05)),),
        "long",
        (("long", 6), ("pointy", 2), ("thin", 2)),
        (("corn", 5, None), ("bell_pepper", 5, None)),
        _VEG,
    ),
    ClassSpec(
        "corn",
        "produce",
        (("yellow", 1, (0.98, 0.84, 0.28)), ("white", 1, (0.95, 0.93, 0.74))),
        "long",
        (("long", 7), ("cylindrical", 3)),
        (("banana", 1, None),),
        _VEG,
    ),
    ClassSpec(
        "cucumber",
        "produce",
        (("green", 1, (0.12, 0.36, 0.10)),),
        "long",
        (("long", 8), ("thin", 2)),
        (("zucchini", 6, None), ("pickle", 4, None)),
        _VEG,
    ),
    ClassSpec(
        "eggplant",
        "produce",
        (("purple", 1, (0.24, 0.05, 0.24)),),
        "oval",
        (("oval", 5), ("long", 3), ("round", 2)),
        (("plum", 6, None), ("cucumber", 4, None)),
        _VEG,
    ),
    ClassSpec(
        "lemon",
        "produce",
        (("yellow", 1, (1.0, 0.88, 0.18)),),
        "oval",
        (("oval", 6), ("round", 4)),
        (("lime", 6, None), ("orange", 4, None)),
        _FRUIT,
    ),
    ClassSpec(
        "lime",
        "produce",
        (("green", 1, (0.30, 0.68, 0.14)),),
        "round",
        (("round", 8), ("small", 2)),
        (("apple", 5, None), ("lemon", 5, None)),
        _FRUIT,
    ),
    ClassSpec(
        "orange",
        "produce",
        (("orange", 1, (1.0, 0.55, 0.02)),),
        "round",
        (("round", 9), ("spherical", 1)),
        (("apple", 7, None), ("peach", 3, None)),
        _FRUIT,
    ),
    ClassSpec(
        "plum",
        "produce",
        (("purple", 3, (0.36, 0.06, 0.26)), ("red", 1, (0.62, 0.08, 0.16))),
        "round",
        (("round", 7), ("oval", 3)),
        (("apple", 7, None), ("tomato", 3, None)),
        _FRUIT,
    ),
    ClassSpec(
        "potato",
        "produce",
        (("brown", 3, (0.68, 0.52, 0.32)), ("white", 1, (0.86, 0.80, 0.66))),
        "oval",
        (("oval", 5), ("lumpy", 3), ("round", 2)),
        (("apple", 6, None), ("onion", 4, None)),
        _VEG,
    ),
    ClassSpec(
        "tomato",
        "produce",
        (("red", 3, (0.88, 0.14, 0.05)), ("green", 1, (0.45, 0.68, 0.20))),
        "round",
        (("round", 9), ("spherical", 1)),
        (("apple", 7, None), ("plum", 3, None)),
        _VEG,
    ),
)


def _obj(name, colours, shape, words, confusions=(), generic=_THING, kind="object"):
    cols = tuple((c, 1, None) if isinstance(c, str) else c for c in colours)
    return ClassSpec(name, kind, cols, shape, words, confusions, generic)


# 33 more everyday objects for the 51-class "large" preset (like the UW subset)
LARGE_EXTRA_CLASSES: tuple[ClassSpec, ...] = (
    _obj(
        "apple",
        ["red", "green", ("yellow", 1, (0.92, 0.80, 0.25))],
        "round",
        (("round", 1),),
        (("tomato", 5, None), ("peach", 5, None)),
        _FRUIT,
        "produce",
    ),
    _obj(
        "ball",
        ["red", "blue", "green", "yellow", "orange", "white"],
        "round",
        (("round", 6), ("spherical", 4)),
        (("orange", 1, None),),
        ("toy", "object"),
    ),
    _obj(
        "bell_pepper",
        ["red", "green", "yellow", "orange"],
        "round",
        (("round", 5), ("lumpy", 5)),
        (("tomato", 6, None), ("apple", 4, None)),
        _VEG,
        "produce",
    ),
    _obj(
        "binder",
        ["blue", "black", "red", "white"],
        "rectangular",
        (("rectangular", 6), ("flat", 4)),
        (("notebook", 1, None),),
    ),
    _obj(
        "bowl",
        ["white", "blue", "green", "red"],
        "round",
        (("round", 7), ("hollow", 3)),
        (("plate", 6, None), ("cap", 4, None)),
    ),
    _obj(
        "calculator",
        ["black", "grey"],
        "rectangular",
        (("rectangular", 6), ("flat", 4)),
        (("cell_phone", 7, None), ("keyboard", 3, None)),
    ),
    _obj("cap", ["blue", "red", "black", "white"], "round", (("round", 6), ("curved", 4)), (("bowl", 1, None),)),
    _obj(
        "cell_phone",
        ["black", "white", "grey"],
        "rectangular",
        (("rectangular", 5), ("flat", 5)),
        (("calculator", 1, None),),
    ),
    _obj(
        "cereal_box",
        ["red", "yellow", "blue", "orange"],
        "rectangular",
        (("rectangular", 7), ("tall", 3)),
        (("food_box", 1, None),),
    ),
    _obj(
        "coffee_mug",
        ["white", "red", "blue", "black", "green"],
        "cylindrical",
        (("cylindrical", 5), ("round", 5)),
        (("cup", 6, None), ("pitcher", 4, None)),
    ),
    _obj("comb", ["black", "brown", "blue"], "long", (("long", 6), ("thin", 4)), (("toothbrush", 1, None),)),
    _obj(
        "dry_battery",
        ["orange", "black", "yellow"],
        "cylindrical",
        (("cylindrical", 6), ("small", 4)),
        (("marker", 1, None),),
    ),
    _obj(
        "flashlight",
        ["black", "red", "blue", "yellow"],
        "long",
        (("long", 6), ("cylindrical", 4)),
        (("marker", 1, None),),
    ),
    _obj(
        "food_can",
        ["red", "white", "yellow", "green"],
        "cylindrical",
        (("cylindrical", 6), ("round", 4)),
        (("soda_can", 1, None),),
    ),
    _obj(
        "garlic",
        [("white", 1, (0.93, 0.90, 0.82))],
        "round",
        (("round", 7), ("lumpy", 3)),
        (("onion", 1, None),),
        _VEG,
        "produce",
    ),
    _obj(
        "glue_stick",
        ["white", "purple", "orange"],
        "cylindrical",
        (("cylindrical", 6), ("small", 4)),
        (("marker", 1, None),),
    ),
    _obj(
        "keyboard",
        ["black", "white", "grey"],
        "rectangular",
        (("rectangular", 5), ("flat", 5)),
        (("calculator", 1, None),),
    ),
    _obj("lightbulb", ["white", "yellow"], "round", (("round", 7), ("oval", 3)), (("ball", 1, None),)),
    _obj(
        "marker",
        ["black", "red", "blue", "green"],
        "long",
        (("long", 6), ("thin", 4)),
        (("glue_stick", 6, None), ("flashlight", 4, None)),
    ),
    _obj(
        "mushroom", ["white", "brown"], "round", (("round", 6), ("small", 4)), (("garlic", 1, None),), _VEG, "produce"
    ),
    _obj(
        "notebook",
        ["red", "blue", "green", "yellow", "black"],
        "rectangular",
        (("rectangular", 6), ("flat", 4)),
        (("binder", 1, None),),
    ),
    _obj(
        "onion",
        [("brown", 2, (0.72, 0.48, 0.24)), ("purple", 1, (0.50, 0.15, 0.35)), "white"],
        "round",
        (("round", 8), ("lumpy", 2)),
        (("garlic", 5, None), ("potato", 5, None)),
        _VEG,
        "produce",
    ),
    _obj(
        "peach",
        [("orange", 2, (0.98, 0.62, 0.35)), ("yellow", 1, (0.98, 0.78, 0.35))],
        "round",
        (("round", 1),),
        (("apple", 6, None), ("orange", 4, None)),
        _FRUIT,
        "produce",
    ),
    _obj(
        "pear",
        [("green", 2, (0.65, 0.78, 0.25)), ("yellow", 1, None), ("brown", 1, None)],
        "oval",
        (("oval", 5), ("round", 5)),
        (("apple", 1, None),),
        _FRUIT,
        "produce",
    ),
    _obj(
        "pitcher",
        ["white", "blue", "grey"],
        "cylindrical",
        (("cylindrical", 5), ("tall", 5)),
        (("coffee_mug", 6, None), ("water_bottle", 4, None)),
    ),
    _obj("plate", ["white", "blue", "green"], "round", (("round", 6), ("flat", 4)), (("bowl", 1, None),)),
    _obj(
        "rubber_eraser",
        ["pink", "white", "blue"],
        "rectangular",
        (("rectangular", 6), ("small", 4)),
        (("sponge", 1, None),),
    ),
    _obj("scissors", ["black", "red", "orange", "blue"], "long", (("long", 6), ("pointy", 4)), (("pliers", 1, None),)),
    _obj(
        "soda_can",
        ["red", "grey", "green", "blue"],
        "cylindrical",
        (("cylindrical", 6), ("round", 4)),
        (("food_can", 1, None),),
    ),
    _obj(
        "sponge",
        ["yellow", "green", "blue", "pink"],
        "rectangular",
        (("rectangular", 6), ("small", 4)),
        (("rubber_eraser", 1, None),),
    ),
    _obj(
        "stapler", ["black", "red", "blue", "grey"], "long", (("long", 6), ("rectangular", 4)), (("pliers", 1, None),)
    ),
    _obj(
        "toothbrush",
        ["blue", "green", "white", "red", "pink"],
        "long",
        (("long", 6), ("thin", 4)),
        (("comb", 1, None),),
    ),
    _obj(
        "water_bottle",
        ["blue", "white", "green"],
        "cylindrical",
        (("cylindrical", 5), ("tall", 5)),
        (("soda_can", 5, None), ("pitcher", 5, None)),
    ),
)

ALL_CLASSES: dict[str, ClassSpec] = {c.name: c for c in DEFAULT_CLASSES + LARGE_EXTRA_CLASSES}
PRESET_CLASSES: dict[str, tuple[str, ...]] = {
    "default": tuple(c.name for c in DEFAULT_CLASSES),
    "large": tuple(c.name for c in DEFAULT_CLASSES + LARGE_EXTRA_CLASSES),
}
