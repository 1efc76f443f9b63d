"""How well `predict` names new objects, judged by what people said of them.

A new object comes with its own simulated descriptions, never used for
training or calibration. A word *fits* it when its descriptions use it, with
the weight of how many do (``n_descriptions`` of
`udm.text.tokenize.mention_counts`). Per image of a ranking:

- ``precision_at_5``: the share of its 5 top words that fit (used by at least
  one of its object's descriptions);
- ``ndcg_at_10``: nDCG@10 with the description counts as gains, against the
  ideal order of the same vocabulary;
- ``top_<category>``: whether the ranking's best word of the category (what
  ``top_colour`` / ``top_shape`` / ``top_object`` answer) is a word of that
  category its descriptions use most (a tie counts for each tied word).

Two references rank the same vocabulary: ``frequency`` (by the number of
positive training objects, the same words for every image) and
``class oracle`` (by the share of the descriptions of the training objects of
the new object's class that use the word: what a perfect classifier of the
class could know, short of the object's own descriptions).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

CATEGORIES = ("colour", "shape", "object")
METRICS = ("precision_at_5", "ndcg_at_10", *(f"top_{c}" for c in CATEGORIES))


def image_scores(
    ranked: pd.DataFrame, mentions: pd.DataFrame, categories: pd.DataFrame, *, k_precision: int = 5, k_ndcg: int = 10
) -> pd.DataFrame:
    """Per image: the module's metrics of one ranking.

    `ranked`: image_id, instance_id, concept, score (higher first; ties go to
    the concept's name); `mentions`: instance_id, token, n_descriptions of the
    new objects; `categories`: concept, category of the vocabulary."""
    vocab = ranked["concept"].drop_duplicates()
    said = mentions[mentions["token"].isin(set(vocab))].rename(columns={"token": "concept"})
    said = said[["instance_id", "concept", "n_descriptions"]]
    rows = ranked[["image_id", "instance_id", "concept", "score"]].merge(
        said, on=["instance_id", "concept"], how="left"
    )
    rows["n_descriptions"] = rows["n_descriptions"].fillna(0).to_numpy(np.float64)
    rows = rows.sort_values(["image_id", "score", "concept"], ascending=[True, False, True], kind="mergesort")
    rows["position"] = rows.groupby("image_id").cumcount()
    out = pd.DataFrame(index=pd.Index(sorted(rows["image_id"].unique()), name="image_id"))
    top = rows[rows["position"] < k_precision]
    out["precision_at_5"] = (top["n_descriptions"] > 0).groupby(top["image_id"]).mean()
    out["ndcg_at_10"] = _ndcg(rows, k_ndcg)
    cat = rows.merge(categories[["concept", "category"]].drop_duplicates("concept"), on="concept")
    for category in CATEGORIES:
        c = cat[cat["category"] == category]
        if c.empty:
            out[f"top_{category}"] = np.nan
            continue
        best = c.sort_values("position", kind="mergesort").drop_duplicates("image_id").set_index("image_id")
        most = c.groupby("image_id")["n_descriptions"].max()
        # a category none of the object's descriptions uses has no right answer: left out
        right = (best["n_descriptions"] == most.reindex(best.index)) & (most.reindex(best.index) > 0)
        out[f"top_{category}"] = right.astype(float).where(most.reindex(best.index) > 0)
    return out.reset_index()


def _ndcg(rows: pd.DataFrame, k: int) -> pd.Series:
    discount = 1.0 / np.log2(np.arange(2, k + 2))
    gains = rows[rows["position"] < k]
    dcg = (gains["n_descriptions"].to_numpy() * discount[gains["position"].to_numpy()]).copy()
    dcg = pd.Series(dcg, index=gains.index).groupby(gains["image_id"]).sum()
    ideal = rows.sort_values(["image_id", "n_descriptions"], ascending=[True, False], kind="mergesort")
    ideal = ideal.assign(position=ideal.groupby("image_id").cumcount())
    ideal = ideal[ideal["position"] < k]
    idcg = pd.Series(ideal["n_descriptions"].to_numpy() * discount[ideal["position"].to_numpy()], index=ideal.index)
    idcg = idcg.groupby(ideal["image_id"]).sum()
    return (dcg / idcg.replace(0, np.nan)).fillna(0.0)


def summarise(scores: pd.DataFrame) -> dict:
    """The mean of each metric over the images (a category without an answer left out)."""
    return {m: float(scores[m].mean()) for m in METRICS} | {"n_images": int(len(scores))}


def reference_rankings(
    images: pd.DataFrame,
    summary: pd.DataFrame,
    train_mentions: pd.DataFrame,
    train_classes: pd.DataFrame,
    train_counts: pd.Series,
    new_classes: pd.DataFrame,
) -> dict[str, pd.DataFrame]:
    """The references' rankings (image_id, instance_id, concept, score) of the
    vocabulary of `summary` (concept, n_pos_instances).

    `images`: image_id, instance_id of the new views; `train_mentions`: the
    training objects' mention counts; `train_classes` / `new_classes`:
    instance_id, class; `train_counts`: per training instance its number of
    descriptions."""
    vocab = summary[["concept", "n_pos_instances"]].drop_duplicates("concept")
    grid = images[["image_id", "instance_id"]].drop_duplicates().merge(vocab, how="cross")
    frequency = grid.assign(score=grid["n_pos_instances"].astype(float))
    m = train_mentions[train_mentions["token"].isin(set(vocab["concept"]))]
    share = m.assign(share=m["n_descriptions"] / m["instance_id"].map(train_counts).to_numpy(float))
    share = share.merge(train_classes, on="instance_id")
    n_class = train_classes.groupby("class")["instance_id"].nunique()
    by_class = share.groupby(["class", "token"])["share"].sum().rename("total").reset_index()
    by_class["score"] = by_class["total"] / by_class["class"].map(n_class).to_numpy(float)
    oracle = grid.merge(new_classes, on="instance_id").merge(
        by_class.rename(columns={"token": "concept"})[["class", "concept", "score"]],
        on=["class", "concept"],
        how="left",
    )
    # ties (words no training object of the class used) go to the frequency order
    oracle["score"] = oracle["score"].fillna(0.0) + 1e-6 * oracle["n_pos_instances"] / max(1, len(train_classes))
    cols = ["image_id", "instance_id", "concept", "score"]
    return {"frequency": frequency[cols], "class oracle": oracle[cols]}
