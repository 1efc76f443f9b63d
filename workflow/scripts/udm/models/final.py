"""Final word classifiers: one per (language, concept, method) on every
instance of a dataset, the deployable model set that `predict` applies.

The same classifiers as the per-fold ones (`udm.models.classify`: the same
training sets from labels and negatives, standardization, solver and
settings), fit on all images with labels instead of a fold's training side;
UDM reads the embedding of VAEs trained on all images. Nothing is scored here.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from udm.core.deploy import FINAL_FOLD
from udm.core.errors import InputError
from udm.models import methods as mth
from udm.models.classify import (
    _category_lookup,
    _embedding_view,
    _fold_tasks,
    _rows,
    _summary_frame,
    check_params,
    check_settings,
    feature_columns,
    feature_view,
)
from udm.models.saved import Fit, Scaling, classifier_frame, standardization_frame


def view_columns(columns: Mapping[str, list[str]], spec: str) -> list[str]:
    """The feature columns of a predefined view (a group, or a slice of one
    such as "color[0:3]"), as the per-fold classifiers choose them."""
    from udm.models.classify import group_view

    return group_view(columns, spec)


def train_final_classifiers(
    *,
    features: pd.DataFrame,
    groups: Mapping[str, int],
    embeddings: Mapping[int, pd.DataFrame],
    images: pd.DataFrame,
    labels: Mapping[str, pd.DataFrame],
    negatives: Mapping[str, pd.DataFrame],
    categories: pd.DataFrame,
    settings: Sequence[Mapping],
    params: Mapping,
    feature_set: str,
    threads: int = 1,
    vae_subset: str | None = None,
    methods: Mapping[str, mth.Method] | None = None,
    seed: int = 0,
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """(classifiers, standardization, summary) of the final models.

    `labels` / `negatives` are per language, with fold ``FINAL_FOLD`` (see
    `udm.text.final_labels`); `embeddings` per latent size, fold ``FINAL_FOLD``,
    one or more VAE seeds. Every image with features whose instance has labels
    is a training image. `methods` and `seed` as for
    `udm.models.classify.train_and_predict`."""
    params = check_params(params)
    methods = dict(methods) if methods is not None else mth.from_job_params(None)
    settings = check_settings(settings, methods)
    inputs_of = {name: m.input for name, m in methods.items()}
    columns = feature_columns(features, groups)
    all_columns = [c for cols in columns.values() for c in cols]
    cats = _category_lookup(categories, "concept_categories")
    feat = features.reset_index(drop=True)
    labelled = set().union(*(set(lab["instance_id"].astype(str)) for lab in labels.values())) if labels else set()
    inst_of = dict(zip(images["image_id"].astype(str), images["instance_id"].astype(str)))
    train_ids = np.sort(np.array([i for i in feat["image_id"].astype(str) if inst_of.get(i) in labelled], dtype=str))
    if len(train_ids) == 0:
        raise InputError(None, "no image with features belongs to a described instance")
    train_inst = np.array([inst_of[i] for i in train_ids], dtype=object)
    no_test = np.array([], dtype=str)
    fits: list[Fit] = []
    scalings: list[Scaling] = []
    limits = threadpool_limits(max(1, int(threads)))
    try:
        batches, summary = _fold_tasks(
            FINAL_FOLD, settings, labels, negatives, train_inst, cats, columns, params, None, inputs_of
        )
        tr = _rows(feat, train_ids, "training", "features")
        Xall = feat[all_columns].to_numpy(dtype=np.float64)[tr]
        X, _, scaling = feature_view(Xall, Xall[:0], FINAL_FOLD, all_columns, params)
        scalings.append(scaling)
        col_pos = {c: i for i, c in enumerate(all_columns)}
        for name, view in sorted(batches, key=lambda k: (k[0], str(k[1]))):
            batch, method = batches[(name, view)], methods[name]
            if method.input == mth.FEATURES:
                inputs = {None: X}
            elif method.input == mth.GROUP:
                own = view_columns(columns, view)
                inputs = {None: X[:, [col_pos[c] for c in own]]}
            else:
                if view not in embeddings:
                    raise InputError(None, f"no embeddings given for latent_dim {view}")
                inputs = {}
                for k in sorted(int(s) for s in embeddings[view]["vae_seed"].unique()):
                    Z, _, scaling = _embedding_view(
                        embeddings[view], FINAL_FOLD, view, k, train_ids, no_test, f"embeddings[{view}]", params
                    )
                    inputs[k] = Z
                    scalings.append(scaling)
            pos, neg = batch.masks()
            n_pos, n_neg = pos.sum(axis=1), neg.sum(axis=1)
            own = view_columns(columns, view) if method.input == mth.GROUP else None
            for vae_seed, Xtr in inputs.items():
                _, (coef, intercept, states) = mth.fit_predict(
                    method, Xtr, Xtr[:0], pos, neg, rows=batch.rows, fold=FINAL_FOLD, seed=seed, classifier=params
                )
                fits.append(
                    Fit(
                        batch.rows,
                        name,
                        view,
                        vae_seed,
                        FINAL_FOLD,
                        coef,
                        intercept,
                        n_pos,
                        n_neg,
                        own,
                        input=method.input,
                        states=states,
                    )
                )
    finally:
        limits.restore_original_limits()
    classifiers = classifier_frame(fits, feature_set=feature_set, fraction=1.0, categories=cats, vae_subset=vae_subset)
    return (
        classifiers,
        standardization_frame(scalings, feature_set=feature_set, fraction=1.0),
        _summary_frame(summary, feature_set, 1.0),
    )
