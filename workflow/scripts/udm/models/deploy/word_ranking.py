"""Which words fit a new object: ranking the final models' words per image.

A raw final probability answers "would this classifier call it so", and the
final classifiers are confident: many words sit near 1 for every object, and
words annotators use for nearly everything ("image", "big") come first. The
rankings (config ``predict.rank_by``):

- ``probability``: the raw probability;
- ``calibrated``: the calibrated probability (`udm.models.calibration`), the
  chance that people would use the word for this object;
- ``lift``: calibrated / the word's base rate among the training objects, how
  much more likely the word is for this object than for an average one;
- ``log_odds``: logit(calibrated) - logit(base rate), the same evidence on the
  log-odds scale.

A word whose base rate is at least ``common_base_rate`` is marked ``common``;
words in ``leave_out`` (and the common ones with ``leave_out_common``) are
ranked after every other word and marked ``left_out``: they stay in the
probabilities, they only leave the top words. Ties go to the higher raw
probability, then the name, so a word's order of images under any ranking of a
strictly increasing map is the raw probability's.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import pandas as pd

from udm.core.artifacts import order_table
from udm.core.errors import InputError
from udm.models.calibration import EPS, calibrate, logit

RANKINGS = ("probability", "calibrated", "lift", "log_odds")
MODEL = ["language", "features", "method", "latent_dim"]


def ranking_score(raw, calibrated, base_rate, rank_by: str) -> np.ndarray:
    """The score a ranking orders words by (higher first)."""
    calibrated = np.asarray(calibrated, dtype=np.float64)
    base = np.clip(np.asarray(base_rate, dtype=np.float64), EPS, 1 - EPS)
    if rank_by == "probability":
        return np.asarray(raw, dtype=np.float64)
    if rank_by == "calibrated":
        return calibrated
    if rank_by == "lift":
        return calibrated / base
    if rank_by == "log_odds":
        return logit(calibrated) - logit(base)
    raise ValueError(f"unknown ranking {rank_by!r} (known: {', '.join(RANKINGS)})")


def with_calibration(
    probabilities: pd.DataFrame, calibration: pd.DataFrame, source: str = "calibration"
) -> pd.DataFrame:
    """`probabilities` (word_probabilities rows) with ``calibrated`` and
    ``base_rate`` of every row's (language, method, latent_dim, concept) map;
    a row without a map is an error naming the first."""
    keys = ["language", "method", "latent_dim", "concept"]
    maps = calibration.drop_duplicates(keys)
    have = probabilities[keys].merge(maps[keys].assign(_found=True), on=keys, how="left")["_found"]
    if have.isna().any():
        row = probabilities.loc[have.isna().to_numpy()].iloc[0]
        raise InputError(
            source,
            f"no calibration map for concept {row['concept']!r} ({row['language']}, {row['method']}): "
            "the calibration is not of these final models",
        )
    out = probabilities.copy()
    out["calibrated"] = calibrate(out, maps).astype("float32")
    base = out[keys].merge(maps[[*keys, "base_rate"]], on=keys, how="left")["base_rate"]
    out["base_rate"] = base.to_numpy(dtype=np.float32)
    return out


def rank_words(
    probabilities: pd.DataFrame,
    rank_by: str,
    *,
    common_base_rate: float,
    leave_out: Iterable[str] = (),
    leave_out_common: bool = False,
) -> pd.DataFrame:
    """`probabilities` (with calibrated and base_rate) with ``score``,
    ``rank_by``, ``common`` and ``left_out``, and ``rank`` / ``image_rank``
    recomputed by the score (see the module text)."""
    out = probabilities.copy()
    out["score"] = ranking_score(out["probability"], out["calibrated"], out["base_rate"], rank_by)
    out["rank_by"] = rank_by
    out["common"] = out["base_rate"].to_numpy(dtype=np.float64) >= common_base_rate
    out["left_out"] = out["concept"].isin(set(leave_out)).to_numpy() | (out["common"].to_numpy() & leave_out_common)
    raw = out["probability"].to_numpy(dtype=np.float64)
    by_image = np.lexsort(
        (
            out["concept"].to_numpy(),
            -raw,
            -out["score"].to_numpy(),
            out["left_out"].to_numpy(),
            *_model_codes(out, "image_id"),
        )
    )
    out["rank"] = _ranks(out, by_image, [*MODEL, "image_id"])
    by_concept = np.lexsort((out["image_id"].to_numpy(), -raw, -out["score"].to_numpy(), *_model_codes(out, "concept")))
    out["image_rank"] = _ranks(out, by_concept, [*MODEL, "concept"])
    return order_table(out, "word_probabilities")


def _model_codes(df: pd.DataFrame, last: str) -> list[np.ndarray]:
    """Integer codes of (model keys..., last) for np.lexsort, last key first."""
    codes = [pd.factorize(df[c], sort=True, use_na_sentinel=False)[0] for c in [*MODEL, last]]
    return codes[::-1]


def _ranks(df: pd.DataFrame, order: np.ndarray, group: list[str]) -> np.ndarray:
    """1, 2, ... within each group, in the order `order` visits the rows."""
    ordered = df.iloc[order]
    ranks = ordered.groupby(group, sort=False, dropna=False).cumcount().to_numpy() + 1
    out = np.empty(len(df), dtype=np.int32)
    out[order] = ranks
    return out


def category_tops(ranked: pd.DataFrame, categories: Iterable[str]) -> pd.DataFrame:
    """Per model and image: its best-scored word of each category (not left
    out), as columns ``top_<category>``; only categories some word has."""
    keys = [*MODEL, "image_id"]
    kept = ranked[~ranked["left_out"] & ranked["category"].isin(list(categories))]
    out = ranked[keys].drop_duplicates().reset_index(drop=True)
    for category in categories:
        rows = kept[kept["category"] == category]
        if rows.empty:
            continue
        best = rows.sort_values("rank", kind="mergesort").drop_duplicates(keys)[[*keys, "concept"]]
        out = out.merge(best.rename(columns={"concept": f"top_{category}"}), on=keys, how="left")
    return out
