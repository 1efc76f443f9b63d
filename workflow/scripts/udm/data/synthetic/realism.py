"""Measured statistics of a (synthetic or real) description table, to compare
the generator's output with DATA-FACTS: counts, lengths, hapax share, the
shares of descriptions that name the class / the true colour / another colour,
and per-instance spread (how many instances a word like "red" reaches)."""

from __future__ import annotations

import re
from collections import Counter

import pandas as pd

from udm.data.synthetic.classes import PALETTE
from udm.data.synthetic.lexicon import (
    COLOURS,
    EXTRAS_POST,
    EXTRAS_PRE,
    FRAMES,
    NOUNS,
    PREDICATIVE,
    RARE,
    inflect,
    lexeme_forms,
    nfc,
)

# \w misses Devanagari vowel signs (category M); the danda । ends a sentence
_WORD = re.compile(r"[\w\u0900-\u0963\u0966-\u097F]+")


def words(text: str) -> list[str]:
    return _WORD.findall(nfc(text).lower())


def description_stats(
    descriptions: pd.DataFrame, instances: pd.DataFrame, colours: dict[str, str], lang: str
) -> dict[str, float]:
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
        "per_instance_min": int(per_instance.min()),
        "per_instance_mean": float(per_instance.mean()),
        "per_instance_max": int(per_instance.max()),
        "words_per_description": sum(counts.values()) / n,
        "word_types": len(counts),
        "hapax_share": sum(1 for c in counts.values() if c == 1) / max(len(counts), 1),
        "share_name_class": named / n,
        "share_true_colour": true / n,
        "share_wrong_colour": wrong / n,
    }


# ---- per-instance spread (how many instances a word reaches) -------------------


def instances_using(tokens: pd.DataFrame, word: str) -> int:
    """Number of instances with ``word`` among the tokens of at least one of
    their descriptions (``tokens``: the "tokens" artifact, a list per row)."""
    hits = tokens["tokens"].map(lambda toks: word in toks)
    return int(tokens.loc[hits, "instance_id"].nunique())


def instance_reach(tokens: pd.DataFrame) -> pd.Series:
    """Per token, the number of instances it reaches (descending, ties by token)."""
    pairs = tokens[["instance_id", "tokens"]].explode("tokens").dropna(subset=["tokens"])
    reach = pairs.groupby("tokens")["instance_id"].nunique().rename("instances")
    reach.index.name = "token"
    return reach.sort_index().sort_values(ascending=False, kind="mergesort")


def spread_stats(tokens: pd.DataFrame, words_of_interest=("red", "yellow", "cube"), fillers=()) -> dict[str, int]:
    """DATA-FACTS per-instance figures: instances reached by each word of
    interest, word types reaching >= 3 instances, and the widest reach of any
    filler word (``fillers``: words that say nothing about class or colour)."""
    reach = instance_reach(tokens)
    out = {f"instances_using_{w}": int(reach.get(w, 0)) for w in words_of_interest}
    out["types_on_3_or_more_instances"] = int((reach >= 3).sum())
    filler_reach = reach[reach.index.isin(list(fillers))]
    out["max_filler_instances"] = int(filler_reach.max()) if len(filler_reach) else 0
    return out


def filler_words(lang: str) -> frozenset[str]:
    """Words of the padding vocabulary (size, lighting, "table", rare words),
    without the words of description frames ("picture", "image", "object")."""
    pools = list(EXTRAS_PRE[lang].values()) + [EXTRAS_POST[lang]]
    words_ = {
        nfc(inflect(w, lang, g, o)).lower()
        for pool in pools
        for text, _ in pool
        for w in text.split()
        for g in ("m", "f")
        for o in (False, True)
    }
    words_ |= {nfc(w).lower() for w in RARE[lang]}
    frames = {nfc(w).lower() for f, _ in FRAMES[lang] + PREDICATIVE[lang] for w in inflect(f, lang, "m").split()}
    return frozenset(words_ - frames)
