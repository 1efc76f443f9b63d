"""Saved word classifiers: the ``classifiers`` and ``standardization`` artifacts,
and scoring new rows with them.

A classifier row holds what one fitted logistic regression needs besides its
inputs: its key (language, features, negatives, fraction, fold, concept,
method, latent_dim, vae_seed), the category, for ``predefined`` the feature
``group`` of its category and the ``columns`` of it that it reads, the
training-set sizes, ``coef`` (float64 list, one per
input column: float32 would move a probability by up to ~1e-6) and ``intercept``.  Its inputs are standardized with the
``standardization`` row of the same (features, fraction, fold, input,
latent_dim, vae_seed), where ``input`` is ``features`` for ``lr`` and
``predefined`` (all feature columns; ``predefined`` uses its group's columns
of them) and ``embedding`` for ``udm`` (the VAE's [mu, sigma], or mu, of one
latent size and seed; the VAE itself is the pretraining job's state, keyed
(fold, latent_dim, vae_seed), under ``models/vae/<features>/<vae_subset>/``, or
``models/vae/fold<k>/<features>/<vae_subset>/`` with ``scale_out.fold_jobs``).
The standardization's mean and scale are float64 and ``columns`` names the
input columns in the order ``coef`` uses them.

`score` reproduces the pipeline's probabilities: (x - mean) / scale rounded to
float32 (as `udm.models.standardize.Standardizer` does), then the logistic
function of coef . x + intercept in float64.

A method that is no logistic regression (svm, mlp, a plug-in: see
`udm.models.methods.interface`) has an empty ``coef`` and a NaN ``intercept``; its model
is the bytes of its ``save`` in an extra column ``state`` (present only when
such a classifier is), and `score` loads it with the method's ``load``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from udm.core.artifacts import order_table
from udm.core.errors import InputError

FEATURES_INPUT = "features"
EMBEDDING_INPUT = "embedding"


@dataclass
class Fit:
    """One solver call: K classifiers (one per `rows` entry) on one input view."""

    rows: Sequence[tuple[str, str, str]]  # (language, negatives, concept)
    method: str
    group: str | None  # the group method's (predefined) feature group spec, e.g. "color" or "color[0:3]"
    latent_dim: int | None  # an embedding method's (udm) latent size
    vae_seed: int | None
    fold: int
    coef: np.ndarray  # K x d
    intercept: np.ndarray  # K
    n_pos: np.ndarray  # K
    n_neg: np.ndarray  # K
    columns: Sequence[str] | None = None  # predefined: the input columns it reads
    input: str = ""  # the method's input (udm.models.methods.interface.INPUTS); "" - from the paper's method name
    states: Sequence[bytes] | None = None  # K saved models of a method that is no logistic regression

    @property
    def embedded(self) -> bool:
        return (self.input or input_of(self.method)) == EMBEDDING_INPUT


@dataclass
class Scaling:
    """The standardization of one input view of one fold."""

    fold: int
    input: str
    latent_dim: int | None
    vae_seed: int | None
    columns: Sequence[str]
    mean: np.ndarray
    scale: np.ndarray


def classifier_keys(df: pd.DataFrame, feature_set: str, fraction: float) -> dict[str, object]:
    """The typed key columns that identify a classifier (predictions and saved
    classifiers share them): setting, fold, concept, method, latent size, VAE seed."""
    return {
        "language": df["language"].astype("str"),
        "features": pd.Series([feature_set] * len(df), dtype="str"),
        "negatives": df["negatives"].astype("str"),
        "fraction": np.full(len(df), float(fraction)),
        "fold": df["fold"].astype("int16"),
        "concept": df["concept"].astype("str"),
        "method": df["method"].astype("str"),
        "latent_dim": pd.array(df["latent_dim"], dtype="Int16"),
        "vae_seed": pd.array(df["vae_seed"], dtype="Int16"),
    }


def input_of(method: str) -> str:
    """The standardization input of a paper's method (others: `Fit.input`)."""
    return EMBEDDING_INPUT if method == "udm" else FEATURES_INPUT


def _row_input(latent_dim) -> str:
    """A saved classifier's standardization input: an embedding's classifiers
    have a latent size, every other one reads the features."""
    return FEATURES_INPUT if latent_dim is None or pd.isna(latent_dim) else EMBEDDING_INPUT


def classifier_frame(
    fits: Sequence[Fit],
    *,
    feature_set: str,
    fraction: float,
    categories: Mapping[tuple[str, str], str],
    vae_subset: str | None,
) -> pd.DataFrame:
    """The ``classifiers`` artifact rows of `fits` (`categories` maps
    (language, concept) to its category; `vae_subset` is the folder of the VAEs
    the UDM classifiers read)."""
    # one column per field over all fits (a frame per fit costs more than its rows)
    df = _fit_columns(fits, categories, vae_subset) if fits else _empty_classifiers()
    out = pd.DataFrame(
        {
            **classifier_keys(df, feature_set, fraction),
            "category": df["category"].astype("object"),
            "group": df["group"].astype("object"),
            "columns": df["columns"],
            "vae_subset": df["vae_subset"].astype("object"),
            "n_train_pos": df["n_train_pos"].astype("int32"),
            "n_train_neg": df["n_train_neg"].astype("int32"),
            "intercept": df["intercept"].astype("float64"),
            "coef": df["coef"],
        }
    )
    if df["state"].notna().any():  # only with a method that is no logistic regression
        out["state"] = df["state"]
    return order_table(out, "classifiers")


def _fit_columns(fits: Sequence[Fit], categories: Mapping[tuple[str, str], str], vae_subset) -> pd.DataFrame:
    """The untyped ``classifiers`` columns of `fits`, a row per classifier in fit order."""
    K = np.array([len(fit.rows) for fit in fits])
    rows = np.array([r for fit in fits for r in fit.rows], dtype=object).reshape(-1, 3)

    def per_fit(value) -> np.ndarray:
        values = np.empty(len(fits), dtype=object)  # one by one: numpy would unpack lists
        for i, fit in enumerate(fits):
            values[i] = value(fit)
        return np.repeat(values, K)

    udm = per_fit(lambda fit: fit.embedded).astype(bool)
    return pd.DataFrame(
        {
            "language": rows[:, 0],
            "negatives": rows[:, 1],
            "fold": np.repeat([fit.fold for fit in fits], K),
            "concept": rows[:, 2],
            "method": per_fit(lambda fit: fit.method),
            "latent_dim": per_fit(lambda fit: fit.latent_dim if fit.embedded else None),
            "vae_seed": per_fit(lambda fit: fit.vae_seed if fit.embedded else None),
            "category": [categories.get((str(r[0]), str(r[2]))) for r in rows],
            "group": per_fit(lambda fit: fit.group if fit.columns is not None else None),
            "columns": per_fit(lambda fit: list(fit.columns) if fit.columns is not None else None),
            "vae_subset": np.where(udm, vae_subset, None),
            "n_train_pos": np.concatenate([np.asarray(fit.n_pos) for fit in fits]),
            "n_train_neg": np.concatenate([np.asarray(fit.n_neg) for fit in fits]),
            "intercept": np.concatenate([np.asarray(fit.intercept, dtype=np.float64) for fit in fits]),
            "coef": [row for fit in fits for row in np.asarray(fit.coef, dtype=np.float64)],
            "state": [state for fit in fits for state in (fit.states or [None] * len(fit.rows))],
        }
    )


def _empty_classifiers() -> pd.DataFrame:
    names = ["language", "negatives", "fold", "concept", "method", "latent_dim", "vae_seed", "category", "group"]
    out = pd.DataFrame({c: pd.Series([], dtype=object) for c in [*names, "columns", "vae_subset", "coef", "state"]})
    for c in ("n_train_pos", "n_train_neg", "intercept"):
        out[c] = pd.Series([], dtype="float64")
    return out


def standardization_frame(scalings: Sequence[Scaling], *, feature_set: str, fraction: float) -> pd.DataFrame:
    """The ``standardization`` artifact rows (one per fold and input view)."""
    seen: dict[tuple, Scaling] = {}
    for s in scalings:
        seen.setdefault((s.fold, s.input, s.latent_dim, s.vae_seed), s)
    values = list(seen.values())
    out = pd.DataFrame(
        {
            "features": pd.Series([feature_set] * len(values), dtype="str"),
            "fraction": np.full(len(values), float(fraction)),
            "fold": pd.Series([s.fold for s in values], dtype="int16"),
            "input": pd.Series([s.input for s in values], dtype="str"),
            "latent_dim": pd.array([s.latent_dim for s in values], dtype="Int16"),
            "vae_seed": pd.array([s.vae_seed for s in values], dtype="Int16"),
            "columns": [list(map(str, s.columns)) for s in values],
            "mean": [np.asarray(s.mean, dtype=np.float64) for s in values],
            "scale": [np.asarray(s.scale, dtype=np.float64) for s in values],
        }
    )
    return order_table(out, "standardization")


def identity_scaling(fold: int, input: str, latent_dim, vae_seed, columns: Sequence[str]) -> Scaling:
    n = len(columns)
    return Scaling(fold, input, latent_dim, vae_seed, list(columns), np.zeros(n), np.ones(n))


def standardize(X: np.ndarray, mean: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """What `Standardizer.transform` computes (float32 result), as float64."""
    z = (np.asarray(X, dtype=np.float64) - np.asarray(mean, dtype=np.float64)) / np.asarray(scale, dtype=np.float64)
    return z.astype(np.float32).astype(np.float64)


def logistic(X: np.ndarray, coef: np.ndarray, intercept: np.ndarray) -> np.ndarray:
    """P(y = 1), K x N (the formula of `udm.models.solvers.logistic.predict_proba`,
    without loading the compiled solver)."""
    m = np.asarray(coef, dtype=np.float64) @ np.asarray(X, dtype=np.float64).T
    m += np.asarray(intercept, dtype=np.float64)[:, None]
    with np.errstate(over="ignore"):
        return 1.0 / (1.0 + np.exp(-m))


def _key(value) -> object:
    return None if value is None or pd.isna(value) else int(value)


def score(
    classifiers: pd.DataFrame,
    standardization: pd.DataFrame,
    inputs: Mapping[tuple, tuple[Sequence[str], np.ndarray]],
    source: str = "classifiers",
    methods: Mapping | None = None,
) -> np.ndarray:
    """Probabilities (len(classifiers) x N) of every classifier row on N rows.

    A row with a saved ``state`` is scored by its method's model: `methods`
    maps the method's name to its `udm.models.methods.interface.Method`.

    `inputs` maps (input, latent_dim, vae_seed) - (``"features"``, None, None)
    or (``"embedding"``, L, k) - to (column names, N x n_columns matrix) of the
    rows to score, raw (not standardized). Every classifier must have its
    standardization row, and every input the standardization's columns."""
    scalers = {
        (int(r.fold), str(r.input), _key(r.latent_dim), _key(r.vae_seed)): r
        for r in standardization.itertuples(index=False)
    }
    n_rows = {X.shape[0] for _, X in inputs.values()}
    if len(n_rows) > 1:
        raise ValueError(f"inputs have different numbers of rows: {sorted(n_rows)}")
    N = n_rows.pop() if n_rows else 0
    out = np.full((len(classifiers), N), np.nan)
    keys = pd.DataFrame(
        {
            "fold": classifiers["fold"].astype(int).to_numpy(),
            "input": [_row_input(v) for v in classifiers["latent_dim"]],
            "latent_dim": [_key(v) for v in classifiers["latent_dim"]],
            "vae_seed": [_key(v) for v in classifiers["vae_seed"]],
            # predefined: the subset of the input's columns it reads
            "columns": ["" if c is None else "\x1f".join(map(str, c)) for c in classifiers["columns"]],
            # saved as a model, not as coefficients (udm.models.methods.interface)
            "saved": classifiers["state"].notna().to_numpy() if "state" in classifiers else False,
        }
    )
    for (fold, inp, latent, seed, subset, saved), rows in keys.groupby(
        ["fold", "input", "latent_dim", "vae_seed", "columns", "saved"], dropna=False, sort=False
    ):
        latent, seed = _key(latent), _key(seed)
        scaler = scalers.get((int(fold), inp, latent, seed))
        if scaler is None:
            raise InputError(
                source,
                f"no standardization for fold {fold}, input {inp}, latent_dim {latent}, vae_seed {seed}",
            )
        if (inp, latent, seed) not in inputs:
            raise InputError(source, f"no input rows given for {inp} (latent_dim {latent}, vae_seed {seed})")
        names, X = inputs[(inp, latent, seed)]
        columns = list(scaler.columns)
        pos = pd.Index(list(names)).get_indexer(columns)
        if (pos < 0).any():
            raise InputError(source, f"input {inp} lacks column {columns[int(np.flatnonzero(pos < 0)[0])]!r}")
        Z = standardize(np.asarray(X)[:, pos], scaler.mean, scaler.scale)
        if subset:
            wanted = pd.Index(columns).get_indexer(subset.split("\x1f"))
            if (wanted < 0).any():
                raise InputError(source, f"a classifier reads columns that its standardization (fold {fold}) lacks")
            Z = Z[:, wanted]
        idx = rows.index.to_numpy()
        if saved:
            out[idx] = _score_states(classifiers.iloc[idx], Z, methods or {}, source)
            continue
        coef = np.stack([np.asarray(c, dtype=np.float64) for c in classifiers["coef"].iloc[idx]])
        if coef.shape[1] != Z.shape[1]:
            raise InputError(source, f"classifiers of {inp} have {coef.shape[1]} coefficients for {Z.shape[1]} columns")
        out[idx] = logistic(Z, coef, classifiers["intercept"].iloc[idx].to_numpy(dtype=np.float64))
    return out


def _score_states(classifiers: pd.DataFrame, Z: np.ndarray, methods: Mapping, source: str) -> np.ndarray:
    """Probabilities of classifiers saved as their method's model (`state`)."""
    out = np.empty((len(classifiers), len(Z)))
    for i, row in enumerate(classifiers.itertuples(index=False)):
        method = methods.get(row.method)
        if method is None or row.state is None:
            raise InputError(
                source,
                f"classifier of method '{row.method}' (concept '{row.concept}') needs its method "
                f"(config key 'methods.{row.method}') and its saved model",
            )
        where = f"concept '{row.concept}' ({row.language}, {row.negatives} negatives), fold {row.fold}"
        out[i] = method.predict(method.load(row.state), Z, where)
    return out
