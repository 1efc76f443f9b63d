"""Unicode-correct tokenization of crowd descriptions (English, Spanish, Hindi).

Rules, in order:

1. NFC, casefold, NFC again (casefolding can leave non-NFC sequences), so NFC and
   NFD input give the same tokens.  Invisible format characters (Unicode category
   Cf: zero-width joiner / non-joiner, soft hyphen, BOM, bidi marks) are removed, so
   "क्‍या" with a ZWJ equals "क्या".
2. A word is a maximal run of letters (categories L*) and combining marks (M*):
   Devanagari vowel signs, anusvara, chandrabindu, nukta and virama stay inside the
   word ("हरी", "पीले", "ख़"), Spanish accents are kept ("limón").  Everything else
   separates words: punctuation, spaces, hyphens ("semi-cylinder" -> "semi",
   "cylinder"), apostrophes ("banana's" -> "banana", "s"), the danda "।", and
   digits.  Digits are never tokens: "3d" -> "d" (which English then drops as a
   stop word).  A run without any letter (a stray mark) is dropped.
3. Stop words of the language (``stopwordsiso``, offline) are removed, except the
   domain keep-list `DEFAULT_KEEP_WORDS`: colour, shape, size and object(-part)
   words that the stop lists happen to contain and that are concepts here.
4. Optional Snowball stemming (after stop-word removal, which works on surface
   forms).
"""

from __future__ import annotations

import logging
import unicodedata
from functools import cache, lru_cache
from itertools import chain

import numpy as np
import pandas as pd
import snowballstemmer
import stopwordsiso

from udm.core.errors import InputError

log = logging.getLogger(__name__)

# Words the stopwordsiso lists drop but that describe colour, shape, size or an
# object (part) in this domain.  Found by checking the en/es/hi lists against the
# domain vocabulary (colours, block shapes, produce and UW object names, size words,
# object parts).  The Hindi list drops none of them; Spanish "claro" is the
# "light" of "verde claro".  Counting words ("one", "dos") stay stop words.
KEEP_WORDS_BY_LANGUAGE: dict[str, frozenset[str]] = {
    "en": frozenset(
        """round half long longer longest small smaller smallest large big little
        thin thick high higher low lower side sides top bottom front back face faces
        point pointed points tip line ring mug""".split()
    ),
    "es": frozenset("claro medio largo gran grandes lado bajo".split()),
    "hi": frozenset(),
}
DEFAULT_KEEP_WORDS: frozenset[str] = frozenset().union(*KEEP_WORDS_BY_LANGUAGE.values())


def keep_words_with(extra_words=()) -> frozenset[str]:
    """`DEFAULT_KEEP_WORDS` plus user-given words (config), normalized like text."""
    return DEFAULT_KEEP_WORDS | frozenset(_normalize(str(w)) for w in extra_words)


SNOWBALL_ALGORITHMS: dict[str, str] = {"en": "english", "es": "spanish", "hi": "hindi"}


def _check_language(language: str) -> None:
    if language not in SNOWBALL_ALGORITHMS:
        raise InputError(None, f"unsupported language {language!r}; supported: {sorted(SNOWBALL_ALGORITHMS)}")


def _normalize(text: str) -> str:
    text = unicodedata.normalize("NFC", text).casefold()
    if not text.isascii():  # ASCII has no format (Cf) character: skip the per-character scan
        text = "".join(ch for ch in text if unicodedata.category(ch) != "Cf")
    return unicodedata.normalize("NFC", text)


@cache
def _char_kind(ch: str) -> int:
    """2 = letter, 1 = combining mark, 0 = separator."""
    cat = unicodedata.category(ch)
    return 2 if cat[0] == "L" else 1 if cat[0] == "M" else 0


def _words(text: str) -> list[str]:
    """Maximal runs of letters + marks in normalized `text` that contain a letter."""
    words: list[str] = []
    start = -1
    has_letter = False
    for i, ch in enumerate(text):
        kind = _char_kind(ch)
        if kind:
            if start < 0:
                start, has_letter = i, False
            has_letter = has_letter or kind == 2
        elif start >= 0:
            if has_letter:
                words.append(text[start:i])
            start = -1
    if start >= 0 and has_letter:
        words.append(text[start:])
    return words


@cache
def stop_words(language: str) -> frozenset[str]:
    """The language's stopwordsiso list, normalized like the text."""
    _check_language(language)
    return frozenset(_normalize(w) for w in stopwordsiso.stopwords(language))


@cache
def _stemmer(language: str):
    _check_language(language)
    return snowballstemmer.stemmer(SNOWBALL_ALGORITHMS[language])


@lru_cache(maxsize=200_000)
def _stem_word(word: str, language: str) -> str:
    # snowballstemmer is pure Python: cache, crowd vocabularies are small
    return _stemmer(language).stemWord(word)


def _stem_all(words: list[str], language: str) -> list[str]:
    return [_stem_word(w, language) for w in words]


def tokenize(
    text: str,
    language: str,
    *,
    stem: bool = False,
    keep_words: frozenset[str] = DEFAULT_KEEP_WORDS,
) -> list[str]:
    """Tokens of one description, in text order (duplicates kept)."""
    drop = stop_words(language)
    words = [w for w in _words(_normalize(text)) if w in keep_words or w not in drop]
    return _stem_all(words, language) if stem else words


def normalize_token(word: str, language: str, stem: bool = False) -> str | None:
    """Map a single word (e.g. of a concept-category table) onto its token form.

    Returns None when `word` is not exactly one word under the tokenizer's rules
    (e.g. "semi-cylinder", "3"), so the caller can report it.  Stop words are not
    removed here: a category word is mapped, not filtered.
    """
    _check_language(language)
    words = _words(_normalize(word))
    if len(words) != 1:
        return None
    return _stem_all(words, language)[0] if stem else words[0]


def tokenize_descriptions(
    descriptions: pd.DataFrame,
    language: str,
    *,
    stem: bool = False,
    keep_words: frozenset[str] = DEFAULT_KEEP_WORDS,
    source: str | None = None,
) -> pd.DataFrame:
    """The "tokens" artifact of one language's rows of the "descriptions" artifact.

    A description whose tokens are all stop words keeps its row with an empty
    list: it is still evidence (its instance was described, without the word).
    `source` names the input file in error messages.
    """
    _check_language(language)
    if "language" in descriptions:
        other = descriptions[descriptions["language"] != language]
        if len(other):
            row = other.iloc[0]
            raise InputError(source, f"language {row['language']!r}, expected {language!r}", row["description_id"])
    missing = descriptions["text"].isna()
    if missing.any():
        raise InputError(source, "description text is missing", descriptions.loc[missing, "description_id"].iloc[0])
    tokens = [tokenize(str(t), language, stem=stem, keep_words=keep_words) for t in descriptions["text"]]
    out = pd.DataFrame(
        {
            "description_id": descriptions["description_id"].astype(str).to_numpy(),
            "instance_id": descriptions["instance_id"].astype(str).to_numpy(),
            "tokens": pd.Series(tokens, dtype=object).to_numpy(),
        }
    )
    return out.sort_values("description_id", kind="mergesort").reset_index(drop=True)


def description_token_pairs(tokens: pd.DataFrame) -> pd.DataFrame:
    """One row per (description_id, instance_id, token) with the token used at
    least once in the description (first use kept, in row and token order)."""
    # flat arrays and integer codes: DataFrame.explode + drop_duplicates on
    # strings cost several times more, and labels need this per fold and fraction
    cells = [_present_tokens(cell) for cell in tokens["tokens"].to_numpy()]
    rows = np.repeat(np.arange(len(cells)), [len(c) for c in cells])
    words = pd.Series(list(chain.from_iterable(cells)), dtype=object).astype(str)
    codes = pd.DataFrame(
        {"description": pd.factorize(tokens["description_id"])[0][rows], "token": pd.factorize(words)[0]}
    )
    first = ~codes.duplicated().to_numpy()
    pairs = tokens[["description_id", "instance_id"]].iloc[rows[first]].reset_index(drop=True)
    pairs["token"] = words[first].reset_index(drop=True)
    return pairs


def _present_tokens(cell) -> list:
    """A tokens cell as a list (a scalar is one token), missing tokens (None, NaN) left out."""
    if isinstance(cell, np.ndarray):
        cell = cell.tolist()
    elif not pd.api.types.is_list_like(cell):
        cell = [cell]
    return [tok for tok in cell if isinstance(tok, str) or not pd.isna(tok)]


def mention_counts(tokens: pd.DataFrame) -> pd.DataFrame:
    """The "mentions" artifact: per (instance, token), how many of the instance's
    descriptions use the token at least once."""
    pairs = description_token_pairs(tokens)
    counts = pairs.groupby(["instance_id", "token"], sort=True).size()
    out = counts.rename("n_descriptions").reset_index()
    out["n_descriptions"] = out["n_descriptions"].astype("int32")
    return out


def normalize_categories(categories: pd.DataFrame, stem: bool) -> pd.DataFrame:
    """Concept categories with their words tokenized like the descriptions, so
    they match the concept tokens (e.g. when stemming is on). A word of several
    tokens gives each of them its category ("long-cone": "long" and "cone" are
    shapes); a token that two words give different categories keeps the first
    row's (categories come sorted by language and word)."""
    if categories.empty:
        return categories
    tokens = [tokenize(t, lang, stem=stem) for t, lang in zip(categories["token"], categories["language"])]
    unusable = categories[[not t for t in tokens]]
    if len(unusable):
        log.warning(
            "%d category words give no token (stop words?) and are left out: %s",
            len(unusable),
            ", ".join(unusable["token"].head(5)),
        )
    categories = categories.assign(token=tokens).explode("token").dropna(subset=["token"])
    return categories.drop_duplicates(["language", "token"]).reset_index(drop=True)


def wordless_instances(tokens: pd.DataFrame) -> list[str]:
    """The instances none of whose descriptions kept a token (stop words or
    punctuation only), sorted."""
    has_word = tokens["tokens"].map(len).gt(0).groupby(tokens["instance_id"]).any()
    return sorted(map(str, has_word.index[~has_word.to_numpy()]))
