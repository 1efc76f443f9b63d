"""Per-fold concept labels from token mentions.

For one cross-validation fold:

- the fold's *concepts* and *training labels* come from training-fold descriptions
  only (optionally the kept subset of a low-resource fraction);
- an instance is positive (1) for a token when at least `min_mentions` of its
  descriptions use it, a negative candidate (0) when none does, and neither (-1)
  in between;
- a token is a concept when at least `min_positive_instances` training instances
  are positive and at least one training instance is a negative candidate;
- a training instance with no kept description gets no row: no evidence is not a
  negative;
- test-fold instances are labelled for the fold's concepts by the same rule from
  all their own descriptions.  They never influence which concepts exist.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from udm.core.errors import InputError
from udm.text.tokenize import description_token_pairs

LABEL_COLUMNS = ["fold", "concept", "instance_id", "split", "label", "n_mentions"]


def _label_rows(instance_ids: pd.Series, pairs: pd.DataFrame, concepts: np.ndarray, min_mentions: int) -> pd.DataFrame:
    """Rows (concept, instance_id, label, n_mentions) for every described instance
    (`instance_ids` of tokens rows, `pairs` their description_token_pairs) and
    every concept."""
    instances = np.sort(instance_ids.unique())
    pairs = pairs[pairs["token"].isin(concepts)]
    counts = pairs.groupby(["instance_id", "token"]).size()
    grid = pd.MultiIndex.from_product([concepts, instances], names=["token", "instance_id"])
    counts = counts.reorder_levels(["token", "instance_id"]).reindex(grid, fill_value=0)
    n = counts.to_numpy().astype("int32")
    label = np.where(n >= min_mentions, 1, np.where(n == 0, 0, -1)).astype("int8")
    return pd.DataFrame(
        {
            "concept": grid.get_level_values("token").astype(str),
            "instance_id": grid.get_level_values("instance_id").astype(str),
            "label": label,
            "n_mentions": n,
        }
    )


def fold_concepts(train: pd.DataFrame, *, min_mentions: int, min_positive_instances: int) -> np.ndarray:
    """Sorted concepts of a fold from its (kept) training tokens rows."""
    return _concepts(
        description_token_pairs(train),
        train["instance_id"].nunique(),
        min_mentions=min_mentions,
        min_positive_instances=min_positive_instances,
    )


def _concepts(pairs: pd.DataFrame, n_instances: int, *, min_mentions: int, min_positive_instances: int) -> np.ndarray:
    counts = pairs.groupby(["token", "instance_id"]).size()
    n_pos = (counts >= min_mentions).groupby(level="token").sum()
    n_users = counts.groupby(level="token").size()  # instances using it at least once
    ok = (n_pos >= min_positive_instances) & (n_users < n_instances)
    return np.sort(ok[ok].index.to_numpy().astype(str))


def closest_words(train: pd.DataFrame, *, min_mentions: int, n: int = 5) -> list[tuple[str, int]]:
    """The words with the most positive training instances (at least
    `min_mentions` of an instance's descriptions use the word), most first:
    what a user sees when no word reaches `min_positive_instances`."""
    pairs = description_token_pairs(train)
    if pairs.empty:
        return []
    counts = pairs.groupby(["token", "instance_id"]).size()
    n_pos = (counts >= min_mentions).groupby(level="token").sum()
    ranked = sorted(((str(t), int(k)) for t, k in n_pos.items()), key=lambda tk: (-tk[1], tk[0]))
    return ranked[:n]


def no_concept_message(
    language: str,
    fraction_text: str,
    train_by_fold: Mapping[int, pd.DataFrame],
    *,
    min_mentions: int,
    min_positive_instances: int,
) -> str:
    """Why no word became a concept in any fold: the thresholds and the counts."""
    best_fold, best = None, []
    for fold, train in sorted(train_by_fold.items()):
        words = closest_words(train, min_mentions=min_mentions)
        if best_fold is None or (words and (not best or words[0][1] > best[0][1])):
            best_fold, best = fold, words
    train = train_by_fold[best_fold] if best_fold is not None else pd.DataFrame(columns=["instance_id"])
    reach = ", ".join(f"'{t}' {k}" for t, k in best) if best else "no word at all"
    return (
        f"{language} at {fraction_text} training data: no word is a concept in any fold. A concept needs at least "
        f"labels.min_positive_instances = {min_positive_instances} training instances that each have at least "
        f"labels.min_mentions = {min_mentions} descriptions using the word (and one training instance that never "
        f"uses it). The words with the most such instances (fold {best_fold}: {train['instance_id'].nunique()} "
        f"training instances, {len(train)} descriptions): {reach}. Lower the thresholds, use a larger training "
        "fraction, or give more descriptions per instance"
    )


def testable_concepts(labels: pd.DataFrame) -> pd.DataFrame:
    """(fold, concept) pairs the evaluation can score: the fold's test
    instances hold a positive and a negative of the concept."""
    test = labels[labels["split"] == "test"]
    counts = test.groupby(["fold", "concept"])["label"].agg(["min", "max"]).reset_index()
    return counts.loc[(counts["min"] == 0) & (counts["max"] == 1), ["fold", "concept"]].reset_index(drop=True)


def no_testable_concept_message(
    language: str, fraction_text: str, labels: pd.DataFrame, folds: pd.DataFrame, *, min_positive_instances: int
) -> str:
    """Why no concept can be scored: the instances, the folds and the threshold."""
    per_fold = folds.groupby("fold")["instance_id"].nunique()
    n_concepts = labels["concept"].nunique()
    return (
        f"{language} at {fraction_text} training data: {n_concepts} concept(s), but none can be tested in any "
        "fold: a concept is scored in a fold whose test instances hold one that uses the word and one that does "
        f"not. {folds['instance_id'].nunique()} instances in {len(per_fold)} folds (cv.n_folds) leave "
        f"{per_fold.min()}-{per_fold.max()} test instances per fold, and a word needs "
        f"labels.min_positive_instances = {min_positive_instances} training instances: the words frequent enough "
        "to be concepts are used by every test instance or by none. Give more instances per class, or change "
        "cv.n_folds or labels.min_positive_instances"
    )


def _check_params(min_mentions: int, min_positive_instances: int) -> None:
    if min_mentions < 1:
        raise InputError(None, f"labels.min_mentions must be at least 1, got {min_mentions}")
    if min_positive_instances < 1:
        raise InputError(None, f"labels.min_positive_instances must be at least 1, got {min_positive_instances}")


def build_fold_labels(
    tokens: pd.DataFrame,
    folds: pd.DataFrame,
    fold: int,
    train_description_ids=None,
    *,
    min_mentions: int = 1,
    min_positive_instances: int = 3,
) -> pd.DataFrame:
    """The "labels" artifact rows of one fold.

    `tokens` is one language's "tokens" artifact; `train_description_ids` the kept
    training description ids (None = every training-fold description).
    """
    _check_params(min_mentions, min_positive_instances)
    fold_of = folds.set_index("instance_id")["fold"]
    unknown = ~tokens["instance_id"].isin(fold_of.index)
    if unknown.any():
        row = tokens[unknown].iloc[0]
        raise InputError(None, f"instance {row['instance_id']!r} has no fold", row["description_id"])
    is_test = tokens["instance_id"].map(fold_of).to_numpy() == fold
    train = tokens[~is_test]
    test = tokens[is_test]
    if train_description_ids is not None:
        kept = pd.Index(np.asarray(train_description_ids, dtype=object).astype(str))
        stray = kept.difference(pd.Index(train["description_id"].astype(str)))
        if len(stray):
            raise InputError(
                None,
                f"fold {fold}: kept training description {stray[0]!r} is not a "
                "training-fold description of this language",
            )
        train = train[train["description_id"].isin(kept)]
    rows_of = {"train": train, "test": test}
    pairs_of = {split: description_token_pairs(rows) for split, rows in rows_of.items()}  # once per split
    concepts = _concepts(
        pairs_of["train"],
        train["instance_id"].nunique(),
        min_mentions=min_mentions,
        min_positive_instances=min_positive_instances,
    )
    parts = []
    for split, rows in rows_of.items():
        part = _label_rows(rows["instance_id"], pairs_of[split], concepts, min_mentions)
        part.insert(2, "split", split)
        parts.append(part)
    out = pd.concat(parts, ignore_index=True)
    out.insert(0, "fold", np.int16(fold))
    out["fold"] = out["fold"].astype("int16")
    out = out[LABEL_COLUMNS].sort_values(["fold", "concept", "instance_id"], kind="mergesort")
    return out.reset_index(drop=True)


def build_labels(
    tokens: pd.DataFrame,
    folds: pd.DataFrame,
    train_description_ids_by_fold: Mapping[int, object],
    *,
    min_mentions: int = 1,
    min_positive_instances: int = 3,
) -> pd.DataFrame:
    """ "labels" rows of every fold named in `train_description_ids_by_fold`."""
    parts = [
        build_fold_labels(
            tokens,
            folds,
            int(f),
            ids,
            min_mentions=min_mentions,
            min_positive_instances=min_positive_instances,
        )
        for f, ids in sorted(train_description_ids_by_fold.items())
    ]
    if not parts:
        return empty_labels()
    return pd.concat(parts, ignore_index=True)


def empty_labels() -> pd.DataFrame:
    return pd.DataFrame(
        {
            "fold": pd.Series([], dtype="int16"),
            "concept": pd.Series([], dtype=str),
            "instance_id": pd.Series([], dtype=str),
            "split": pd.Series([], dtype=str),
            "label": pd.Series([], dtype="int8"),
            "n_mentions": pd.Series([], dtype="int32"),
        }
    )


def test_labels(labels: pd.DataFrame) -> pd.DataFrame:
    """The test side of a labels artifact, once: test labels come from the test
    instances' own descriptions, so they are the same at every training fraction."""
    test = labels[labels["split"] == "test"].drop(columns="fraction")
    return test.drop_duplicates(["fold", "concept", "instance_id"]).reset_index(drop=True)
