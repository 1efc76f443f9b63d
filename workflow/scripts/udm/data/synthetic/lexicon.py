"""Words of the simulated annotators in English, Spanish and Hindi.

Inflection markers in templates: Spanish ``{o}`` -> o / a (masculine /
feminine); Hindi ``{aa}`` -> the vowel sign ा / ी / े (masculine direct /
feminine / masculine oblique) and ``{AA}`` -> the vowel आ / ई / ए (as in
हुआ / हुई / हुए).  Nouns are ``(text, gender, weight)``; Hindi masculine nouns
carry the marker too (केल{aa} -> केला, oblique केले).  The first noun of a class
is its canonical name; its head word (last word in en/hi, first in es) is the
ground-truth object word.
"""

from __future__ import annotations

import unicodedata

Noun = tuple[str, str, float]

COLOURS: dict[str, dict[str, tuple[str, ...]]] = {
    "en": {
        "yellow": ("yellow",),
        "blue": ("blue",),
        "green": ("green",),
        "red": ("red",),
        "orange": ("orange",),
        "purple": ("purple", "violet"),
        "white": ("white",),
        "brown": ("brown",),
        "black": ("black",),
        "grey": ("grey", "gray"),
        "pink": ("pink",),
    },
    "es": {
        "yellow": ("amarill{o}",),
        "blue": ("azul",),
        "green": ("verde",),
        "red": ("roj{o}",),
        "orange": ("naranja", "anaranjad{o}"),
        "purple": ("morad{o}", "púrpura"),
        "white": ("blanc{o}",),
        "brown": ("marrón", "café"),
        "black": ("negr{o}",),
        "grey": ("gris",),
        "pink": ("rosad{o}", "rosa"),
    },
    "hi": {
        "yellow": ("पील{aa}",),
        "blue": ("नील{aa}",),
        "green": ("हर{aa}",),
        "red": ("लाल",),
        "orange": ("नारंगी",),
        "purple": ("बैंगनी", "जामुनी"),
        "white": ("सफ़ेद",),
        "brown": ("भूर{aa}",),
        "black": ("काल{aa}",),
        "grey": ("स्लेटी",),
        "pink": ("गुलाबी",),
    },
}

# shape phrases; Spanish ones starting with "pre:" go before the noun
SHAPES: dict[str, dict[str, str]] = {
    "en": {
        "arched": "arched",
        "arch_shaped": "arch shaped",
        "curved": "curved",
        "semicircle": "semicircle shaped",
        "square": "square",
        "cubic": "cubic",
        "block_shaped": "block shaped",
        "small": "small",
        "rectangular": "rectangular",
        "long": "long",
        "rectangle_shaped": "rectangle shaped",
        "round": "round",
        "cylindrical": "cylindrical",
        "tube_shaped": "tube shaped",
        "half": "half",
        "half_round": "half round",
        "triangular": "triangular",
        "wedge_shaped": "wedge shaped",
        "prism_shaped": "prism shaped",
        "leafy": "leafy",
        "pointy": "pointy",
        "thin": "thin",
        "oval": "oval",
        "spherical": "spherical",
        "lumpy": "lumpy",
        "flat": "flat",
        "hollow": "hollow",
        "tall": "tall",
    },
    "es": {
        "arched": "arquead{o}",
        "arch_shaped": "en forma de arco",
        "curved": "curv{o}",
        "semicircle": "en forma de semicírculo",
        "square": "cuadrad{o}",
        "cubic": "cúbic{o}",
        "block_shaped": "en forma de bloque",
        "small": "pequeñ{o}",
        "rectangular": "rectangular",
        "long": "larg{o}",
        "rectangle_shaped": "en forma de rectángulo",
        "round": "redond{o}",
        "cylindrical": "cilíndric{o}",
        "tube_shaped": "en forma de tubo",
        "half": "pre:medi{o}",
        "half_round": "medio redond{o}",
        "triangular": "triangular",
        "wedge_shaped": "en forma de cuña",
        "prism_shaped": "en forma de prisma",
        "leafy": "frondos{o}",
        "pointy": "puntiagud{o}",
        "thin": "delgad{o}",
        "oval": "ovalad{o}",
        "spherical": "esféric{o}",
        "lumpy": "irregular",
        "flat": "plan{o}",
        "hollow": "huec{o}",
        "tall": "alt{o}",
    },
    "hi": {
        "arched": "मेहराबदार",
        "arch_shaped": "मेहराब के आकार क{aa}",
        "curved": "मुड़{aa}",
        "semicircle": "अर्धवृत्ताकार",
        "square": "चौकोर",
        "cubic": "घनाकार",
        "block_shaped": "ब्लॉक जैस{aa}",
        "small": "छोट{aa}",
        "rectangular": "आयताकार",
        "long": "लंब{aa}",
        "rectangle_shaped": "आयत के आकार क{aa}",
        "round": "गोल",
        "cylindrical": "बेलनाकार",
        "tube_shaped": "नली जैस{aa}",
        "half": "आध{aa}",
        "half_round": "आध{aa} गोल",
        "triangular": "त्रिकोणीय",
        "wedge_shaped": "कील जैस{aa}",
        "prism_shaped": "प्रिज़्म जैस{aa}",
        "leafy": "पत्तेदार",
        "pointy": "नुकील{aa}",
        "thin": "पतल{aa}",
        "oval": "अंडाकार",
        "spherical": "गोलाकार",
        "lumpy": "खुरदुर{aa}",
        "flat": "चपट{aa}",
        "hollow": "खोखल{aa}",
        "tall": "ऊँच{aa}",
    },
}

_EN_NOUNS: dict[str, list[Noun]] = {
    "arch": [("arch", "n", 9), ("bridge", "n", 1)],
    "cube": [("cube", "n", 7), ("block", "n", 2), ("square", "n", 1)],
    "cuboid": [("cuboid", "n", 4), ("rectangle", "n", 3), ("block", "n", 2), ("box", "n", 1)],
    "cylinder": [("cylinder", "n", 9), ("tube", "n", 1)],
    "semicylinder": [("semicylinder", "n", 4), ("half cylinder", "n", 4), ("semicircle", "n", 2)],
    "triangle": [("triangle", "n", 6), ("wedge", "n", 2), ("prism", "n", 2)],
    "banana": [("banana", "n", 1)],
    "cabbage": [("cabbage", "n", 1)],
    "carrot": [("carrot", "n", 1)],
    "corn": [("corn", "n", 8), ("corn cob", "n", 2)],
    "cucumber": [("cucumber", "n", 1)],
    "eggplant": [("eggplant", "n", 8), ("aubergine", "n", 2)],
    "lemon": [("lemon", "n", 1)],
    "lime": [("lime", "n", 1)],
    "orange": [("orange", "n", 1)],
    "plum": [("plum", "n", 1)],
    "potato": [("potato", "n", 1)],
    "tomato": [("tomato", "n", 1)],
    "apple": [("apple", "n", 1)],
    "ball": [("ball", "n", 1)],
    "bell_pepper": [("pepper", "n", 4), ("bell pepper", "n", 6)],
    "binder": [("binder", "n", 1)],
    "bowl": [("bowl", "n", 1)],
    "calculator": [("calculator", "n", 1)],
    "cap": [("cap", "n", 6), ("hat", "n", 4)],
    "cell_phone": [("phone", "n", 5), ("cell phone", "n", 5)],
    "cereal_box": [("cereal box", "n", 6), ("box", "n", 4)],
    "coffee_mug": [("mug", "n", 6), ("coffee mug", "n", 4)],
    "comb": [("comb", "n", 1)],
    "dry_battery": [("battery", "n", 1)],
    "flashlight": [("flashlight", "n", 6), ("torch", "n", 4)],
    "food_can": [("can", "n", 6), ("food can", "n", 4)],
    "garlic": [("garlic", "n", 1)],
    "glue_stick": [("glue stick", "n", 1)],
    "keyboard": [("keyboard", "n", 1)],
    "lightbulb": [("bulb", "n", 4), ("light bulb", "n", 6)],
    "marker": [("marker", "n", 7), ("pen", "n", 3)],
    "mushroom": [("mushroom", "n", 1)],
    "notebook": [("notebook", "n", 7), ("book", "n", 3)],
    "onion": [("onion", "n", 1)],
    "peach": [("peach", "n", 1)],
    "pear": [("pear", "n", 1)],
    "pitcher": [("pitcher", "n", 6), ("jug", "n", 4)],
    "plate": [("plate", "n", 1)],
    "rubber_eraser": [("eraser", "n", 1)],
    "scissors": [("scissors", "n", 1)],
    "soda_can": [("soda can", "n", 6), ("can", "n", 4)],
    "sponge": [("sponge", "n", 1)],
    "stapler": [("stapler", "n", 1)],
    "toothbrush": [("toothbrush", "n", 1)],
    "water_bottle": [("bottle", "n", 4), ("water bottle", "n", 6)],
    # names only used in confusions
    "dice": [("dice", "n", 1)],
    "can": [("can", "n", 1)],
    "pyramid": [("pyramid", "n", 1)],
    "lettuce": [("lettuce", "n", 1)],
    "flower": [("flower", "n", 1)],
    "zucchini": [("zucchini", "n", 1)],
    "pickle": [("pickle", "n", 1)],
    "cup": [("cup", "n", 1)],
    "food_box": [("box", "n", 1)],
    "pliers": [("pliers", "n", 1)],
}

_ES_NOUNS: dict[str, list[Noun]] = {
    "arch": [("arco", "m", 9), ("puente", "m", 1)],
    "cube": [("cubo", "m", 7), ("bloque", "m", 2), ("cuadrado", "m", 1)],
    "cuboid": [("cuboide", "m", 3), ("rectángulo", "m", 3), ("bloque", "m", 2), ("caja", "f", 2)],
    "cylinder": [("cilindro", "m", 9), ("tubo", "m", 1)],
    "semicylinder": [("semicilindro", "m", 4), ("medio cilindro", "m", 4), ("semicírculo", "m", 2)],
    "triangle": [("triángulo", "m", 6), ("cuña", "f", 2), ("prisma", "m", 2)],
    "banana": [("plátano", "m", 6), ("banana", "f", 4)],
    "cabbage": [("repollo", "m", 5), ("col", "f", 5)],
    "carrot": [("zanahoria", "f", 1)],
    "corn": [("maíz", "m", 6), ("elote", "m", 2), ("mazorca", "f", 2)],
    "cucumber": [("pepino", "m", 1)],
    "eggplant": [("berenjena", "f", 1)],
    "lemon": [("limón", "m", 1)],
    "lime": [("lima", "f", 1)],
    "orange": [("naranja", "f", 1)],
    "plum": [("ciruela", "f", 1)],
    "potato": [("papa", "f", 6), ("patata", "f", 4)],
    "tomato": [("tomate", "m", 1)],
    "apple": [("manzana", "f", 1)],
    "ball": [("pelota", "f", 6), ("bola", "f", 4)],
    "bell_pepper": [("pimiento", "m", 7), ("chile", "m", 3)],
    "binder": [("carpeta", "f", 1)],
    "bowl": [("tazón", "m", 5), ("cuenco", "m", 5)],
    "calculator": [("calculadora", "f", 1)],
    "cap": [("gorra", "f", 1)],
    "cell_phone": [("celular", "m", 6), ("teléfono", "m", 4)],
    "cereal_box": [("caja de cereal", "f", 1)],
    "coffee_mug": [("taza", "f", 1)],
    "comb": [("peine", "m", 1)],
    "dry_battery": [("pila", "f", 6), ("batería", "f", 4)],
    "flashlight": [("linterna", "f", 1)],
    "food_can": [("lata", "f", 1)],
    "garlic": [("ajo", "m", 1)],
    "glue_stick": [("pegamento", "m", 6), ("barra de pegamento", "f", 4)],
    "keyboard": [("teclado", "m", 1)],
    "lightbulb": [("bombilla", "f", 6), ("foco", "m", 4)],
    "marker": [("marcador", "m", 7), ("plumón", "m", 3)],
    "mushroom": [("champiñón", "m", 5), ("hongo", "m", 5)],
    "notebook": [("cuaderno", "m", 7), ("libreta", "f", 3)],
    "onion": [("cebolla", "f", 1)],
    "peach": [("durazno", "m", 6), ("melocotón", "m", 4)],
    "pear": [("pera", "f", 1)],
    "pitcher": [("jarra", "f", 1)],
    "plate": [("plato", "m", 1)],
    "rubber_eraser": [("borrador", "m", 6), ("goma", "f", 4)],
    "scissors": [("tijera", "f", 1)],
    "soda_can": [("lata de refresco", "f", 1)],
    "sponge": [("esponja", "f", 1)],
    "stapler": [("engrapadora", "f", 6), ("grapadora", "f", 4)],
    "toothbrush": [("cepillo de dientes", "m", 1)],
    "water_bottle": [("botella", "f", 1)],
    "dice": [("dado", "m", 1)],
    "can": [("lata", "f", 1)],
    "pyramid": [("pirámide", "f", 1)],
    "lettuce": [("lechuga", "f", 1)],
    "flower": [("flor", "f", 1)],
    "zucchini": [("calabacín", "m", 1)],
    "pickle": [("pepinillo", "m", 1)],
    "cup": [("vaso", "m", 1)],
    "food_box": [("caja", "f", 1)],
    "pliers": [("pinza", "f", 1)],
}

_HI_NOUNS: dict[str, list[Noun]] = {
    "arch": [("मेहराब", "f", 9), ("पुल", "m", 1)],
    "cube": [("घन", "m", 6), ("ब्लॉक", "m", 2), ("चौकोर टुकड़{aa}", "m", 2)],
    "cuboid": [("घनाभ", "m", 4), ("आयत", "m", 3), ("ब्लॉक", "m", 2), ("डिब्ब{aa}", "m", 1)],
    "cylinder": [("बेलन", "m", 9), ("नली", "f", 1)],
    "semicylinder": [("अर्धबेलन", "m", 4), ("आध{aa} बेलन", "m", 4), ("अर्धवृत्त", "m", 2)],
    "triangle": [("त्रिभुज", "m", 6), ("त्रिकोण", "m", 2), ("प्रिज़्म", "m", 2)],
    "banana": [("केल{aa}", "m", 1)],
    "cabbage": [("पत्ता गोभी", "f", 6), ("गोभी", "f", 4)],
    "carrot": [("गाजर", "f", 1)],
    "corn": [("मक्क{aa}", "m", 5), ("भुट्ट{aa}", "m", 5)],
    "cucumber": [("खीर{aa}", "m", 1)],
    "eggplant": [("बैंगन", "m", 1)],
    "lemon": [("नींबू", "m", 1)],
    "lime": [("नींबू", "m", 1)],
    "orange": [("संतर{aa}", "m", 1)],
    "plum": [("आलूबुखार{aa}", "m", 1)],
    "potato": [("आलू", "m", 1)],
    "tomato": [("टमाटर", "m", 1)],
    "apple": [("सेब", "m", 1)],
    "ball": [("गेंद", "f", 1)],
    "bell_pepper": [("शिमला मिर्च", "f", 1)],
    "binder": [("फ़ाइल", "f", 1)],
    "bowl": [("कटोर{aa}", "m", 1)],
    "calculator": [("कैलकुलेटर", "m", 1)],
    "cap": [("टोपी", "f", 1)],
    "cell_phone": [("मोबाइल", "m", 6), ("फ़ोन", "m", 4)],
    "cereal_box": [("अनाज क{aa} डिब्ब{aa}", "m", 1)],
    "coffee_mug": [("मग", "m", 6), ("कप", "m", 4)],
    "comb": [("कंघी", "f", 1)],
    "dry_battery": [("बैटरी", "f", 1)],
    "flashlight": [("टॉर्च", "f", 1)],
    "food_can": [("डिब्ब{aa}", "m", 5), ("कैन", "m", 5)],
    "garlic": [("लहसुन", "m", 1)],
    "glue_stick": [("गोंद की छड़ी", "f", 1)],
    "keyboard": [("कीबोर्ड", "m", 1)],
    "lightbulb": [("बल्ब", "m", 1)],
    "marker": [("मार्कर", "m", 7), ("पेन", "m", 3)],
    "mushroom": [("मशरूम", "m", 1)],
    "notebook": [("कॉपी", "f", 6), ("नोटबुक", "f", 4)],
    "onion": [("प्याज़", "m", 1)],
    "peach": [("आड़ू", "m", 1)],
    "pear": [("नाशपाती", "f", 1)],
    "pitcher": [("जग", "m", 1)],
    "plate": [("थाली", "f", 5), ("प्लेट", "f", 5)],
    "rubber_eraser": [("रबड़", "f", 1)],
    "scissors": [("कैंची", "f", 1)],
    "soda_can": [("सोडा कैन", "m", 1)],
    "sponge": [("स्पंज", "m", 1)],
    "stapler": [("स्टेपलर", "m", 1)],
    "toothbrush": [("टूथब्रश", "m", 1)],
    "water_bottle": [("बोतल", "f", 1)],
    "dice": [("पास{aa}", "m", 1)],
    "can": [("कैन", "m", 1)],
    "pyramid": [("पिरामिड", "m", 1)],
    "lettuce": [("सलाद", "m", 1)],
    "flower": [("फूल", "m", 1)],
    "zucchini": [("तोरी", "f", 1)],
    "pickle": [("अचार", "m", 1)],
    "cup": [("कप", "m", 1)],
    "food_box": [("डिब्ब{aa}", "m", 1)],
    "pliers": [("प्लास", "m", 1)],
}

NOUNS: dict[str, dict[str, list[Noun]]] = {"en": _EN_NOUNS, "es": _ES_NOUNS, "hi": _HI_NOUNS}

GENERIC: dict[str, dict[str, Noun]] = {
    "en": {
        k: (k, "n", 1)
        for k in (
            "object",
            "thing",
            "item",
            "block",
            "toy",
            "shape",
            "piece",
            "fruit",
            "vegetable",
            "food",
            "cube",
            "box",
        )
    }
    | {"cube": ("cube", "n", 3)},
    "es": {
        "object": ("objeto", "m", 1),
        "thing": ("cosa", "f", 1),
        "item": ("artículo", "m", 1),
        "block": ("bloque", "m", 1),
        "toy": ("juguete", "m", 1),
        "shape": ("figura", "f", 1),
        "piece": ("pieza", "f", 1),
        "fruit": ("fruta", "f", 1),
        "vegetable": ("verdura", "f", 1),
        "food": ("comida", "f", 1),
        "cube": ("cubo", "m", 3),
        "box": ("caja", "f", 1),
    },
    "hi": {
        "object": ("वस्तु", "f", 1),
        "thing": ("चीज़", "f", 1),
        "item": ("सामान", "m", 1),
        "block": ("ब्लॉक", "m", 1),
        "toy": ("खिलौन{aa}", "m", 1),
        "shape": ("आकार", "m", 1),
        "piece": ("टुकड़{aa}", "m", 1),
        "fruit": ("फल", "m", 1),
        "vegetable": ("सब्ज़ी", "f", 1),
        "food": ("खान{aa}", "m", 1),
        "cube": ("घन", "m", 3),
        "box": ("डिब्ब{aa}", "m", 1),
    },
}

# frames: {N} bare noun phrase, {A} with indefinite article (en/es); Hindi {N}
# direct case, {O} oblique case; {aa} after the frame agrees with the noun
FRAMES: dict[str, list[tuple[str, float]]] = {
    "en": [
        ("{N}", 14),
        ("this is {A}", 20),
        ("a picture of {A}", 8),
        ("this picture looks like {A}", 6),
        ("this looks like {A}", 6),
        ("it is {A}", 5),
        ("{A}", 10),
        ("this is an image of {A}", 3),
        ("there is {A} in the picture", 2),
        ("the object is {A}", 2),
        ("the picture shows {A}", 2),
        ("i see {A}", 1),
        ("this appears to be {A}", 1),
        ("looks like {A}", 2),
        ("it looks like {A}", 2),
        ("this is a photo of {A}", 1),
        ("this object is {A}", 1),
    ],
    "es": [
        ("{N}", 16),
        ("esto es {A}", 16),
        ("es {A}", 10),
        ("{A}", 14),
        ("una foto de {A}", 6),
        ("una imagen de {A}", 4),
        ("esta imagen parece {A}", 3),
        ("parece {A}", 5),
        ("la imagen muestra {A}", 2),
        ("hay {A}", 2),
        ("este objeto es {A}", 1),
        ("se ve {A}", 1),
    ],
    "hi": [
        ("यह एक {N} है", 20),
        ("यह {N} है", 10),
        ("{N}", 9),
        ("एक {N}", 6),
        ("यह {O} की तस्वीर है", 6),
        ("{O} की तस्वीर", 4),
        ("यह तस्वीर एक {O} की तरह दिखती है", 5),
        ("यह {O} जैसा दिखता है", 5),
        ("तस्वीर में एक {N} है", 4),
        ("यह एक {N} लग रह{aa} है", 3),
        ("मुझे एक {N} दिख रह{aa} है", 2),
        ("इस तस्वीर में {N} है", 2),
    ],
}

# predicative frames for descriptions without any noun ({P} = adjectives)
PREDICATIVE: dict[str, list[tuple[str, float]]] = {
    "en": [("{P}", 5), ("this is {P}", 3), ("it is {P}", 3), ("this object is {P}", 1), ("something {P}", 1)],
    "es": [("{P}", 5), ("es {P}", 4), ("esto es {P}", 2), ("algo {P}", 1)],
    "hi": [("{P}", 4), ("यह {P} है", 5), ("यह चीज़ {P} है", 1)],
}

ARTICLES = {"en": None, "es": {"m": "un", "f": "una"}, "hi": None}
CONJUNCTION = {"en": "and", "es": "y", "hi": "और"}

# extra modifiers: (template, weight); kind-specific pools are added to the common one
EXTRAS_PRE: dict[str, dict[str, list[tuple[str, float]]]] = {
    "en": {
        "common": [
            ("small", 10),
            ("big", 8),
            ("large", 5),
            ("little", 4),
            ("shiny", 4),
            ("smooth", 3),
            ("bright", 4),
            ("dark", 4),
            ("light", 3),
            ("tiny", 2),
            ("whole", 2),
            ("single", 2),
            ("nice", 2),
            ("plain", 1),
            ("very small", 2),
            ("very big", 1),
        ],
        "block": [("plastic", 4), ("wooden", 3), ("toy", 4), ("solid", 1), ("painted", 1), ("foam", 1)],
        "produce": [("fresh", 4), ("ripe", 3), ("raw", 1), ("unripe", 1), ("juicy", 1), ("organic", 1)],
        "object": [("plastic", 4), ("metal", 2), ("new", 2), ("old", 2), ("used", 1)],
    },
    "es": {
        "common": [
            ("pequeñ{o}", 10),
            ("grande", 8),
            ("brillante", 4),
            ("lis{o}", 3),
            ("clar{o}", 3),
            ("oscur{o}", 3),
            ("enter{o}", 2),
            ("bonit{o}", 2),
            ("muy pequeñ{o}", 2),
            ("muy grande", 1),
        ],
        "block": [("de plástico", 4), ("de madera", 3), ("de juguete", 3), ("sólid{o}", 1)],
        "produce": [("fresc{o}", 4), ("madur{o}", 3), ("crud{o}", 1), ("jugos{o}", 1)],
        "object": [("de plástico", 4), ("de metal", 2), ("nuev{o}", 2), ("viej{o}", 2)],
    },
    "hi": {
        "common": [
            ("छोट{aa}", 10),
            ("बड़{aa}", 8),
            ("चमकदार", 4),
            ("चिकन{aa}", 3),
            ("सुंदर", 3),
            ("हल्क{aa}", 2),
            ("गहर{aa}", 2),
            ("मेज़ पर रख{aa} हु{AA}", 3),
            ("बहुत छोट{aa}", 2),
            ("साधारण", 1),
        ],
        "block": [("प्लास्टिक क{aa}", 4), ("लकड़ी क{aa}", 3), ("खिलौने जैस{aa}", 2), ("ठोस", 1)],
        "produce": [("ताज़{aa}", 4), ("पक{aa} हु{AA}", 3), ("कच्च{aa}", 1), ("रसील{aa}", 1)],
        "object": [("प्लास्टिक क{aa}", 4), ("धातु क{aa}", 2), ("नय{aa}", 2), ("पुरान{aa}", 2)],
    },
}

EXTRAS_POST: dict[str, list[tuple[str, float]]] = {
    "en": [
        ("on a table", 4),
        ("on the table", 3),
        ("in the picture", 2),
        ("with spots", 1),
        ("against a plain background", 1),
        ("lying down", 1),
        ("on a grey surface", 0),
        ("from the side", 1),
        ("in the image", 1),
        ("with a shadow", 1),
        ("standing up", 1),
        ("on a flat surface", 1),
        ("in the middle", 1),
        ("at an angle", 1),
        ("from above", 1),
    ],
    "es": [
        ("sobre la mesa", 4),
        ("en la mesa", 3),
        ("en la foto", 2),
        ("con manchas", 1),
        ("de lado", 1),
        ("en la imagen", 1),
        ("con sombra", 1),
        ("sobre una superficie", 1),
        ("en el centro", 1),
        ("desde arriba", 1),
    ],
    "hi": [],
}

# rare words: each annotator's own unusual vocabulary is drawn from these, Zipf-like
# (kept apart from the filler and shape words above)
RARE: dict[str, tuple[str, ...]] = {
    "en": tuple(
        """vibrant glossy matte delicious healthy tasty crunchy unpeeled speckled textured
        bumpy wrinkled dented tilted angled rotated geometric symmetrical isolated photographed closeup
        sitting resting placed kitchen counter desk floor grocery market garden farm child toddler
        educational building construction set lego wood rubber colored coloured pale deep dull
        faded vivid neon pastel cute ordinary typical regular normal perfect odd strange weird interesting
        blurry clear sharp focused lighting corner edge top bottom chunk slice entire cooked rotten
        clean dirty dusty wet dry cold warm heavy hollowed polished scratched chipped rounded squarish
        elongated stubby chunky slender curvy knobby waxy fuzzy velvety firm soft hard bruised blemished
        mottled streaked striped dotted ribbed grooved seamless oblong tapered bulbous plump skinny
        gleaming glistening shimmering translucent opaque transparent reflective metallic pearly satin
        powdery grainy gritty porous spongy rubbery leathery papery flaky crinkled creased folded bent
        warped twisted lopsided crooked uneven irregular asymmetrical misshapen flattened squashed
        squished swollen puffy inflated hefty bulky compact miniature petite massive enormous huge giant
        medium sized average modest standard generic simple basic fancy elegant decorative classic modern
        vintage antique homemade handmade manufactured molded carved sanded varnished glazed lacquered
        enameled coated wrapped packaged labeled stamped printed marked scuffed worn weathered aged
        overripe underripe blotchy freckled veined spotted marbled swirled flecked tinted shaded
        highlighted shadowed backlit sunlit dim gloomy murky hazy pixelated cropped zoomed framed
        centered positioned arranged displayed presented shown captured pictured depicted viewed seen
        visible noticeable prominent distinct obvious recognizable familiar common everyday household
        supermarket store bought farmed harvested picked peeled sliced chopped diced halved
        intact unbroken complete partial broken cracked split empty filled stuffed loaded
        sturdy flimsy fragile delicate durable rigid flexible bendy stiff springy squishy squeezable
        edible inedible nutritious sweet sour bitter tangy succulent starchy fibrous seedy pulpy
        ridged nubby pitted dimpled knobbly gnarled wrinkly shriveled dried withered wilted crisp
        toyish childlike playful colorful multicolored monochrome uniform consistent even saturated
        rich cool muted earthy natural artificial synthetic fake realistic lifelike model
        replica sample specimen example prop accessory ornament decoration figure figurine
        maple pine oak bamboo ceramic porcelain clay stone marble glass acrylic vinyl nylon
        styrofoam cardboard paper fabric cloth felt wool cotton silk velvet suede""".split()
    ),
    "es": tuple(
        """vibrante brillosa mate deliciosa sana sabrosa crujiente manchada texturizada arrugada
        inclinada girada geométrica simétrica aislada fotografiada cocina mostrador escritorio suelo mercado
        jardín granja niño educativo construcción juego goma pintada pálida intensa opaca desteñida
        viva pastel normal típica perfecta rara extraña interesante borrosa nítida iluminación
        esquina borde abajo trozo rebanada cocida podrida limpia sucia mojada seca fría
        pesada pulida rayada alargada delgadita gordita blanda dura firme rugosa estriada punteada""".split()
    ),
    "hi": tuple(
        """चमकीला स्वादिष्ट सेहतमंद कुरकुरा धब्बेदार झुर्रीदार टेढ़ा तिरछा घुमाया ज्यामितीय
        सममित अकेला रसोई फ़र्श बाज़ार बगीचा खेत बच्चा शैक्षिक निर्माण रबर रंगीन फीका
        सामान्य अजीब दिलचस्प धुंधला साफ़ रोशनी कोना किनारा ऊपर नीचे टुकड़ा पूरा सड़ा गंदा
        गीला सूखा ठंडा भारी मुलायम सख़्त धारीदार बिंदीदार मोटा""".split()
    ),
}


def nfc(text: str) -> str:
    return unicodedata.normalize("NFC", text)


def inflect(template: str, lang: str, gender: str, oblique: bool = False) -> str:
    """Fill the agreement markers of ``template`` for a noun of ``gender``."""
    if lang == "es":
        return template.replace("{o}", "a" if gender == "f" else "o")
    if lang == "hi":
        if gender == "f":
            return template.replace("{aa}", "ी").replace("{AA}", "ई")
        if oblique:
            return template.replace("{aa}", "े").replace("{AA}", "ए")
        return template.replace("{aa}", "ा").replace("{AA}", "आ")
    return template


def head_word(phrase: str, lang: str) -> str:
    words = phrase.split()
    return words[0] if lang == "es" else words[-1]


def lexeme_forms(template: str, lang: str) -> set[str]:
    """Every inflected form of a (single-word) template, e.g. roj{o} -> rojo, roja."""
    return {inflect(template, lang, g, o) for g in ("m", "f") for o in (False, True)}
