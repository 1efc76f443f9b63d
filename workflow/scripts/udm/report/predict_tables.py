"""Tables of a prediction run: the top words of every new image (with its best
word of each category), and the new images ranked for chosen words (from the
``word_probabilities`` artifact, ranked by `udm.models.deploy.word_ranking`)."""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd

from udm.core.errors import InputError

TOP_WORD_COLUMNS = [
    "image_id",
    "instance_id",
    "language",
    "features",
    "method",
    "latent_dim",
    "rank",
    "concept",
    "category",
    "probability",
    "calibrated",
    "base_rate",
    "score",
    "rank_by",
    "common",
]
RETRIEVAL_COLUMNS = [
    "language",
    "features",
    "method",
    "latent_dim",
    "concept",
    "image_rank",
    "image_id",
    "instance_id",
    "probability",
    "calibrated",
    "score",
    "rank_by",
]


def select_model(probabilities: pd.DataFrame, language: str, method: str) -> pd.DataFrame:
    """The rows of one language and method (UDM: one latent size per model set)."""
    rows = probabilities[(probabilities["language"] == language) & (probabilities["method"] == method)]
    if rows.empty:
        raise InputError(None, f"no final models of language '{language}' and method '{method}'")
    return rows


def top_words(probabilities: pd.DataFrame, k: int) -> pd.DataFrame:
    """Per new image (and language and method), its k best-ranked words that
    are not left out, and on every row the image's best word of each category
    (``top_colour``, ... where concepts have categories)."""
    from udm.core.vocab import CATEGORIES
    from udm.models.deploy.word_ranking import category_tops

    # left-out words rank after every kept one: ranks 1..k are the kept words'
    top = probabilities[(probabilities["rank"] <= k) & ~probabilities["left_out"]]
    top = top.sort_values(["language", "method", "image_id", "rank"], kind="mergesort")
    tops = category_tops(probabilities, CATEGORIES)
    keys = ["language", "features", "method", "latent_dim", "image_id"]
    extra = [c for c in tops.columns if c not in keys]
    return top[TOP_WORD_COLUMNS].merge(tops, on=keys, how="left")[[*TOP_WORD_COLUMNS, *extra]]


def default_words(summary: pd.DataFrame, language: str, n: int = 6) -> list[str]:
    """The n concepts with the most positive training instances (ties by name)."""
    rows = summary[(summary["language"] == language) & summary["trained"].astype(bool)]
    rows = rows.sort_values(["n_pos_instances", "concept"], ascending=[False, True], kind="mergesort")
    return rows["concept"].head(n).astype(str).tolist()


def retrieval(probabilities: pd.DataFrame, words: Sequence[str], language: str, method: str) -> pd.DataFrame:
    """Every new image ranked by probability for each of `words` (one
    language and method); a word without a final classifier is an error
    listing some that have one."""
    rows = select_model(probabilities, language, method)
    known = set(rows["concept"])
    unknown = [w for w in words if w not in known]
    if unknown:
        raise InputError(
            None,
            f"config key 'predict.words': {unknown[0]!r} has no final classifier in '{language}' "
            f"(words with one: {', '.join(sorted(known)[:20])}{', ...' if len(known) > 20 else ''})",
        )
    out = rows[rows["concept"].isin(list(words))].copy()
    order = {w: i for i, w in enumerate(words)}
    out["_order"] = out["concept"].map(order)
    out = out.sort_values(["_order", "image_rank"], kind="mergesort")
    return out[RETRIEVAL_COLUMNS].reset_index(drop=True)
