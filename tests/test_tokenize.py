"""Tokenizer: Unicode handling in en/es/hi, stop words, keep-list, stemming."""

import unicodedata

import numpy as np
import pandas as pd
import pytest

from udm.core.artifacts import read_table, write_table
from udm.core.errors import InputError
from udm.text.tokenize import (
    DEFAULT_KEEP_WORDS,
    KEEP_WORDS_BY_LANGUAGE,
    description_token_pairs,
    keep_words_with,
    mention_counts,
    normalize_token,
    stop_words,
    tokenize,
    tokenize_descriptions,
)

NFD = lambda s: unicodedata.normalize("NFD", s)  # noqa: E731


@pytest.mark.parametrize(
    "text, language",
    [
        ("Un plátano amarillo y un limón", "es"),
        ("यह हरी पीले किताब ख़ सब्ज़ी है", "hi"),
        ("Crème brûlée coloured cube", "en"),
    ],
)
def test_nfc_and_nfd_input_give_the_same_tokens(text, language):
    nfc = tokenize(unicodedata.normalize("NFC", text), language)
    assert nfc == tokenize(NFD(text), language)
    assert all(t == unicodedata.normalize("NFC", t) for t in nfc)


def test_casefold():
    assert tokenize("A RED Banana", "en") == ["red", "banana"]
    assert tokenize("PLÁTANO Amarillo", "es") == ["plátano", "amarillo"]


def test_spanish_accents_kept():
    assert tokenize("limón plátano maíz", "es") == ["limón", "plátano", "maíz"]


@pytest.mark.parametrize("word", ["हरी", "पीले", "किताब", "ख़", "गुलाबी", "रंग", "गाँठ", "सब्ज़ी", "बैंगनी"])
def test_devanagari_words_stay_whole(word):
    assert tokenize(f"यह {word} है।", "hi") == [unicodedata.normalize("NFC", word)]


def test_precomposed_and_decomposed_nukta_agree():
    assert tokenize("\u0959", "hi") == tokenize("\u0916\u093c", "hi") == ["\u0916\u093c"]


def test_zero_width_joiner_does_not_split_a_word():
    assert tokenize("क्\u200dया", "hi") == ["क्या"]


def test_digits_and_punctuation_split_off():
    assert tokenize("red,green.blue!(yellow)", "en") == ["red", "green", "blue", "yellow"]
    assert tokenize("2 bananas", "en") == ["bananas"]
    # digits are separators, never tokens: "3d" leaves "d" (an English stop word)
    assert tokenize("3d", "en") == []
    assert tokenize("3d", "en", keep_words=frozenset({"d"})) == ["d"]
    assert tokenize("लाल।हरा", "hi") == ["लाल", "हरा"]
    assert tokenize("123 456", "es") == []


def test_hyphenated_words_split():
    assert tokenize("semi-cylinder", "en") == ["semi", "cylinder"]


@pytest.mark.parametrize(
    "text, language, expected",
    [
        ("this is a picture of the", "en", ["picture"]),
        ("esto es una foto de los", "es", ["foto"]),
        ("यह एक केला है और", "hi", ["केला"]),
    ],
)
def test_stop_words_removed(text, language, expected):
    assert tokenize(text, language) == expected


@pytest.mark.parametrize("language", ["en", "es"])
def test_keep_list_words_are_stop_words_that_survive(language):
    for word in KEEP_WORDS_BY_LANGUAGE[language]:
        assert word in stop_words(language), word  # otherwise the entry is pointless
        assert tokenize(word, language) == [word]
        assert tokenize(word, language, keep_words=frozenset()) == []
    assert KEEP_WORDS_BY_LANGUAGE[language] <= DEFAULT_KEEP_WORDS


@pytest.mark.parametrize(
    "language, words",
    [
        (
            "en",
            "red green blue yellow orange purple white brown light dark round half long "
            "small large big little side cube cuboid cylinder semicylinder arch triangle "
            "rectangular block wedge prism semicircle shaped banana lime tomato mug",
        ),
        (
            "es",
            "rojo roja verde azul amarillo amarilla naranja morado blanco marrón claro "
            "oscuro redondo medio largo pequeño grande grandes lado cubo cilindro arco "
            "triángulo bloque plátano limón",
        ),
        ("hi", "लाल हरा हरी हरे पीला पीली पीले नीला नारंगी बैंगनी सफ़ेद भूरा गोल आधा छोटा बड़ा लंबा घन बेलन केला नींबू टमाटर"),
    ],
)
def test_domain_words_survive_in_all_languages(language, words):
    expected = [unicodedata.normalize("NFC", w) for w in words.split()]
    assert tokenize(words, language) == expected


def test_stemming_on_and_off():
    assert tokenize("bananas cubes", "en") == ["bananas", "cubes"]
    assert tokenize("bananas cubes", "en", stem=True) == ["banana", "cube"]
    es = tokenize("rojo roja rojos", "es", stem=True)
    assert len(set(es)) == 1 and es[0] != "rojo"
    hi = tokenize("हरा हरी हरे", "hi", stem=True)
    assert len(set(hi)) == 1


def test_normalize_token():
    assert normalize_token("Limón", "es") == "limón"
    assert normalize_token(NFD("Limón"), "es") == "limón"
    assert normalize_token("\u0959", "hi") == "\u0916\u093c"
    assert normalize_token("Bananas", "en", stem=True) == tokenize("bananas", "en", stem=True)[0]
    assert normalize_token("round", "en") == "round"
    assert normalize_token("the", "en") == "the"  # mapped, not filtered
    assert normalize_token("semi-cylinder", "en") is None
    assert normalize_token("3", "en") is None


def test_unknown_language_is_an_input_error():
    with pytest.raises(InputError, match="unsupported language"):
        tokenize("hola", "xx")


def _descriptions(language, texts):
    return pd.DataFrame(
        {
            "description_id": [f"{language}-{iid}-{k:03d}" for k, (iid, _) in enumerate(texts)],
            "instance_id": [iid for iid, _ in texts],
            "language": language,
            "annotator": "a",
            "text": [t for _, t in texts],
        }
    )


def test_tokenize_descriptions_and_parquet_roundtrip(tmp_path):
    desc = _descriptions(
        "en", [("cube_1", "A red cube, red!"), ("banana_1", "this is a"), ("banana_1", "a yellow banana")]
    ).iloc[::-1]
    out = tokenize_descriptions(desc, "en")
    assert list(out.columns) == ["description_id", "instance_id", "tokens"]
    assert list(out["description_id"]) == sorted(desc["description_id"])
    by_id = dict(zip(out["description_id"], out["tokens"]))
    assert list(by_id["en-cube_1-000"]) == ["red", "cube", "red"]
    assert list(by_id["en-banana_1-001"]) == []  # kept: still evidence of the instance
    write_table(out, tmp_path / "t.parquet", "tokens")
    back = read_table(tmp_path / "t.parquet", "tokens")
    assert [list(t) for t in back["tokens"]] == [list(t) for t in out["tokens"]]


def test_tokenize_descriptions_rejects_bad_rows():
    desc = _descriptions("en", [("cube_1", "red"), ("cube_1", None)])
    with pytest.raises(InputError, match="en-cube_1-001: description text is missing"):
        tokenize_descriptions(desc, "en", source="d.parquet")
    desc = _descriptions("en", [("cube_1", "red")])
    desc.loc[0, "language"] = "es"
    with pytest.raises(InputError, match="en-cube_1-000"):
        tokenize_descriptions(desc, "en")


def test_mention_counts_count_descriptions_not_occurrences():
    desc = _descriptions("en", [("cube_1", "red red cube"), ("cube_1", "red"), ("cube_2", "blue")])
    counts = mention_counts(tokenize_descriptions(desc, "en"))
    got = {(i, t): n for i, t, n in counts.itertuples(index=False)}
    assert got == {("cube_1", "red"): 2, ("cube_1", "cube"): 1, ("cube_2", "blue"): 1}


def test_description_token_pairs_match_explode_and_drop_duplicates():
    tokens = pd.DataFrame(
        {
            "description_id": ["d1", "d2", "d3", "d1", "d4"],
            "instance_id": ["a", "a", "b", "a", "c"],
            "tokens": [["red", "cube", "red"], [], ["cube", None, "big"], np.array(["cube", "toy"]), None],
        }
    )
    reference = tokens.explode("tokens").dropna(subset=["tokens"]).rename(columns={"tokens": "token"})
    reference["token"] = reference["token"].astype(str)
    reference = reference.drop_duplicates(["description_id", "token"]).reset_index(drop=True)
    pairs = description_token_pairs(tokens)
    pd.testing.assert_frame_equal(pairs, reference)
    assert list(zip(pairs["description_id"], pairs["token"])) == [
        ("d1", "red"),
        ("d1", "cube"),
        ("d3", "cube"),
        ("d3", "big"),
        ("d1", "toy"),
    ]


def test_extra_keep_words_from_config_are_normalized():
    keep = keep_words_with(["Both", NFD("Más")])
    assert DEFAULT_KEEP_WORDS < keep
    assert tokenize("both cubes", "en", keep_words=keep) == ["both", "cubes"]
    assert tokenize("both cubes", "en") == ["cubes"]
    assert tokenize("más rojo", "es", keep_words=keep) == ["más", "rojo"]


def test_category_words_are_tokenized_like_descriptions():
    """A hyphenated annotation word gives each of its tokens the category."""
    import pandas as pd

    from udm.text.tokenize import normalize_categories

    cats = pd.DataFrame(
        {
            "language": ["en", "en", "en"],
            "token": ["long-cone", "Red", "the"],
            "category": ["shape", "colour", "object"],
        }
    )
    out = normalize_categories(cats, stem=False)
    assert dict(zip(out["token"], out["category"])) == {"long": "shape", "cone": "shape", "red": "colour"}
