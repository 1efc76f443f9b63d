"""The training sets of one fold: every (setting, concept)'s positive and
negative masks over the training rows, grouped by the input they read."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from udm.core.errors import InputError
from udm.models.methods import interface as mth
from udm.models.training.encoding import Codes, no_rows
from udm.models.training.views import group_view, source_name


@dataclass
class Batch:
    """Concepts that share one input matrix (a method and its view of the data),
    gathered one block of concepts (of one setting) at a time."""

    rows: list[tuple] = field(default_factory=list)  # (language, negatives, concept)
    pos_blocks: list[np.ndarray] = field(default_factory=list)  # boolean masks over training rows, one per concept
    neg_blocks: list[np.ndarray] = field(default_factory=list)

    def add(self, rows: list[tuple], pos: np.ndarray, neg: np.ndarray) -> None:
        self.rows.extend(rows)
        self.pos_blocks.append(pos)
        self.neg_blocks.append(neg)

    def masks(self) -> tuple[np.ndarray, np.ndarray]:
        """(positives, negatives): K x n_train boolean masks, in `rows` order."""
        return np.concatenate(self.pos_blocks), np.concatenate(self.neg_blocks)


def fold_training_sets(
    fold: int,
    settings: list[dict],
    codes: Codes,
    labels: Mapping[str, dict[tuple, dict[str, np.ndarray]]],
    negatives: Mapping[str, dict[tuple, dict[str, np.ndarray]]],
    train_instances: np.ndarray,
    cats: dict,
    groups: Mapping[str, list[str]],
    params: dict,
    sources: Mapping[str, str] | None,
    input_of: Mapping[str, str] | None = None,
) -> tuple[dict[tuple, Batch], list[pd.DataFrame]]:
    """Training sets of every (setting, concept) of one fold, grouped by input view.

    Concepts are those with training labels in this fold (in sorted order); a
    concept's positives are its label-1 training instances, its negatives the
    selected ones of the setting's strategy.  Masks over the training rows come
    from one (concept x instance) table per setting, in the job's integer
    `codes`.  `labels` and `negatives` are per language, from `job_codes`;
    `input_of` maps each method to the input it reads (default: the paper's three)."""
    input_of = dict(input_of) if input_of is not None else dict(mth.LOGISTIC)
    batches: dict[tuple, Batch] = {}
    summary: list[pd.DataFrame] = []
    row_code = codes.instance(np.asarray(train_instances, dtype=object))
    row_instances = np.unique(row_code)  # the instances with training rows
    for s in settings:
        lang, strategy = s["language"], s["negatives"]
        if lang not in labels or lang not in negatives:
            raise InputError(None, f"no labels/negatives given for language '{lang}'")
        lab = labels[lang].get((fold,), no_rows("concept", "instance", "positive", "mentions"))
        neg = negatives[lang].get((fold, strategy), no_rows("concept", "instance"))
        concept_codes, lab_concept = np.unique(lab["concept"], return_inverse=True)
        if len(concept_codes) == 0:
            continue
        concepts = codes.concepts[lang][concept_codes]
        positive = np.zeros((len(concepts), len(codes.instances)), dtype=bool)
        is_pos = lab["positive"]
        positive[lab_concept[is_pos], lab["instance"][is_pos]] = True
        negative = np.zeros_like(positive)
        position = np.full(len(codes.concepts[lang]), -1)
        position[concept_codes] = np.arange(len(concept_codes))
        neg_concept = position[neg["concept"]]
        known = neg_concept >= 0  # negatives of concepts without training labels play no part
        negative[neg_concept[known], neg["instance"][known]] = True
        both = positive & negative
        if both.any():
            c, i = np.argwhere(both)[0]
            raise InputError(
                source_name(sources, f"negatives[{lang}]"),
                f"instance '{codes.instances[i]}' is both a positive and a selected negative",
                where=f"fold {fold}, strategy {strategy}, concept '{concepts[c]}'",
            )
        pos_masks, neg_masks = positive[:, row_code], negative[:, row_code]
        n_pos, n_neg = pos_masks.sum(axis=1), neg_masks.sum(axis=1)
        category = [cats.get((lang, concept)) for concept in concepts.tolist()]
        group = [params["category_groups"].get(c) if c else None for c in category]
        available = np.array([bool(g and group_view(groups, g)) for g in group], dtype=bool)
        trained = (n_pos > 0) & (n_neg > 0)
        summary.append(
            pd.DataFrame(
                {
                    "language": lang,
                    "negatives": strategy,
                    "fold": fold,
                    "concept": concepts,
                    "category": category,
                    "n_train_pos": n_pos,
                    "n_train_neg": n_neg,
                    "n_pos_instances": positive[:, row_instances].sum(axis=1),
                    "n_train_mentions": np.bincount(lab_concept, weights=lab["mentions"], minlength=len(concepts)),
                    "predefined_available": available,
                    "trained": trained,
                }
            )
        )
        # each method's concepts, in concept order: lr and udm take every trained
        # concept, predefined those whose category has a feature group, per group
        views: dict[tuple, np.ndarray] = {}
        for method in s["methods"]:
            inp = input_of[method]
            if inp == mth.FEATURES:
                views[(method, None)] = trained
            elif inp == mth.GROUP:
                for g in dict.fromkeys(g for g, ok in zip(group, trained & available) if ok):
                    views[(method, g)] = trained & available & (np.array(group, dtype=object) == g)
            elif inp == mth.EMBEDDING:
                views.update({(method, dim): trained for dim in s["latent_dims"]})
        for key, chosen in views.items():
            if chosen.any():
                keep = np.flatnonzero(chosen)
                rows = [(lang, strategy, c) for c in concepts[keep].tolist()]
                batches.setdefault(key, Batch()).add(rows, pos_masks[keep], neg_masks[keep])
    return batches, summary
