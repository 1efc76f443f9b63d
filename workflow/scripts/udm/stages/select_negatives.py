"""Rule select_negatives: per training fraction and fold, a language's concept
labels and the negatives of each strategy (all non-positives; PV-DM least-similar)."""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd

from udm.core.artifacts import read_table, write_table
from udm.core.vocab import TrainingFraction

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.core.workers import unit_map
    from udm.text.negatives import labels_and_negatives_by_fraction

    language = wildcards["lang"]
    tokens = read_table(inputs["tokens"], "tokens")
    descriptions = read_table(inputs["descriptions"], "descriptions")
    descriptions = descriptions[descriptions["language"] == language]
    folds = read_table(inputs["folds"], "folds")
    all_labels, all_negatives, all_vectors = [], [], []
    # the job's threads go to worker processes, each one (fraction, fold) at a
    # time on one thread: the same tables, whatever the threads
    with unit_map(threads) as map_units:
        per_fraction = labels_and_negatives_by_fraction(
            tokens,
            folds,
            descriptions,
            params["fractions"],
            params["seed"],
            label_params=params["labels"],
            pvdm_params=params["negatives"]["pvdm"],
            keep_fraction=params["negatives"]["keep_fraction"],
            strategies=params["strategies"],
            map_units=map_units,
        )
        for fraction, (labels, negatives, vectors) in zip(params["fractions"], per_fraction):
            for frame in (labels, negatives, vectors):
                frame.insert(0, "fraction", np.float32(fraction))
            n_concepts = labels.groupby("fold")["concept"].nunique().to_dict()
            log.info("%s %s: concepts per fold %s", language, TrainingFraction.of(fraction).path, n_concepts)
            all_labels.append(labels)
            all_negatives.append(negatives)
            all_vectors.append(vectors)
    # fractions come in increasing order and write_table's sort is stable, so
    # rows of equal keys stay ordered by fraction
    write_table(pd.concat(all_labels, ignore_index=True), outputs["labels"], "labels")
    write_table(pd.concat(all_negatives, ignore_index=True), outputs["negatives"], "negatives")
    write_table(pd.concat(all_vectors, ignore_index=True), outputs["vectors"], "paragraph_vectors")
