"""Turn an abstract description plan into a sentence in en / es / hi.

A plan says *what* an annotator mentions (noun, colours, shape, extra
modifiers, the frame); this module only knows grammar: word order, articles,
gender / case agreement (Spanish rojo/roja, Hindi हरा/हरी/हरे), and typos.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from udm.data.synthetic.lexicon import ARTICLES, CONJUNCTION, SHAPES, inflect, nfc


@dataclass
class Plan:
    frame: str  # template with {N}/{A}/{O} or, without a noun, {P}
    noun: tuple[str, str] | None  # (template, gender)
    colours: list[str] = field(default_factory=list)  # colour word templates
    shape: str | None = None  # shape key
    pre: list[str] = field(default_factory=list)  # extra modifiers (templates)
    post: list[str] = field(default_factory=list)  # extra trailing phrases
    colour_phrase: bool = False  # Hindi "पीले रंग का" / Spanish "de color amarillo"


def _join(words: list[str], lang: str) -> str:
    if len(words) <= 1:
        return " ".join(words)
    return " ".join(words[:-1]) + f" {CONJUNCTION[lang]} " + words[-1]


def realize(plan: Plan, lang: str) -> str:
    if lang == "en":
        return nfc(_english(plan))
    if lang == "es":
        return nfc(_spanish(plan))
    return nfc(_hindi(plan))


def _english(plan: Plan) -> str:
    shape = SHAPES["en"][plan.shape] if plan.shape else None
    colours = _join(plan.colours, "en") if plan.colours else None
    if plan.noun is None:
        adj = _join([w for w in plan.pre + ([colours] if colours else []) + ([shape] if shape else [])], "en")
        return plan.frame.replace("{P}", adj)
    words = plan.pre + ([colours] if colours else []) + ([shape] if shape else []) + [plan.noun[0]]
    phrase = " ".join(words + plan.post)
    article = "an" if phrase[0] in "aeiou" else "a"
    return plan.frame.replace("{N}", phrase).replace("{A}", f"{article} {phrase}")


def _spanish(plan: Plan) -> str:
    gender = plan.noun[1] if plan.noun else "m"
    shape = SHAPES["es"][plan.shape] if plan.shape else None
    before = []
    if shape and shape.startswith("pre:"):
        before, shape = [inflect(shape[4:], "es", gender)], None
    colours = [inflect(c, "es", gender) for c in plan.colours]
    colour_text = _join(colours, "es") if colours else None
    if colour_text and plan.colour_phrase:
        colour_text = "de color " + _join([inflect(c, "es", "m") for c in plan.colours], "es")
    adjs = ([inflect(shape, "es", gender)] if shape else []) + ([colour_text] if colour_text else [])
    extras = [inflect(p, "es", gender) for p in plan.pre]
    if plan.noun is None:
        return plan.frame.replace("{P}", _join(before + adjs + extras, "es"))
    phrase = " ".join(before + [plan.noun[0]] + adjs + extras + plan.post)
    article = ARTICLES["es"][gender]
    return plan.frame.replace("{N}", phrase).replace("{A}", f"{article} {phrase}")


def _hindi(plan: Plan) -> str:
    gender = plan.noun[1] if plan.noun else "m"
    oblique = "{O}" in plan.frame

    def agree(template: str) -> str:
        return inflect(template, "hi", gender, oblique)

    colours = [agree(c) for c in plan.colours]
    colour_text = _join(colours, "hi") if colours else None
    if colour_text and plan.colour_phrase:
        colour_text = _join([inflect(c, "hi", "m", True) for c in plan.colours], "hi") + " रंग " + agree("क{aa}")
    shape = agree(SHAPES["hi"][plan.shape]) if plan.shape else None
    adjs = [agree(p) for p in plan.pre] + ([colour_text] if colour_text else []) + ([shape] if shape else [])
    frame = inflect(plan.frame, "hi", gender)  # frame's own agreement (direct case)
    if plan.noun is None:
        return frame.replace("{P}", _join(adjs, "hi"))
    phrase = " ".join(adjs + [agree(plan.noun[0])])
    return frame.replace("{N}", phrase).replace("{O}", phrase)


# ---- typos ------------------------------------------------------------------

_KEYS = "qwertyuiop asdfghjkl zxcvbnm"
_ACCENTS = str.maketrans("áéíóúñ", "aeioun")
_HI_SIGNS = "ािीुूेैोौंँ़्"
_HI_SWAP = {
    "ि": "ी",
    "ी": "ि",
    "ु": "ू",
    "ू": "ु",
    "े": "ै",
    "ै": "े",
    "ो": "ौ",
    "ौ": "ो",
    "ं": "ँ",
    "ँ": "ं",
    "त": "ट",
    "ट": "त",
    "द": "ड",
    "ड": "द",
    "स": "श",
    "श": "स",
    "ब": "व",
    "व": "ब",
    "न": "ण",
}


def _neighbour(ch: str, g: np.random.Generator) -> str:
    i = _KEYS.find(ch)
    if i < 0:
        return ch
    options = [_KEYS[j] for j in (i - 1, i + 1) if 0 <= j < len(_KEYS) and _KEYS[j] != " "]
    return options[int(g.integers(len(options)))] if options else ch


def misspell(word: str, lang: str, g: np.random.Generator) -> str:
    """One character-level edit, the kind people make when typing fast."""
    if lang == "hi":
        return _misspell_devanagari(word, g)
    if lang == "es" and word.translate(_ACCENTS) != word and g.random() < 0.5:
        return word.translate(_ACCENTS)
    if len(word) < 3:
        return word
    i = int(g.integers(1, len(word)))
    op = g.random()
    if op < 0.3:
        return word[:i] + word[i + 1 :]
    if op < 0.5:
        return word[:i] + word[i] * 2 + word[i + 1 :] if i < len(word) else word + word[-1]
    if op < 0.75 and i < len(word) - 1:
        return word[:i] + word[i + 1] + word[i] + word[i + 2 :]
    return word[:i] + _neighbour(word[i] if i < len(word) else word[-1], g) + word[i + 1 :]


_HI_VOWEL_SIGNS = "ािीुूेैोौ"


def _misspell_devanagari(word: str, g: np.random.Generator) -> str:
    """Swap a look-alike letter or vowel sign, drop or add a sign; never leaves
    a vowel sign at the start of the word, result is NFC."""
    chars = list(word)
    op = g.random()
    swaps = [i for i, c in enumerate(chars) if c in _HI_SWAP]
    signs = [i for i, c in enumerate(chars) if c in _HI_SIGNS and i > 0]
    consonants = [i for i, c in enumerate(chars) if "\u0915" <= c <= "\u0939"]
    if op < 0.35 and swaps:
        i = swaps[int(g.integers(len(swaps)))]
        chars[i] = _HI_SWAP[chars[i]]
    elif op < 0.6 and signs:
        del chars[signs[int(g.integers(len(signs)))]]
    elif op < 0.85 and consonants:
        i = consonants[int(g.integers(len(consonants)))]
        if i + 1 < len(chars) and chars[i + 1] in _HI_SIGNS:
            chars[i + 1] = _HI_VOWEL_SIGNS[int(g.integers(len(_HI_VOWEL_SIGNS)))]
        else:
            chars.insert(i + 1, _HI_VOWEL_SIGNS[int(g.integers(len(_HI_VOWEL_SIGNS)))])
    elif len(consonants) >= 2:
        i, j = consonants[int(g.integers(len(consonants)))], consonants[int(g.integers(len(consonants)))]
        chars[i], chars[j] = chars[j], chars[i]
    out = nfc("".join(chars))
    return out if out and out[0] not in _HI_SIGNS else word
