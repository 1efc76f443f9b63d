"""The one fold driver: per-concept classifiers of one job (dataset, feature
set, training fraction), trained fold by fold, for the cross-validation and
for the final models alike.

For every setting (language, negative strategy, methods), fold and concept of the
fold's training side, one binary classifier per method is trained on the fold's
training images and scores the fold's test images (none, for the final models).
A method (`udm.models.methods.interface`) reads one of three inputs
(`udm.models.training.views`):

* ``features``  - all feature columns (``lr``: category-free LR; svm, mlp);
* ``group``     - the feature group of the concept's category only (``predefined``);
* ``embedding`` - the VAE embedding [mu, sigma] of one latent size (``udm``).

Inputs are standardized with the statistics of the fold's training images
(never the test fold).  All concepts that share an input matrix are fit in one
call (the paper's methods: one batched solver call, `udm.models.solvers.logistic`).  Nothing of the test fold enters training: the test
side of the labels is not even read here.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pyarrow as pa
from threadpoolctl import threadpool_limits

from udm.core.errors import InputError
from udm.models.methods import interface as mth

# loaded with this module, not on first fit: it loads scipy's BLAS, which the
# job's threadpoolctl limit only covers if loaded before the limit is set
from udm.models.solvers.logistic import fit_logistic_batched  # noqa: F401
from udm.models.training.checks import check_params, check_settings
from udm.models.training.encoding import job_codes
from udm.models.training.folds import FoldImages
from udm.models.training.layout import Scores, predictions_table, summary_frame
from udm.models.training.saved import Fit, Scaling, classifier_frame, standardization_frame
from udm.models.training.training_sets import fold_training_sets
from udm.models.training.views import (
    EmbeddingParts,
    category_lookup,
    embedding_view,
    feature_columns,
    feature_view,
    group_view,
    image_index,
    positions_of,
    source_name,
)


@dataclass(frozen=True)
class TrainingRequest:
    """What one training job gives the driver.

    `folds` maps each fold to its `FoldImages` (training ids, test ids; the
    test ids are empty for the final models). `labels` / `negatives` are per
    language, `embeddings` per latent size (a table or its `EmbeddingParts`).
    `params` is the config's `classifier` section, `settings` the job's
    (language, negatives, methods, latent_dims) entries, `methods` the job's
    methods (`udm.models.methods.interface`; default: the paper's three) and
    `seed` the config's, from which every seeded concept fit's seed is derived.
    `sources` maps input names (``features``, ``embeddings[50]``,
    ``negatives[en]``, ...) to file paths for error messages; `vae_subset` is
    the folder of the VAEs the embeddings come from, recorded with the UDM
    classifiers."""

    features: pd.DataFrame
    groups: Mapping[str, int]
    embeddings: Mapping[int, pd.DataFrame | EmbeddingParts]
    images: pd.DataFrame
    labels: Mapping[str, pd.DataFrame]
    negatives: Mapping[str, pd.DataFrame]
    categories: pd.DataFrame
    folds: Mapping[int, FoldImages]
    settings: Sequence[Mapping]
    params: Mapping
    feature_set: str
    fraction: float
    threads: int = 1
    sources: Mapping[str, str] | None = None
    vae_subset: str | None = None
    methods: Mapping[str, mth.Method] | None = None
    seed: int = 0


@dataclass
class TrainingResult:
    """The driver's artifacts and how long its solver calls took.

    `predictions`: the ``predictions`` artifact as an Arrow table (one
    probability per method, concept and test image: millions of rows, written
    as they are; `udm.core.artifacts.frame_of` makes a frame); `summary`: one
    ``classifier_summary`` row per (language, negatives, fold, concept) with
    the training-set sizes, the category and whether the predefined baseline
    was available and the concept trained at all; `classifiers` and
    `standardization`: the fitted classifiers and their inputs'
    standardization (`udm.models.training.saved`); `solver_seconds`: the wall
    time of the fits."""

    predictions: pa.Table
    summary: pd.DataFrame
    classifiers: pd.DataFrame
    standardization: pd.DataFrame
    solver_seconds: float


@dataclass
class _Task:
    """One solver call of a fold: a batch's concepts on one input matrix."""

    rows: list[tuple]
    method: mth.Method
    group: str | None  # the group method's feature group spec
    latent_dim: int | None  # an embedding method's latent size
    vae_seed: int | None
    own: list[str] | None  # the group method's columns
    Xtr: np.ndarray
    Xte: np.ndarray
    pos: np.ndarray
    neg: np.ndarray
    fold: int = 0


def _fit_tasks(tasks: list[_Task], params: dict, threads: int, seed: int = 0) -> list[tuple]:
    """(probabilities, (coef, intercept, saved states)) of every task
    (`udm.models.methods.interface.fit_predict`), in order, on up to `threads`
    threads (the compiled solver releases the GIL; every call is independent
    of the others, and every concept's seed its own)."""

    def fit(task: _Task) -> tuple:
        return mth.fit_predict(
            task.method,
            task.Xtr,
            task.Xte,
            task.pos,
            task.neg,
            rows=task.rows,
            fold=task.fold,
            seed=seed,
            classifier=params,
        )

    if threads <= 1 or len(tasks) < 2:
        return [fit(task) for task in tasks]
    with ThreadPoolExecutor(max_workers=int(threads)) as pool:
        return list(pool.map(fit, tasks))


def train(request: TrainingRequest) -> TrainingResult:
    """Train every (setting, fold, concept, method) classifier of `request` and
    score each fold's test images with it."""
    r = request
    params = check_params(r.params)
    methods = dict(r.methods) if r.methods is not None else mth.from_job_params(None)
    settings = check_settings(r.settings, methods)
    input_of = {name: m.input for name, m in methods.items()}
    columns = feature_columns(r.features, r.groups, source_name(r.sources, "features"))
    all_columns = [c for cols in columns.values() for c in cols]
    cats = category_lookup(r.categories, source_name(r.sources, "concept_categories"))
    codes, train_labels, selected = job_codes(r.labels, r.negatives, r.images["instance_id"].astype(str).to_numpy())
    embedding_parts: dict[int, EmbeddingParts] = {}  # split when first needed
    inst_of = dict(zip(r.images["image_id"].astype(str), r.images["instance_id"].astype(str)))
    feat = r.features.reset_index(drop=True)
    feat_index = image_index(feat, source_name(r.sources, "features"))
    Xall = feat[all_columns].to_numpy(dtype=np.float64)
    col_pos = {c: i for i, c in enumerate(all_columns)}

    scores: list[Scores] = []
    summaries: list[pd.DataFrame] = []
    fits: list[Fit] = []
    scalings: list[Scaling] = []
    solver_seconds = 0.0
    # the job's threads fit several batches at once (`_fit_tasks`), each call's
    # BLAS / LAPACK on one thread: the results do not depend on the thread count
    limits = threadpool_limits(1)
    try:
        for fold, ids in sorted(r.folds.items()):
            train_ids, test_ids = ids.train, ids.test
            unknown = [i for i in train_ids if i not in inst_of]
            if unknown:
                raise InputError(
                    source_name(r.sources, "images"),
                    f"fold {fold}: training image '{unknown[0]}' is not in the images table",
                )
            train_inst = np.array([inst_of[i] for i in train_ids], dtype=object)
            batches, summary = fold_training_sets(
                fold, settings, codes, train_labels, selected, train_inst, cats, columns, params, r.sources, input_of
            )
            summaries.extend(summary)
            if not batches:
                continue
            tr = positions_of(feat_index, train_ids, f"fold {fold} training", source_name(r.sources, "features"))
            te = positions_of(feat_index, test_ids, f"fold {fold} test", source_name(r.sources, "features"))
            Xtr_all, Xte_all, scaling = feature_view(Xall[tr], Xall[te], fold, all_columns, params)
            scalings.append(scaling)
            tasks: list[_Task] = []  # the fold's solver calls, fitted together below
            # a batch's key: (method, what of the data it reads: None for all
            # feature columns, a group spec for the group method, a latent size for
            # the embedding's), in the order of that second part's text
            for name, part in sorted(batches, key=lambda k: (k[0], str(k[1]))):
                batch, method = batches[(name, part)], methods[name]
                pos, neg = batch.masks()
                group = part if method.input == mth.GROUP else None
                latent_dim = part if method.input == mth.EMBEDDING else None
                own = None  # the group method's columns
                if method.input == mth.FEATURES:
                    matrices = {None: (Xtr_all, Xte_all)}
                elif method.input == mth.GROUP:
                    idx = [col_pos[c] for c in group_view(columns, group)]
                    matrices = {None: (Xtr_all[:, idx], Xte_all[:, idx])}
                    own = [all_columns[i] for i in idx]
                else:
                    if latent_dim not in r.embeddings:
                        raise InputError(None, f"no embeddings given for latent_dim {latent_dim}")
                    if latent_dim not in embedding_parts:
                        given = r.embeddings[latent_dim]
                        embedding_parts[latent_dim] = (
                            given if isinstance(given, EmbeddingParts) else EmbeddingParts(given, latent_dim)
                        )
                    parts = embedding_parts[latent_dim]
                    where = source_name(r.sources, f"embeddings[{latent_dim}]")
                    # one UDM classifier per VAE seed, each scored on the same test images
                    matrices = {}
                    for k in parts.seeds:
                        Xtr, Xte, scaling = embedding_view(
                            parts, fold, latent_dim, k, train_ids, test_ids, where, params
                        )
                        matrices[k] = (Xtr, Xte)
                        scalings.append(scaling)
                for vae_seed, (Xtr, Xte) in matrices.items():
                    tasks.append(_Task(batch.rows, method, group, latent_dim, vae_seed, own, Xtr, Xte, pos, neg, fold))
            start = time.perf_counter()
            results = _fit_tasks(tasks, params, r.threads, r.seed)
            solver_seconds += time.perf_counter() - start
            for task, (probs, (coef, intercept, states)) in zip(tasks, results):
                name = task.method.name
                scores.append(Scores(task.rows, name, task.latent_dim, task.vae_seed, fold, test_ids, probs))
                fits.append(
                    Fit(
                        rows=task.rows,
                        method=name,
                        group=task.group,
                        latent_dim=task.latent_dim,
                        vae_seed=task.vae_seed,
                        fold=fold,
                        coef=coef,
                        intercept=intercept,
                        n_pos=task.pos.sum(axis=1),
                        n_neg=task.neg.sum(axis=1),
                        columns=task.own,
                        input=task.method.input,
                        states=states,
                    )
                )
    finally:
        limits.restore_original_limits()

    kind = {"feature_set": r.feature_set, "fraction": r.fraction}
    return TrainingResult(
        predictions=predictions_table(scores, **kind),
        summary=summary_frame(summaries, **kind),
        classifiers=classifier_frame(fits, **kind, categories=cats, vae_subset=r.vae_subset),
        standardization=standardization_frame(scalings, **kind),
        solver_seconds=solver_seconds,
    )
