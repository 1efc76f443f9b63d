"""What a label set lets word classifiers tell of new objects: one reference
classifier, three label sets, judged by what people said.

`predict` learns one binary classifier per word, from labels made of what
people said of the training objects. Whether a category's best word
(``top_colour`` / ``top_shape`` / ``top_object``) comes out right depends on
the features, on the classifiers and on those labels. This module holds the
first two fixed and changes the labels: per word of a category, a logistic
regression (C=1, standardized features, not tuned) on the training images,
applied to the new images, the best word being the one of highest
probability. The label sets:

- ``below share excluded``: the final models' positives (``models/final/labels``);
  an object some but too few of whose descriptions use the word is left out of
  the word's fit (``models.labels.below_share: excluded``);
- ``below share as negative``: the same positives, every other object a
  negative (``below_share: negative``);
- ``true word``: the object's ground truth (its drawn colour, its shape, its
  class): clean labels, without what people said.

Each is scored by `udm.evaluation.predict_quality` (the word the new object's
own descriptions use most). No new image, description or label enters a fit.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from udm.evaluation.predict_quality import image_scores
from udm.evaluation.ranking import standardized_features

LABEL_SETS = ("below share excluded", "below share as negative", "true word")


def label_sets(final_labels: pd.DataFrame, train_truth: pd.DataFrame, category: str) -> dict[str, pd.DataFrame]:
    """The three label sets (instance_id, concept, label: 1, 0 or -1) of
    `final_labels`' words (label, n_mentions: under either ``below_share``);
    `train_truth`: instance_id -> the category's true word."""
    rule = final_labels[["instance_id", "concept", "label", "n_mentions"]].astype({"instance_id": str})
    said_too_rarely = (rule["label"] != 1) & (rule["n_mentions"] > 0)
    true_word = rule[["instance_id", "concept"]].merge(train_truth[["instance_id", category]], on="instance_id")
    true_word["label"] = (true_word["concept"] == true_word[category]).astype("int8")
    columns = ["instance_id", "concept", "label"]
    return {
        "below share excluded": rule.assign(label=rule["label"].where(~said_too_rarely, -1))[columns],
        "below share as negative": rule.assign(label=rule["label"].where(~said_too_rarely, 0))[columns],
        "true word": true_word[columns],
    }


def word_probabilities(train: pd.DataFrame, labels: pd.DataFrame, new: pd.DataFrame) -> pd.DataFrame:
    """Per new image and word of `labels`: the reference classifier's
    probability (image_id, instance_id, concept, score). `train` / `new`:
    feature tables (image_id, instance_id, feature columns)."""
    from sklearn.linear_model import LogisticRegression

    x_train, x_new = standardized_features(train, new)
    instance = train["instance_id"].astype(str)
    rows = []
    for word, word_labels in labels.groupby("concept", sort=True):
        y = instance.map(word_labels.set_index("instance_id")["label"]).to_numpy(dtype=np.float64)
        fit = ~np.isnan(y) & (y >= 0)  # an excluded or unlabelled object is left out
        if len(np.unique(y[fit])) < 2:  # one class only: nothing to learn
            continue
        model = LogisticRegression(C=1.0, max_iter=5000).fit(x_train[fit], y[fit].astype(int))
        rows.append(new[["image_id", "instance_id"]].assign(concept=word, score=model.predict_proba(x_new)[:, 1]))
    if not rows:
        return pd.DataFrame(columns=["image_id", "instance_id", "concept", "score"])
    return pd.concat(rows, ignore_index=True)


def top_word_accuracy(
    train: pd.DataFrame,
    final_labels: pd.DataFrame,
    train_truth: pd.DataFrame,
    new: pd.DataFrame,
    mentions: pd.DataFrame,
    categories: pd.DataFrame,
) -> pd.DataFrame:
    """Per category and label set: the share of new images whose best word is
    the one its descriptions use most (``top_<category>`` of
    `udm.evaluation.predict_quality`).

    `final_labels`: the final models' label rows of one language; `train_truth`:
    instance_id -> colour, shape, object of the training objects; `mentions`:
    the new objects' mention counts; `categories`: concept, category of the
    final models' words."""
    out = {}
    for category in ("colour", "shape", "object"):
        words = set(categories.loc[categories["category"] == category, "concept"])
        if not words or category not in train_truth.columns:
            continue
        own = final_labels[final_labels["concept"].isin(words)]
        for name, labels in label_sets(own, train_truth, category).items():
            ranked = word_probabilities(train, labels, new)
            if ranked.empty:  # no word of the category had both classes to learn from
                continue
            scores = image_scores(ranked, mentions, categories)
            out[(name, category)] = float(scores[f"top_{category}"].mean())
    if not out:
        return pd.DataFrame(index=pd.Index([], name="labels"))
    table = pd.Series(out).unstack()
    return table.reindex([n for n in LABEL_SETS if n in table.index])
