"""Training-side negatives per concept, and the per-(language, fraction) driver.

Strategies:

- ``all``: every non-positive training instance (label 0 *and* label -1) is a
  candidate and selected; similarity is NaN.
- ``pvdm``: candidates are the training instances that never use the token
  (label 0).  Each is scored by the mean cosine similarity of its PV-DM vector to
  the vectors of the concept's positive training instances; the
  ``max(1, floor(keep_fraction * n_candidates + 0.5))`` least similar (round half
  up, at least one; ties broken by instance_id) are selected.  All candidates stay
  in the table with their similarity and the selected flag.

Test-fold negatives for evaluation are the test instances with label 0 in the
labels table; this module only covers the training side.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from functools import partial

import numpy as np
import pandas as pd

from udm.core.errors import InputError
from udm.core.seeds import derive_seed
from udm.core.vocab import TrainingFraction
from udm.core.workers import UnitMap, in_process
from udm.data.subsets import training_descriptions
from udm.text.labels import (
    build_fold_labels,
    no_concept_message,
    no_testable_concept_message,
    testable_concepts,
)
from udm.text.pvdm import train_paragraph_vectors

STRATEGIES = ("all", "pvdm")
NEGATIVE_COLUMNS = ["fold", "strategy", "concept", "instance_id", "similarity", "selected"]


def n_selected(n_candidates: int, keep_fraction: float) -> int:
    """How many pvdm candidates are kept: round half up, at least one, at most all."""
    if n_candidates == 0:
        return 0
    return min(n_candidates, max(1, math.floor(keep_fraction * n_candidates + 0.5)))


def _unit_rows(vectors: pd.DataFrame) -> tuple[pd.Index, np.ndarray]:
    index = pd.Index(vectors["instance_id"].astype(str))
    mat = np.vstack([np.asarray(v, dtype=np.float64) for v in vectors["vector"]]) if len(vectors) else np.zeros((0, 0))
    norms = np.linalg.norm(mat, axis=1, keepdims=True) if len(mat) else np.zeros((0, 1))
    return index, np.divide(mat, norms, out=np.zeros_like(mat), where=norms > 0)


def select_negatives(
    labels_fold: pd.DataFrame,
    vectors: pd.DataFrame | None,
    *,
    strategy: str,
    keep_fraction: float = 0.5,
) -> pd.DataFrame:
    """ "negatives" rows of one fold and strategy from that fold's labels rows."""
    if strategy not in STRATEGIES:
        raise InputError(None, f"unknown negatives strategy {strategy!r}; allowed: {list(STRATEGIES)}")
    if not 0.0 < keep_fraction <= 1.0:
        raise InputError(None, f"negatives.keep_fraction must be in (0, 1], got {keep_fraction}")
    folds = labels_fold["fold"].unique()
    if len(folds) > 1:
        raise InputError(None, f"select_negatives expects one fold's labels, got folds {sorted(folds)}")
    train = labels_fold[labels_fold["split"] == "train"]
    if strategy == "all":
        out = train[train["label"] != 1][["fold", "concept", "instance_id"]].copy()
        out["similarity"] = np.float32(np.nan)
        out["selected"] = True
    else:
        out = _pvdm_negatives(train, vectors, keep_fraction)
    out.insert(1, "strategy", strategy)
    out["fold"] = out["fold"].astype("int16")
    out["similarity"] = out["similarity"].astype("float32")
    out["selected"] = out["selected"].astype(bool)
    out = out[NEGATIVE_COLUMNS].sort_values(["fold", "strategy", "concept", "instance_id"], kind="mergesort")
    return out.reset_index(drop=True)


def _pvdm_negatives(train: pd.DataFrame, vectors: pd.DataFrame | None, keep_fraction: float) -> pd.DataFrame:
    if vectors is None:
        raise InputError(None, "negatives strategy 'pvdm' needs paragraph vectors")
    index, unit = _unit_rows(vectors)
    needed = train.loc[train["label"] != -1, "instance_id"].astype(str).unique()
    absent = pd.Index(needed).difference(index)
    if len(absent):
        raise InputError(None, f"no paragraph vector for training instance {absent[0]!r}")
    # plain arrays and one pass over the concepts: per-concept pandas selections
    # cost more than the similarities themselves
    instance_ids = train["instance_id"].astype(str).to_numpy()
    rows = index.get_indexer(instance_ids)  # -1 only for label -1 rows, never used
    labels = train["label"].to_numpy()
    fold = train["fold"].iloc[0] if len(train) else 0
    parts = []
    for concept, members in _rows_by_concept(train["concept"]):
        pos = rows[members[labels[members] == 1]]
        candidates = members[labels[members] == 0]
        if len(candidates) == 0:
            continue
        candidates = candidates[np.argsort(instance_ids[candidates], kind="stable")]
        cand_ids, cand = instance_ids[candidates], rows[candidates]
        sims = (unit[cand] @ unit[pos].T).mean(axis=1) if len(pos) else np.zeros(len(cand))
        order = np.lexsort((cand_ids, sims))  # least similar first, ties by id
        selected = np.zeros(len(cand_ids), dtype=bool)
        selected[order[: n_selected(len(cand_ids), keep_fraction)]] = True
        parts.append((concept, cand_ids, sims.astype(np.float32), selected))
    if not parts:
        return pd.DataFrame({c: [] for c in ["fold", "concept", "instance_id", "similarity", "selected"]})
    concepts, ids, sims, selected = zip(*parts)
    return pd.DataFrame(
        {
            "fold": fold,
            "concept": np.repeat(np.array(concepts, dtype=object), [len(i) for i in ids]),
            "instance_id": np.concatenate(ids),
            "similarity": np.concatenate(sims),
            "selected": np.concatenate(selected),
        }
    )


def _rows_by_concept(concepts: pd.Series):
    """(concept, row positions in their original order) for each concept, sorted
    by concept as groupby(sort=True) would give them."""
    codes, uniques = pd.factorize(concepts, sort=True)
    order = np.argsort(codes, kind="stable")
    starts = np.searchsorted(codes[order], np.arange(len(uniques) + 1))
    for k, concept in enumerate(uniques):
        yield concept, order[starts[k] : starts[k + 1]]


def labels_and_negatives(
    tokens: pd.DataFrame,
    folds: pd.DataFrame,
    descriptions: pd.DataFrame,
    fraction: float,
    seed: int,
    *,
    label_params: Mapping[str, object],
    pvdm_params: Mapping[str, object],
    keep_fraction: float,
    strategies: Sequence[str],
    map_units: UnitMap = in_process,
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """(labels, negatives, paragraph_vectors) of every fold for one language's
    tokens at one training fraction.

    `descriptions` are the same language's rows of the "descriptions" artifact
    (needed to draw the fraction's kept training descriptions).  PV-DM is trained
    per fold on the kept training documents only, with seed
    ``derive_seed(seed, "pvdm", language, fold, TrainingFraction.of(fraction).path)``, and
    skipped when "pvdm" is not among `strategies`.  The folds are independent:
    they go through `map_units` (`udm.core.workers.unit_map`: in this process, or
    over worker processes with the same results).
    """
    (tables,) = labels_and_negatives_by_fraction(
        tokens,
        folds,
        descriptions,
        [fraction],
        seed,
        label_params=label_params,
        pvdm_params=pvdm_params,
        keep_fraction=keep_fraction,
        strategies=strategies,
        map_units=map_units,
    )
    return tables


def labels_and_negatives_by_fraction(
    tokens: pd.DataFrame,
    folds: pd.DataFrame,
    descriptions: pd.DataFrame,
    fractions: Sequence[float],
    seed: int,
    *,
    label_params: Mapping[str, object],
    pvdm_params: Mapping[str, object],
    keep_fraction: float,
    strategies: Sequence[str],
    map_units: UnitMap = in_process,
) -> Iterator[tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]]:
    """`labels_and_negatives` at each of `fractions` in turn.  Every (fraction,
    fold) goes to `map_units` at once, so workers never wait for a fraction's
    last fold; the tables and any error come in the order of one fraction at a
    time."""
    unknown = [s for s in strategies if s not in STRATEGIES]
    if unknown:
        raise InputError(None, f"unknown negatives strategy {unknown[0]!r}; allowed: {list(STRATEGIES)}")
    for fraction in fractions:
        if not 0.0 < fraction <= 1.0:
            raise InputError(None, f"training fraction must be in (0, 1], got {fraction}")
    languages = descriptions["language"].unique() if "language" in descriptions else []
    if len(languages) != 1:
        raise InputError(None, f"expected descriptions of exactly one language, got {sorted(map(str, languages))}")
    language = str(languages[0])
    fold_ids = sorted(int(f) for f in folds["fold"].unique())
    one_fold = partial(
        fold_labels_and_negatives,
        tokens=tokens,
        folds=folds,
        descriptions=descriptions,
        seed=seed,
        language=language,
        label_params=label_params,
        pvdm_params=pvdm_params,
        keep_fraction=keep_fraction,
        strategies=list(strategies),
    )
    per_fold = iter(map_units(one_fold, [(fraction, fold) for fraction in fractions for fold in fold_ids]))
    for fraction in fractions:
        parts = [next(per_fold) for _ in fold_ids]
        labels = pd.concat([fold_labels for fold_labels, _, _ in parts], ignore_index=True)
        if labels.empty:  # every table of this slice would be empty: say why instead
            train_by_fold = {
                fold: _kept_train_tokens(tokens, folds, fold, _kept(descriptions, folds, fold, fraction, seed))
                for fold in fold_ids
            }
            raise InputError(
                None, no_concept_message(language, TrainingFraction.of(fraction).column, train_by_fold, **label_params)
            )
        if testable_concepts(labels).empty:  # the evaluation would have nothing to score: stop before training
            raise InputError(
                None,
                no_testable_concept_message(
                    language,
                    TrainingFraction.of(fraction).column,
                    labels,
                    folds,
                    min_positive_instances=label_params["min_positive_instances"],
                ),
            )
        negative_parts = [part for _, fold_negatives, _ in parts for part in fold_negatives]
        vector_parts = [fold_vectors for _, _, fold_vectors in parts if fold_vectors is not None]
        negatives = pd.concat(negative_parts, ignore_index=True) if negative_parts else _empty_negatives()
        vectors = pd.concat(vector_parts, ignore_index=True) if vector_parts else _empty_vectors()
        vectors["fold"] = vectors["fold"].astype("int16")
        yield labels, negatives, vectors


def fold_labels_and_negatives(
    fraction_and_fold: tuple[float, int],
    *,
    tokens: pd.DataFrame,
    folds: pd.DataFrame,
    descriptions: pd.DataFrame,
    seed: int,
    language: str,
    label_params: Mapping[str, object],
    pvdm_params: Mapping[str, object],
    keep_fraction: float,
    strategies: list[str],
) -> tuple[pd.DataFrame, list[pd.DataFrame], pd.DataFrame | None]:
    """One fold of `labels_and_negatives` at one fraction: its labels, its
    negatives of each strategy (in `strategies` order) and its paragraph vectors
    (None without the pvdm strategy)."""
    fraction, fold = fraction_and_fold
    kept = _kept(descriptions, folds, fold, fraction, seed)
    labels = build_fold_labels(tokens, folds, fold, kept, **label_params)
    vectors = None
    if "pvdm" in strategies:
        train_tokens = _kept_train_tokens(tokens, folds, fold, kept)
        vectors = train_paragraph_vectors(
            train_tokens,
            sorted(train_tokens["instance_id"].astype(str).unique()),
            seed=derive_seed(seed, "pvdm", language, fold, TrainingFraction.of(fraction).path),
            **pvdm_params,
        )
        vectors.insert(0, "fold", np.int16(fold))
    negatives = [
        select_negatives(labels, vectors, strategy=strategy, keep_fraction=keep_fraction) for strategy in strategies
    ]
    return labels, negatives, vectors


def _kept(descriptions: pd.DataFrame, folds: pd.DataFrame, fold: int, fraction: float, seed: int):
    """The fold's kept training descriptions at `fraction`; None for all of them."""
    return None if fraction >= 1.0 else training_descriptions(descriptions, folds, fold, fraction, seed)


def _kept_train_tokens(tokens: pd.DataFrame, folds: pd.DataFrame, fold: int, kept) -> pd.DataFrame:
    fold_of = folds.set_index("instance_id")["fold"]
    train = tokens[tokens["instance_id"].map(fold_of).to_numpy() != fold]
    if kept is not None:
        train = train[train["description_id"].isin(np.asarray(kept, dtype=object).astype(str))]
    return train


def _empty_negatives() -> pd.DataFrame:
    return pd.DataFrame(
        {
            "fold": pd.Series([], dtype="int16"),
            "strategy": pd.Series([], dtype=str),
            "concept": pd.Series([], dtype=str),
            "instance_id": pd.Series([], dtype=str),
            "similarity": pd.Series([], dtype="float32"),
            "selected": pd.Series([], dtype=bool),
        }
    )


def _empty_vectors() -> pd.DataFrame:
    return pd.DataFrame(
        {
            "fold": pd.Series([], dtype="int16"),
            "instance_id": pd.Series([], dtype=str),
            "vector": pd.Series([], dtype=object),
        }
    )
