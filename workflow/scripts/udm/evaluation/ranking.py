"""How well the words ranked for new objects name them: the share of images
whose true word (ground truth: colour, object) is among their k most probable
words, against the frequency-only ranking that gives every image the words
with the most positive training instances."""

from __future__ import annotations

import numpy as np
import pandas as pd

CATEGORIES = ("colour", "object")


def top_k_rates(probabilities: pd.DataFrame, summary: pd.DataFrame, truth: pd.DataFrame, k: int = 5) -> dict:
    """Per method and category: how often the image's true word is among its
    k most probable words (``<method>_<category>``) and among its k most
    probable words of that category (``..._within``); the same for the
    frequency-only ranking (``frequency_...``); and how many images count
    (``n_images_<category>``: those whose true word has a classifier).

    `probabilities`: the ``word_probabilities`` rows of one language and
    feature set; `summary`: the final models' ``classifier_summary`` of that
    language; `truth`: instance_id -> colour, object (one language)."""
    by_frequency = summary.sort_values(["n_pos_instances", "concept"], ascending=[False, True], kind="mergesort")
    rates: dict[str, float] = {}
    for method, rows in probabilities.groupby("method"):
        rows = rows.merge(truth, on="instance_id")
        for category in CATEGORIES:
            known = rows[rows[category].isin(set(rows["concept"]))]
            true = known[known["concept"] == known[category]]
            own = known[known["category"] == category].copy()
            own["within"] = own.groupby("image_id")["probability"].rank(ascending=False, method="first")
            own = own[own["concept"] == own[category]]
            order = by_frequency["concept"].tolist()
            order_within = by_frequency.loc[by_frequency["category"] == category, "concept"].tolist()
            rates[f"{method}_{category}"] = float((true["rank"] <= k).mean())
            rates[f"{method}_{category}_within"] = float((own["within"] <= k).mean())
            rates[f"frequency_{category}"] = float(np.mean([order.index(w) < k for w in true[category]]))
            rates[f"frequency_{category}_within"] = float(np.mean([order_within.index(w) < k for w in own[category]]))
            rates[f"n_images_{category}"] = int(true["image_id"].nunique())
    return rates
