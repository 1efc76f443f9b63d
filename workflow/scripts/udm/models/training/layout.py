"""The Arrow layout of a training job's results: the ``predictions`` and
``classifier_summary`` artifacts, built in their row order."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pyarrow as pa

from udm.core.artifacts import SCHEMAS, order_table, run_starts
from udm.models.training.saved import classifier_keys

# the classifier_summary artifact's columns and keys (udm.core.artifacts.SCHEMAS)
SUMMARY_COLUMNS, SUMMARY_KEYS = SCHEMAS["classifier_summary"]
PREDICTION_COLUMNS, PREDICTION_KEYS = SCHEMAS["predictions"]
# a classifier's key: a prediction's, without the image
CLASSIFIER_KEYS = [k for k in PREDICTION_KEYS if k != "image_id"]


@dataclass
class Scores:
    """One solver call's probabilities: its K classifiers on its fold's test images."""

    rows: list[tuple]  # (language, negatives, concept)
    method: str
    latent_dim: int | None  # an embedding method's latent size
    vae_seed: int | None
    fold: int
    test_ids: np.ndarray  # sorted
    probs: np.ndarray  # K x n_test


def predictions_table(scores: list[Scores], feature_set: str, fraction: float) -> pa.Table:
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


def _classifier_rows(scores: list[Scores]) -> pd.DataFrame:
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
            "latent_dim": each(lambda s: s.latent_dim if s.vae_seed is not None else None),
            "vae_seed": each(lambda s: s.vae_seed),
        }
    )


def _ranges(starts: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """The ranges [start, start + length) one after another, as one index array."""
    ends = np.cumsum(lengths)
    return np.repeat(starts - (ends - lengths), lengths) + np.arange(ends[-1] if len(ends) else 0)


def summary_frame(parts: list[pd.DataFrame], feature_set: str, fraction: float) -> pd.DataFrame:
    """The ``classifier_summary`` artifact of `fold_training_sets`' summary parts."""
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
    runs = [(key, part) for table in tables for key, part in runs_of(table, setting)]
    if not runs:
        return pa.concat_tables(tables) if tables else pa.table({})
    return pa.concat_tables([part for _, part in sorted(runs, key=lambda run: run[0])])


def runs_of(table: pa.Table, columns: Sequence[str]) -> list[tuple[tuple, pa.Table]]:
    """The runs of consecutive rows with equal `columns` in `table`, each with those values."""
    n = table.num_rows
    bounds = [*np.flatnonzero(run_starts(table, columns)).tolist(), n]
    return [
        (tuple(table.column(c)[a].as_py() for c in columns), table.slice(a, b - a))
        for a, b in zip(bounds[:-1], bounds[1:])
    ]
