"""Measured statistics of a (synthetic or real) description table, to compare
the generator's output with DATA-FACTS: counts, lengths, hapax share, and the
shares of descriptions that name the class / the true colour / another colour."""

from __future__ import annotations

import re
from collections import Counter

import pandas as pd

from .classes import PALETTE
from .lexicon import COLOURS, NOUNS, inflect, lexeme_forms, nfc

# \w misses Devanagari vowel signs (category M); the danda । ends a sentence
_WORD = re.compile(r"[\w\u0900-\u0963\u0966-\u097F]+")


def words(text: str) -> list[str]:
    return _WORD.findall(nfc(text).lower())


def description_stats(descriptions: pd.DataFrame, instances: pd.DataFrame, colours: dict[str, str],
                      lang: str) -> dict[str, float]:
    """Statistics of one language's descriptions; ``colours`` maps instance -> true colour."""
    d = descriptions[descriptions.language == lang]
    cls = dict(zip(instances.instance_id, instances["class"]))
    colour_forms = {c: {nfc(f) for v in COLOURS[lang][c] for f in lexeme_forms(v, lang)} for c in PALETTE}
    counts: Counter = Counter()
    named = true = wrong = 0
    for iid, text in zip(d.instance_id, d.text):
        toks = words(text)
        counts.update(toks)
        joined = " " + " ".join(toks) + " "
        names = {nfc(inflect(n, lang, gnd, o)).lower() for n, gnd, _ in NOUNS[lang][cls[iid]] for o in (False, True)}
        named += any(f" {n} " in joined for n in names)
        ts = set(toks)
        true += bool(ts & colour_forms[colours[iid]])
        wrong += any(ts & forms for c, forms in colour_forms.items() if c != colours[iid])
    per_instance = d.groupby("instance_id").size()
    n = max(len(d), 1)
    return {
        "descriptions": len(d),
        "per_instance_min": int(per_instance.min()), "per_instance_mean": float(per_instance.mean()),
        "per_instance_max": int(per_instance.max()),
        "words_per_description": sum(counts.values()) / n,
        "word_types": len(counts),
        "hapax_share": sum(1 for c in counts.values() if c == 1) / max(len(counts), 1),
        "share_name_class": named / n, "share_true_colour": true / n, "share_wrong_colour": wrong / n,
    }
