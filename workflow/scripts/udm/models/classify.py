"""Per-concept classifiers for one job (dataset, feature set, training fraction).

For every setting (language, negative strategy, methods), fold and concept of the
fold's training side, one binary classifier per method is trained on the fold's
kept training images and scores every test-fold image. A method
(`udm.models.methods`) reads one of three inputs:

* ``features``  - all feature columns (``lr``: category-free LR; svm, mlp);
* ``group``     - the feature group of the concept's category only (``predefined``);
* ``embedding`` - the VAE embedding [mu, sigma] of one latent size (``udm``).

Inputs are standardized with the statistics of the fold's kept training images
(never the test fold).  All concepts that share an input matrix are fit in one
call (the paper's methods: one batched solver call, `udm.models.solvers.logistic`).  Nothing of the test fold enters training: the test
side of the labels is not even read here.
"""

from __future__ import annotations

import re
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import pandas as pd
import pyarrow as pa
from threadpoolctl import threadpool_limits

from udm.core.artifacts import SCHEMAS, order_table, run_starts
from udm.core.errors import InputError
from udm.models import methods as mth
from udm.models.saved import (
    EMBEDDING_INPUT,
    FEATURES_INPUT,
    Fit,
    Scaling,
    classifier_frame,
    classifier_keys,
    identity_scaling,
    standardization_frame,
)

# loaded with this module, not on first fit: it loads scipy's BLAS, which the
# job's threadpoolctl limit only covers if loaded before the limit is set
from udm.models.solvers.logistic import fit_logistic_batched  # noqa: F401
from udm.models.standardize import Standardizer

SOLVERS = ("batched", "sklearn")
# balanced (scikit-learn's), tile (the minority class repeated: the original research code) or none
CLASS_WEIGHTS = ("balanced", "tile", None)
# the classifier_summary artifact's columns and keys (udm.core.artifacts.SCHEMAS)
SUMMARY_COLUMNS, SUMMARY_KEYS = SCHEMAS["classifier_summary"]
PREDICTION_COLUMNS, PREDICTION_KEYS = SCHEMAS["predictions"]
# a classifier's key: a prediction's, without the image
CLASSIFIER_KEYS = [k for k in PREDICTION_KEYS if k != "image_id"]


@dataclass
class _SolverClock:
    """Seconds this process spent fitting (the solver calls, wall time): a job
    logs which share of its time the fits are and which the work around them."""

    seconds: float = 0.0


SOLVER_CLOCK = _SolverClock()


@dataclass
class _Scores:
    """One solver call's probabilities: its K classifiers on its fold's test images."""

    rows: list[tuple]  # (language, negatives, concept)
    method: str
    view: object  # None (lr), the feature group (predefined) or the latent size (udm)
    vae_seed: int | None
    fold: int
    test_ids: np.ndarray  # sorted
    probs: np.ndarray  # K x n_test


@dataclass
class _Batch:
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


def _src(sources: Mapping[str, str] | None, name: str) -> str:
    return (sources or {}).get(name, name)


def check_params(params: Mapping) -> dict:
    """The classifier settings of the validated config (config schema,
    `classifier`), checked; bad values raise InputError. `tol` is optional and
    not a config key: the solver benchmark sets it for the reference solver."""
    required = (
        "solver",
        "C",
        "class_weight",
        "max_iter",
        "category_groups",
        "embedding",
        "standardize_embedding",
        "standardize_features",
    )
    missing = [k for k in required if k not in params]
    if missing:
        raise InputError(None, f"classifier settings lack {missing} (pass the validated config's classifier section)")
    out = {
        "solver": params["solver"],
        "C": params["C"],
        "class_weight": params["class_weight"],
        "max_iter": params["max_iter"],
        "tol": params.get("tol"),
        "category_groups": dict(params["category_groups"]),
        "embedding": params["embedding"],
        "standardize_embedding": bool(params["standardize_embedding"]),
        "standardize_features": params["standardize_features"],
    }
    if out["embedding"] not in ("mu_sigma", "mu"):
        raise InputError(None, f"classifier.embedding must be mu_sigma or mu, got {out['embedding']!r}")
    if out["solver"] not in SOLVERS:
        raise InputError(None, f"classifiers.solver must be one of {SOLVERS}, got {out['solver']!r}")
    if not isinstance(out["C"], (int, float)) or not out["C"] > 0:
        raise InputError(None, f"classifiers.C must be a number > 0, got {out['C']!r}")
    if out["class_weight"] not in CLASS_WEIGHTS:
        raise InputError(
            None, f"classifier.class_weight must be 'balanced', 'tile' or null, got {out['class_weight']!r}"
        )
    if not isinstance(out["standardize_features"], bool):
        raise InputError(
            None, f"classifier.standardize_features must be true or false, got {out['standardize_features']!r}"
        )
    if out["max_iter"] is not None and (not isinstance(out["max_iter"], int) or out["max_iter"] < 1):
        raise InputError(None, f"classifiers.max_iter must be a positive integer or null, got {out['max_iter']!r}")
    if out["tol"] is not None and (not isinstance(out["tol"], (int, float)) or not out["tol"] > 0):
        raise InputError(None, f"classifiers.tol must be a number > 0 or null, got {out['tol']!r}")
    return out


def check_settings(settings: Sequence[Mapping], methods: Mapping[str, mth.Method] | None = None) -> list[dict]:
    """The settings, checked against the job's `methods` (default: the paper's three)."""
    known = dict(methods) if methods is not None else mth.from_job_params(None)
    out = []
    for i, s in enumerate(settings):
        names = list(s.get("methods", mth.LOGISTIC))
        bad = [m for m in names if m not in known]
        if bad:
            raise InputError(None, f"unknown methods {bad}; allowed: {sorted(known)}", where=f"settings[{i}]")
        embedded = [m for m in names if known[m].input == mth.EMBEDDING]
        dims = [int(x) for x in s.get("latent_dims", [])] if embedded else []
        if embedded and not dims:
            raise InputError(
                None, f"method '{embedded[0]}' needs at least one latent_dims entry", where=f"settings[{i}]"
            )
        if len(set(names)) < len(names) or len(set(dims)) < len(dims):
            raise InputError(None, "a method or latent_dims entry is listed twice", where=f"settings[{i}]")
        out.append(
            {"language": str(s["language"]), "negatives": str(s["negatives"]), "methods": names, "latent_dims": dims}
        )
    # a classifier's key must be unique: the predictions are laid out per classifier
    pairs = [(s["language"], s["negatives"]) for s in out]
    if len(set(pairs)) < len(pairs):
        raise InputError(None, "a (language, negatives) setting is listed twice")
    return out


def feature_columns(
    features: pd.DataFrame, groups: Mapping[str, int], source: str = "features"
) -> dict[str, list[str]]:
    """Columns ``<group>__<i>`` of every group, in table order; sizes must match."""
    out = {}
    for group, size in groups.items():
        cols = [c for c in features.columns if c.startswith(f"{group}__")]
        if len(cols) != int(size):
            raise InputError(source, f"feature group '{group}' should have {size} columns, found {len(cols)}")
        out[group] = cols
    if not any(out.values()):
        raise InputError(source, "no feature columns")
    return out


def group_view(columns: Mapping[str, list[str]], spec: str) -> list[str]:
    """The columns a `classifier.category_groups` entry names: a feature group
    ("color") or a slice of one ("color[0:3]": the kernel colour group's mean
    RGB, the paper's "averaged RGB"); empty when the group is missing."""
    match = re.fullmatch(r"(\w+)\[(\d*):(\d*)\]", spec)
    if not match:
        return list(columns.get(spec, []))
    group, lo, hi = match.groups()
    return list(columns.get(group, []))[int(lo or 0) : int(hi) if hi else None]


def image_index(table: pd.DataFrame, source: str) -> pd.Index:
    """`table.image_id` as an index, for `_rows`; every id must be there once."""
    index = pd.Index(table["image_id"].astype(str))
    if not index.is_unique:
        dup = index[index.duplicated()][0]
        raise InputError(source, f"image_id '{dup}' appears more than once")
    return index


def _rows(table: pd.DataFrame | pd.Index, ids: np.ndarray, what: str, source: str) -> np.ndarray:
    """Positions of `ids` in `table.image_id` (or in its `image_index`, built
    once for many calls); every id must be there exactly once."""
    index = table if isinstance(table, pd.Index) else image_index(table, source)
    pos = index.get_indexer(ids)
    if (pos < 0).any():
        missing = ids[pos < 0]
        raise InputError(source, f"{len(missing)} {what} image(s) missing, e.g. '{missing[0]}'")
    return pos


def _standardized(train: np.ndarray, test: np.ndarray) -> tuple[np.ndarray, np.ndarray, Standardizer]:
    scaler = Standardizer().fit(train)
    return scaler.transform(train).astype(np.float64), scaler.transform(test).astype(np.float64), scaler


def feature_view(
    train: np.ndarray, test: np.ndarray, fold: int, columns: Sequence[str], params: Mapping
) -> tuple[np.ndarray, np.ndarray, Scaling]:
    """The feature columns the feature and group methods read: standardized
    with the training rows' statistics, or as extracted where
    `classifier.standardize_features` is off (the original research code's
    LR); and that standardization (the identity when off)."""
    if not params["standardize_features"]:
        return train, test, identity_scaling(fold, FEATURES_INPUT, None, None, columns)
    Xtr, Xte, scaler = _standardized(train, test)
    return Xtr, Xte, Scaling(fold, FEATURES_INPUT, None, None, list(columns), scaler.mean_, scaler.scale_)


class EmbeddingParts:
    """One latent size's embedding table split once into its (fold, VAE seed)
    parts, so that a fold does not filter (and convert) the whole table; a job
    passes the same parts to every training fraction that reads the table."""

    def __init__(self, emb: pd.DataFrame, latent_dim: int):
        self.table = emb
        # one UDM classifier per VAE seed of the table
        self.seeds = sorted(int(k) for k in emb["vae_seed"].unique())
        keys = {"fold": emb["fold"].astype(int).to_numpy(), "vae_seed": emb["vae_seed"].astype(int).to_numpy()}
        if "latent_dim" in emb:
            keys["latent_dim"] = emb["latent_dim"].astype(int).to_numpy()
        self._positions = _positions_by(keys)
        self._latent = (latent_dim,) if "latent_dim" in emb else ()
        self._parts: dict[tuple[int, int], pd.DataFrame] = {}
        self._indexes: dict[tuple[int, int], pd.Index] = {}

    def rows(self, fold: int, vae_seed: int) -> pd.DataFrame:
        if (fold, vae_seed) not in self._parts:
            pos = self._positions.get((fold, vae_seed, *self._latent), np.empty(0, dtype=np.int64))
            self._parts[(fold, vae_seed)] = self.table.iloc[pos]
        return self._parts[(fold, vae_seed)]

    def index(self, fold: int, vae_seed: int, source: str) -> pd.Index:
        """The `image_index` of `rows(fold, vae_seed)`."""
        if (fold, vae_seed) not in self._indexes:
            self._indexes[(fold, vae_seed)] = image_index(self.rows(fold, vae_seed), source)
        return self._indexes[(fold, vae_seed)]


def _positions_by(keys: Mapping[str, np.ndarray]) -> dict[tuple, np.ndarray]:
    """Row positions (in table order) of every combination of the key columns' values."""
    groups = pd.DataFrame(keys).groupby(list(keys), sort=False).indices
    return {k if isinstance(k, tuple) else (k,): pos for k, pos in groups.items()}


def _embedding_view(
    emb: pd.DataFrame | EmbeddingParts,
    fold: int,
    latent_dim: int,
    vae_seed: int,
    train_ids: np.ndarray,
    test_ids: np.ndarray,
    source: str,
    params: Mapping,
) -> tuple[np.ndarray, np.ndarray, Scaling]:
    """One fold's embedding (one VAE seed) for the training and test images:
    [mu, sigma] (the paper) or mu alone (`classifier.embedding`), standardized
    with the training rows' statistics unless `classifier.standardize_embedding`
    is off; and that standardization."""
    parts = emb if isinstance(emb, EmbeddingParts) else EmbeddingParts(emb, latent_dim)
    rows = parts.rows(fold, vae_seed)
    mu = [c for c in rows.columns if c.startswith("mu__")]
    sigma = [c for c in rows.columns if c.startswith("sigma__")]
    if len(mu) != latent_dim or len(sigma) != latent_dim:
        raise InputError(
            source, f"latent_dim {latent_dim}: expected {latent_dim} mu__/sigma__ columns, found {len(mu)}/{len(sigma)}"
        )
    index = parts.index(fold, vae_seed, source)
    te = _rows(index, test_ids, f"fold {fold} test", source)
    if "train" in rows and rows["train"].to_numpy(dtype=bool)[te].any():
        bad = test_ids[rows["train"].to_numpy(dtype=bool)[te]][0]
        raise InputError(source, f"fold {fold}: test image '{bad}' is marked as a VAE training image")
    tr = _rows(index, train_ids, f"fold {fold} training", source)
    names = mu + sigma if params["embedding"] == "mu_sigma" else mu
    Z = rows[names].to_numpy(dtype=np.float64)
    if not params["standardize_embedding"]:
        return Z[tr], Z[te], identity_scaling(fold, EMBEDDING_INPUT, latent_dim, vae_seed, names)
    Ztr, Zte, scaler = _standardized(Z[tr], Z[te])
    return Ztr, Zte, Scaling(fold, EMBEDDING_INPUT, latent_dim, vae_seed, names, scaler.mean_, scaler.scale_)


def _category_lookup(categories: pd.DataFrame, source: str) -> dict[tuple[str, str], str]:
    cats = categories.dropna(subset=["category"])
    keys = list(zip(cats["language"].astype(str), cats["token"].astype(str)))
    if len(set(keys)) != len(keys):
        dup = pd.Series(keys)[pd.Series(keys).duplicated()].iloc[0]
        raise InputError(source, f"token '{dup[1]}' ({dup[0]}) has more than one category")
    return dict(zip(keys, cats["category"].astype(str)))


@dataclass
class _Task:
    """One solver call of a fold: a batch's concepts on one input matrix."""

    rows: list[tuple]
    method: mth.Method
    view: object
    vae_seed: int | None
    own: list[str] | None  # the group view's columns
    Xtr: np.ndarray
    Xte: np.ndarray
    pos: np.ndarray
    neg: np.ndarray
    fold: int = 0


def _fit_tasks(tasks: list[_Task], params: dict, threads: int, seed: int = 0) -> list[tuple]:
    """(probabilities, (coef, intercept, saved states)) of every task
    (`udm.models.methods.fit_predict`), in order, on up to `threads` threads
    (the compiled solver releases the GIL; every call is independent of the
    others, and every concept's seed its own)."""
    start = time.perf_counter()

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
        results = [fit(task) for task in tasks]
    else:
        with ThreadPoolExecutor(max_workers=int(threads)) as pool:
            results = list(pool.map(fit, tasks))
    SOLVER_CLOCK.seconds += time.perf_counter() - start
    return results


def _split(columns: Mapping[str, np.ndarray], keys: Mapping[str, np.ndarray]) -> dict[tuple, dict[str, np.ndarray]]:
    """`columns` split by the values of the `keys` columns, row order kept."""
    return {k: {name: c[pos] for name, c in columns.items()} for k, pos in _positions_by(keys).items()}


@dataclass
class _Codes:
    """Integer codes of one job's instances and (per language) concepts: the
    strings are hashed once per job, and a fold's training sets are built from
    integers.  Codes are positions in sorted vocabularies, so sorting codes
    sorts the strings."""

    instances: np.ndarray  # sorted, unique
    concepts: dict[str, np.ndarray]  # per language, sorted, unique

    @cached_property
    def _instance_index(self) -> pd.Index:
        return pd.Index(self.instances)

    def instance(self, values: np.ndarray) -> np.ndarray:
        return self._instance_index.get_indexer(values)


def _factorized(parts: Sequence[np.ndarray]) -> tuple[np.ndarray, list[np.ndarray]]:
    """The sorted vocabulary of the parts' strings and each part in its codes
    (one hash pass over all of them; only the distinct values are sorted)."""
    joined = np.concatenate([np.asarray(p, dtype=object) for p in parts]) if parts else np.empty(0, dtype=object)
    codes, vocabulary = pd.factorize(joined, sort=True)
    return np.asarray(vocabulary, dtype=object), np.split(codes, np.cumsum([len(p) for p in parts])[:-1])


def _job_codes(
    labels: Mapping[str, pd.DataFrame], negatives: Mapping[str, pd.DataFrame], instances: np.ndarray
) -> tuple[_Codes, dict, dict]:
    """The job's `_Codes` (over `instances` and every labelled or negative one),
    and its training labels per (fold,) and selected negatives per (fold,
    strategy), per language, as arrays in those codes."""
    tables = [("labels", lang, t[t["split"].astype(str) == "train"]) for lang, t in labels.items()]
    tables += [("negatives", lang, t[t["selected"].astype(bool)]) for lang, t in negatives.items()]
    instance_vocabulary, instance_codes = _factorized(
        [instances, *(t["instance_id"].astype(str).to_numpy() for _, _, t in tables)]
    )
    concept_codes, concept_vocabulary = {}, {}
    for lang in dict.fromkeys(lang for _, lang, _ in tables):
        mine = [(kind, t) for kind, other, t in tables if other == lang]
        concept_vocabulary[lang], codes = _factorized([t["concept"].astype(str).to_numpy() for _, t in mine])
        concept_codes.update({(kind, lang): c for (kind, _), c in zip(mine, codes)})
    train_labels, selected = {}, {}
    for (kind, lang, t), instance in zip(tables, instance_codes[1:]):
        columns = {"concept": concept_codes[(kind, lang)], "instance": instance}
        if kind == "labels":
            columns["positive"] = t["label"].astype(int).to_numpy() == 1
            columns["mentions"] = t["n_mentions"].fillna(0).astype(int).to_numpy()
            train_labels[lang] = _split(columns, {"fold": t["fold"].astype(int).to_numpy()})
        else:
            keys = {"fold": t["fold"].astype(int).to_numpy(), "strategy": t["strategy"].astype(str).to_numpy()}
            selected[lang] = _split(columns, keys)
    return _Codes(instance_vocabulary, concept_vocabulary), train_labels, selected


def _no_rows(*names: str) -> dict[str, np.ndarray]:
    dtypes = {"positive": bool}
    return {name: np.empty(0, dtype=dtypes.get(name, np.int64)) for name in names}


def _fold_tasks(
    fold: int,
    settings: list[dict],
    labels: Mapping[str, pd.DataFrame],
    negatives: Mapping[str, pd.DataFrame],
    train_instances: np.ndarray,
    cats: dict,
    groups: Mapping[str, list[str]],
    params: dict,
    sources: Mapping[str, str] | None,
    inputs: Mapping[str, str] | None = None,
) -> tuple[dict[tuple, _Batch], list[pd.DataFrame]]:
    """`_fold_training_sets` from the labels and negatives tables per language."""
    codes, train_labels, selected = _job_codes(labels, negatives, train_instances)
    return _fold_training_sets(
        fold, settings, codes, train_labels, selected, train_instances, cats, groups, params, sources, inputs
    )


def _fold_training_sets(
    fold: int,
    settings: list[dict],
    codes: _Codes,
    labels: Mapping[str, dict[tuple, dict[str, np.ndarray]]],
    negatives: Mapping[str, dict[tuple, dict[str, np.ndarray]]],
    train_instances: np.ndarray,
    cats: dict,
    groups: Mapping[str, list[str]],
    params: dict,
    sources: Mapping[str, str] | None,
    inputs: Mapping[str, str] | None = None,
) -> tuple[dict[tuple, _Batch], list[pd.DataFrame]]:
    """Training sets of every (setting, concept) of one fold, grouped by input view.

    Concepts are those with training labels in this fold (in sorted order); a
    concept's positives are its label-1 training instances, its negatives the
    selected ones of the setting's strategy.  Masks over the training rows come
    from one (concept x instance) table per setting, in the job's integer
    `codes`.  `labels` and `negatives` are per language, from `_job_codes`;
    `inputs` maps each method to its input (default: the paper's three)."""
    inputs = dict(inputs) if inputs is not None else dict(mth.LOGISTIC)
    batches: dict[tuple, _Batch] = {}
    summary: list[pd.DataFrame] = []
    row_code = codes.instance(np.asarray(train_instances, dtype=object))
    row_instances = np.unique(row_code)  # the instances with training rows
    for s in settings:
        lang, strategy = s["language"], s["negatives"]
        if lang not in labels or lang not in negatives:
            raise InputError(None, f"no labels/negatives given for language '{lang}'")
        lab = labels[lang].get((fold,), _no_rows("concept", "instance", "positive", "mentions"))
        neg = negatives[lang].get((fold, strategy), _no_rows("concept", "instance"))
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
                _src(sources, f"negatives[{lang}]"),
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
            inp = inputs[method]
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
                batches.setdefault(key, _Batch()).add(rows, pos_masks[keep], neg_masks[keep])
    return batches, summary


def train_and_predict(
    *,
    features: pd.DataFrame,
    groups: Mapping[str, int],
    embeddings: Mapping[int, pd.DataFrame | EmbeddingParts],
    images: pd.DataFrame,
    folds: pd.DataFrame,
    labels: Mapping[str, pd.DataFrame],
    negatives: Mapping[str, pd.DataFrame],
    categories: pd.DataFrame,
    train_image_ids: Mapping[int, np.ndarray],
    settings: Sequence[Mapping],
    params: Mapping,
    feature_set: str,
    fraction: float,
    threads: int = 1,
    sources: Mapping[str, str] | None = None,
    return_models: bool = False,
    vae_subset: str | None = None,
    methods: Mapping[str, mth.Method] | None = None,
    seed: int = 0,
) -> tuple[pa.Table | pd.DataFrame, ...]:
    """Train every (setting, fold, concept, method) classifier and score the test fold.

    Returns (predictions, summary): the ``predictions`` artifact as an Arrow
    table (one probability per method, concept and test-fold image: millions of
    rows, written as they are; `udm.core.artifacts.frame_of` makes a frame) and
    one summary row per (language, negatives, fold, concept) with the
    training-set sizes, the category and whether the predefined baseline was
    available and the concept trained at all.
    `sources` maps input names (``features``, ``embeddings[50]``,
    ``negatives[en]``, ...) to file paths for error messages.
    With `return_models`, also the fitted classifiers and their inputs'
    standardization: (predictions, summary, classifiers, standardization), the
    artifacts of `udm.models.saved` (`vae_subset`: the folder of the VAEs the
    embeddings come from, recorded with the UDM classifiers).
    `methods` are the job's methods (`udm.models.methods`; default: the
    paper's three) and `seed` the config's, from which the seed of every
    concept's fit of a seeded method is derived.
    """
    params = check_params(params)
    methods = dict(methods) if methods is not None else mth.from_job_params(None)
    settings = check_settings(settings, methods)
    inputs_of = {name: m.input for name, m in methods.items()}
    columns = feature_columns(features, groups, _src(sources, "features"))
    all_columns = [c for cols in columns.values() for c in cols]
    cats = _category_lookup(categories, _src(sources, "concept_categories"))
    codes, train_labels, selected = _job_codes(labels, negatives, images["instance_id"].astype(str).to_numpy())
    embedding_parts: dict[int, EmbeddingParts] = {}  # split when first needed
    inst_of = dict(zip(images["image_id"].astype(str), images["instance_id"].astype(str)))
    fold_of = dict(zip(folds["instance_id"].astype(str), folds["fold"].astype(int)))
    feat = features.reset_index(drop=True)
    feat_index = image_index(feat, _src(sources, "features"))
    Xall = feat[all_columns].to_numpy(dtype=np.float64)
    col_pos = {c: i for i, c in enumerate(all_columns)}

    scores: list[_Scores] = []
    summaries: list[pd.DataFrame] = []
    fits: list[Fit] = []
    scalings: list[Scaling] = []
    # the job's threads fit several batches at once (`_fit_tasks`), each call's
    # BLAS / LAPACK on one thread: the results do not depend on the thread count
    limits = threadpool_limits(1)
    try:
        for fold in sorted(int(f) for f in train_image_ids):
            train_ids = np.sort(np.asarray(train_image_ids[fold], dtype=str))
            unknown = [i for i in train_ids if i not in inst_of]
            if unknown:
                raise InputError(
                    _src(sources, "images"), f"fold {fold}: training image '{unknown[0]}' is not in the images table"
                )
            train_inst = np.array([inst_of[i] for i in train_ids], dtype=object)
            leaked = [i for i, inst in zip(train_ids, train_inst) if fold_of.get(inst) == fold]
            if leaked:
                raise InputError(None, f"fold {fold}: training image '{leaked[0]}' belongs to the test fold")
            test_ids = np.sort(np.array([i for i, inst in inst_of.items() if fold_of.get(inst) == fold], dtype=str))
            if len(train_ids) == 0 or len(test_ids) == 0:
                raise InputError(None, f"fold {fold}: {len(train_ids)} training and {len(test_ids)} test images")

            batches, summary = _fold_training_sets(
                fold, settings, codes, train_labels, selected, train_inst, cats, columns, params, sources, inputs_of
            )
            summaries.extend(summary)
            if not batches:
                continue
            tr = _rows(feat_index, train_ids, f"fold {fold} training", _src(sources, "features"))
            te = _rows(feat_index, test_ids, f"fold {fold} test", _src(sources, "features"))
            Xtr_all, Xte_all, scaling = feature_view(Xall[tr], Xall[te], fold, all_columns, params)
            scalings.append(scaling)
            tasks: list[_Task] = []  # the fold's solver calls, fitted together below
            for name, view in sorted(batches, key=lambda k: (k[0], str(k[1]))):
                batch, method = batches[(name, view)], methods[name]
                pos, neg = batch.masks()
                if method.input == mth.FEATURES:
                    inputs = {None: (Xtr_all, Xte_all)}
                elif method.input == mth.GROUP:
                    idx = [col_pos[c] for c in group_view(columns, view)]
                    inputs = {None: (Xtr_all[:, idx], Xte_all[:, idx])}
                    view_columns = [all_columns[i] for i in idx]
                else:
                    if view not in embeddings:
                        raise InputError(None, f"no embeddings given for latent_dim {view}")
                    if view not in embedding_parts:
                        given = embeddings[view]
                        embedding_parts[view] = (
                            given if isinstance(given, EmbeddingParts) else EmbeddingParts(given, view)
                        )
                    parts, where = embedding_parts[view], _src(sources, f"embeddings[{view}]")
                    # one UDM classifier per VAE seed, each scored on the same test images
                    inputs = {}
                    for k in parts.seeds:
                        Xtr, Xte, scaling = _embedding_view(parts, fold, view, k, train_ids, test_ids, where, params)
                        inputs[k] = (Xtr, Xte)
                        scalings.append(scaling)
                own = view_columns if method.input == mth.GROUP else None
                for vae_seed, (Xtr, Xte) in inputs.items():
                    tasks.append(_Task(batch.rows, method, view, vae_seed, own, Xtr, Xte, pos, neg, fold))
            for task, (probs, (coef, intercept, states)) in zip(tasks, _fit_tasks(tasks, params, threads, seed)):
                name = task.method.name
                scores.append(_Scores(task.rows, name, task.view, task.vae_seed, fold, test_ids, probs))
                if return_models:
                    n_pos, n_neg = task.pos.sum(axis=1), task.neg.sum(axis=1)
                    fits.append(
                        Fit(
                            task.rows,
                            name,
                            task.view,
                            task.vae_seed,
                            fold,
                            coef,
                            intercept,
                            n_pos,
                            n_neg,
                            task.own,
                            input=task.method.input,
                            states=states,
                        )
                    )
    finally:
        limits.restore_original_limits()

    out = (_predictions_table(scores, feature_set, fraction), _summary_frame(summaries, feature_set, fraction))
    if not return_models:
        return out
    classifiers = classifier_frame(
        fits, feature_set=feature_set, fraction=fraction, categories=cats, vae_subset=vae_subset
    )
    return (*out, classifiers, standardization_frame(scalings, feature_set=feature_set, fraction=fraction))


def _predictions_table(scores: list[_Scores], feature_set: str, fraction: float) -> pa.Table:
    """The ``predictions`` artifact as an Arrow table in its row order, built in
    that order: the classifiers sorted by their key, each followed by its test
    images (sorted), is the order of sorting every row by the artifact's keys
    (the image is the last key), at the cost of sorting the classifiers only.
    Each classifier's key is repeated over its images by one Arrow take from
    the small table of sorted classifiers: no multi-million-row frame is built
    and converted."""
    if not scores:
        empty = pd.DataFrame({c: [] for c in PREDICTION_COLUMNS if c not in ("features", "fraction")})
        out = pd.DataFrame(
            {
                **classifier_keys(empty, feature_set, fraction),
                "image_id": empty["image_id"].astype("str"),
                "probability": empty["probability"].astype("float32"),
            }
        )
        return _arrow(order_table(out, "predictions"))
    keys = pd.DataFrame(classifier_keys(_classifier_rows(scores), feature_set, fraction))
    order = keys.sort_values(CLASSIFIER_KEYS, kind="mergesort", na_position="first").index.to_numpy()
    K = np.array([len(s.rows) for s in scores])
    n_test = np.array([len(s.test_ids) for s in scores])
    block = np.repeat(np.arange(len(scores)), K)  # each classifier's solver call
    row = np.arange(K.sum()) - np.repeat(np.cumsum(K) - K, K)  # and its row in that call's probabilities
    length = n_test[block][order]
    prob_start = (np.cumsum(K * n_test) - K * n_test)[block] + row * n_test[block]
    id_start = (np.cumsum(n_test) - n_test)[block]
    sorted_keys = _arrow(keys.take(order).reset_index(drop=True))
    out = sorted_keys.take(np.repeat(np.arange(len(order)), length))
    test_ids = pa.Array.from_pandas(pd.Series(np.concatenate([s.test_ids for s in scores]), dtype="str"))
    out = out.append_column("image_id", test_ids.take(_ranges(id_start[order], length)))
    probabilities = np.concatenate([s.probs.reshape(-1) for s in scores])
    out = out.append_column(
        "probability", pa.array(probabilities[_ranges(prob_start[order], length)].astype("float32"))
    )
    return out.select(list(PREDICTION_COLUMNS))


def _arrow(frame: pd.DataFrame) -> pa.Table:
    """`frame` as Arrow with the types `write_table` gives it, without pandas
    metadata (tables built from several frames must share one schema)."""
    return pa.Table.from_pandas(frame, preserve_index=False).replace_schema_metadata(None)


def _classifier_rows(scores: list[_Scores]) -> pd.DataFrame:
    """One row per classifier of `scores`: its key columns, untyped."""

    def each(value) -> np.ndarray:
        return np.array([value(s) for s in scores for _ in s.rows], dtype=object)

    rows = np.array([r for s in scores for r in s.rows], dtype=object).reshape(-1, 3)
    return pd.DataFrame(
        {
            "language": rows[:, 0],
            "negatives": rows[:, 1],
            "fold": each(lambda s: s.fold).astype(int),
            "concept": rows[:, 2],
            "method": each(lambda s: s.method),
            # the embedding's methods: one classifier per latent size and VAE seed
            "latent_dim": each(lambda s: s.view if s.vae_seed is not None else None),
            "vae_seed": each(lambda s: s.vae_seed),
        }
    )


def _ranges(starts: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """The ranges [start, start + length) one after another, as one index array."""
    ends = np.cumsum(lengths)
    return np.repeat(starts - (ends - lengths), lengths) + np.arange(ends[-1] if len(ends) else 0)


def _summary_frame(parts: list[pd.DataFrame], feature_set: str, fraction: float) -> pd.DataFrame:
    """The ``classifier_summary`` artifact of `_fold_training_sets`' summary parts."""
    columns = [c for c in SUMMARY_COLUMNS if c not in ("features", "fraction")]
    df = pd.concat(parts, ignore_index=True)[columns] if parts else pd.DataFrame(columns=columns)
    df["features"] = pd.Series([feature_set] * len(df), dtype="str")
    df["fraction"] = np.full(len(df), float(fraction))
    df = df.astype(
        {
            "language": "str",
            "negatives": "str",
            "concept": "str",
            "category": "str",
            "fold": "int16",
            "n_train_pos": "int32",
            "n_train_neg": "int32",
            "n_pos_instances": "int32",
            "n_train_mentions": "int32",
            "predefined_available": "bool",
            "trained": "bool",
        }
    )
    return df[list(SUMMARY_COLUMNS)].sort_values(list(SUMMARY_KEYS), kind="mergesort").reset_index(drop=True)


def concat_predictions(tables: Sequence[pa.Table]) -> pa.Table:
    """`train_and_predict` predictions of several runs (training fractions) as
    one Arrow table in the artifact's row order, without sorting millions of
    rows or copying them: each table is in that order, so it is runs of one
    (language, features, negatives, fraction), which only need ordering among
    themselves, and Arrow concatenates slices without copying.  A run key found
    in two tables would leave the result unsorted; `write_table` sorts anyway."""
    setting = PREDICTION_KEYS[: PREDICTION_KEYS.index("fraction") + 1]
    runs = [(key, part) for table in tables for key, part in _runs_of(table, setting)]
    if not runs:
        return pa.concat_tables(tables) if tables else pa.table({})
    return pa.concat_tables([part for _, part in sorted(runs, key=lambda run: run[0])])


def _runs_of(table: pa.Table, columns: Sequence[str]) -> list[tuple[tuple, pa.Table]]:
    """The runs of consecutive rows with equal `columns` in `table`, each with those values."""
    n = table.num_rows
    bounds = [*np.flatnonzero(run_starts(table, columns)).tolist(), n]
    return [
        (tuple(table.column(c)[a].as_py() for c in columns), table.slice(a, b - a))
        for a, b in zip(bounds[:-1], bounds[1:])
    ]
