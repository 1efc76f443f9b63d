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


# the ground truth's word columns the ranking measurement reads
TRUE_WORDS = ("colour", "shape", "object")


def ranking_quality(
    probabilities: pd.DataFrame,
    summary: pd.DataFrame,
    truth: pd.DataFrame,
    rank_by: str,
    *,
    k: int = 5,
    retrieval_k: int = 10,
    leave_out: set[str] | None = None,
) -> list[dict]:
    """How well one ranking (`udm.models.deploy.word_ranking`) names new objects, per
    method and true-word category (colour, shape, object), on new objects only:
    top-k rate of the true word among all words (``top_k``) and within its
    category (``top_k_within``), its mean rank among all words and within its
    category, the share of images whose category's best word is the true one
    (``top_1_within``), the frequency-only ranking's top-k rates, and the
    retrieval precision: for every true word, the share of its `retrieval_k`
    best-ranked new images whose object it names, averaged over the words
    (``retrieval_ceiling``: the best any ranking could get, as a word may be
    true of fewer new images).

    `probabilities`: predict's word_probabilities rows of one language and
    feature set, with calibrated and base_rate; `summary`: the final models'
    classifier_summary of that language; `truth`: instance_id -> colour,
    shape, object. `leave_out`: words left out of the word ranking (not of
    retrieval)."""
    from udm.models.deploy.word_ranking import ranking_score

    leave_out = leave_out or set()
    by_frequency = summary.sort_values(["n_pos_instances", "concept"], ascending=[False, True], kind="mergesort")
    order = [w for w in by_frequency["concept"] if w not in leave_out]
    out = []
    for method, rows in probabilities.groupby("method"):
        rows = rows.assign(score=ranking_score(rows["probability"], rows["calibrated"], rows["base_rate"], rank_by))
        rows = rows.merge(truth, on="instance_id")
        kept = rows[~rows["concept"].isin(leave_out)].copy()
        # rank by score, ties by the raw probability then the name (as word_ranking)
        kept = kept.sort_values(["image_id", "score", "probability", "concept"], ascending=[True, False, False, True])
        kept["r_all"] = kept.groupby("image_id").cumcount() + 1
        for category in TRUE_WORDS:
            if category not in rows.columns:
                continue
            known = kept[kept[category].isin(set(kept["concept"]))]
            true = known[known["concept"] == known[category]]
            own = known[known["category"] == category].copy()
            own["r_within"] = own.groupby("image_id").cumcount() + 1
            own = own[own["concept"] == own[category]]
            order_within = [
                w for w in order if w in set(by_frequency.loc[by_frequency["category"] == category, "concept"])
            ]
            # retrieval: each true word's best images by this score (ties: raw probability, image id)
            words = sorted(set(rows[category]) & set(rows["concept"]))
            precisions, ceilings = [], []
            for w in words:
                cand = rows[rows["concept"] == w].sort_values(
                    ["score", "probability", "image_id"], ascending=[False, False, True]
                )
                precisions.append(float((cand[category].head(retrieval_k) == w).mean()))
                # a word true of fewer new images than retrieval_k cannot reach 1
                ceilings.append(min(retrieval_k, int((cand[category] == w).sum())) / min(retrieval_k, len(cand)))
            out.append(
                {
                    "method": method,
                    "rank_by": rank_by,
                    "category": category,
                    "n_images": int(true["image_id"].nunique()),
                    "top_k": float((true["r_all"] <= k).mean()) if len(true) else float("nan"),
                    "top_k_within": float((own["r_within"] <= k).mean()) if len(own) else float("nan"),
                    # what the top_<category> columns answer: the category's best word is the true one
                    "top_1_within": float((own["r_within"] == 1).mean()) if len(own) else float("nan"),
                    "mean_rank": float(true["r_all"].mean()) if len(true) else float("nan"),
                    "mean_rank_within": float(own["r_within"].mean()) if len(own) else float("nan"),
                    "frequency_top_k": float(np.mean([order.index(w) < k for w in true[category]]))
                    if len(true)
                    else float("nan"),
                    "frequency_top_k_within": float(np.mean([order_within.index(w) < k for w in own[category]]))
                    if len(own)
                    else float("nan"),
                    "n_words": len(words),
                    "retrieval_precision": float(np.mean(precisions)) if precisions else float("nan"),
                    "retrieval_ceiling": float(np.mean(ceilings)) if ceilings else float("nan"),
                }
            )
    return out


def described_precision(
    probabilities: pd.DataFrame,
    summary: pd.DataFrame,
    mentions: pd.DataFrame,
    rank_by: str,
    *,
    min_mentions: int,
    k: int = 5,
    leave_out: set[str] | None = None,
) -> list[dict]:
    """How many of a new image's k top words its object's own descriptions use.

    The ground truth's colour is the colour the object was drawn with, but
    people describe objects by what they know of them too ("a yellow banana"
    for a green one); the words a new object's own simulated descriptions use
    at least `min_mentions` times (the label rule) are the words people did
    say of it. Per method: the mean share of the k top words so described
    (``precision``), the share of images whose k top words include a described
    colour word (``colour_hit``), and the frequency-only ranking's precision.

    `mentions`: instance_id, token, n_descriptions (the new objects' mention
    counts, `udm.text.tokenize.mention_counts`)."""
    from udm.models.deploy.word_ranking import ranking_score

    leave_out = leave_out or set()
    said = mentions.loc[mentions["n_descriptions"] >= min_mentions, ["instance_id", "token"]]
    said = said.rename(columns={"token": "concept"}).assign(described=True)
    by_frequency = summary.sort_values(["n_pos_instances", "concept"], ascending=[False, True], kind="mergesort")
    frequent = [w for w in by_frequency["concept"] if w not in leave_out][:k]
    out = []
    for method, rows in probabilities.groupby("method"):
        rows = rows[~rows["concept"].isin(leave_out)]
        rows = rows.assign(score=ranking_score(rows["probability"], rows["calibrated"], rows["base_rate"], rank_by))
        rows = rows.sort_values(["image_id", "score", "probability", "concept"], ascending=[True, False, False, True])
        top = rows.groupby("image_id").head(k).merge(said, on=["instance_id", "concept"], how="left")
        top["described"] = top["described"].fillna(False).astype(bool)
        per_image = top.groupby("image_id")
        colour = top["described"] & (top["category"] == "colour")
        images = rows[["image_id", "instance_id"]].drop_duplicates()
        freq = images.merge(said[said["concept"].isin(frequent)], on="instance_id", how="left")
        out.append(
            {
                "method": method,
                "rank_by": rank_by,
                "precision": float(per_image["described"].mean().mean()),
                "colour_hit": float(colour.groupby(top["image_id"]).any().mean()),
                "frequency_precision": float(freq.groupby("image_id")["described"].sum().mean() / k),
            }
        )
    return out


def standardized_features(train: pd.DataFrame, new: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """The feature columns of `train` and `new` (feature tables: image_id,
    instance_id, features) standardized with the training images' statistics
    only, for the references' classifiers."""
    from sklearn.preprocessing import StandardScaler

    columns = [c for c in train.columns if c not in ("image_id", "instance_id")]
    scaler = StandardScaler().fit(train[columns].to_numpy(dtype=np.float64))
    return scaler.transform(train[columns].to_numpy(dtype=np.float64)), scaler.transform(
        new[columns].to_numpy(dtype=np.float64)
    )


def clean_label_accuracy(
    train: pd.DataFrame, train_truth: pd.DataFrame, new: pd.DataFrame, new_truth: pd.DataFrame, *, k: int = 2
) -> list[dict]:
    """What the features could tell of each true-word category with clean labels.

    The word classifiers learn from what people said, and people say more than
    one colour of an object; this is the reference without that noise: per
    category (colour, shape, object), a multinomial logistic regression (C=1,
    not tuned) on the training images' standardized features with their
    object's true word as the class, applied to the new images. Returns the
    share of new images whose true word is its first choice (``top_1``) and
    among its first `k` (``top_k``). No new image or label enters the fit.

    `train` / `new`: feature tables (image_id, instance_id, feature columns);
    `*_truth`: instance_id -> colour, shape, object (one language)."""
    from sklearn.linear_model import LogisticRegression

    x_train, x_new = standardized_features(train, new)
    truth_train = train[["instance_id"]].merge(train_truth, on="instance_id", how="left")
    truth_new = new[["instance_id"]].merge(new_truth, on="instance_id", how="left")
    out = []
    for category in TRUE_WORDS:
        # a category the truth lacks, or with one word only, has nothing to tell
        if category not in truth_train.columns or truth_train[category].nunique() < 2:
            continue
        model = LogisticRegression(C=1.0, max_iter=5000).fit(x_train, truth_train[category].to_numpy())
        order = np.argsort(-model.predict_proba(x_new), axis=1, kind="stable")
        ranked = model.classes_[order]
        true = truth_new[category].to_numpy()
        out.append(
            {
                "category": category,
                "n_classes": len(model.classes_),
                "top_1": float((ranked[:, 0] == true).mean()),
                "top_k": float((ranked[:, :k] == true[:, None]).any(axis=1).mean()),
            }
        )
    return out
