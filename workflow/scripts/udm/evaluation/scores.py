"""Score arithmetic the statistics and the tables share: choosing rows of the
per-concept scores, averaging them over folds, and a method's label."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd


def method_label(method: str, latent_dim) -> str:
    """'udm-50' for UDM (and any method on the embedding), the method name for the others."""
    return f"{method}-{int(latent_dim)}" if latent_dim is not None and not pd.isna(latent_dim) else str(method)


def select(scores: pd.DataFrame, **filters) -> pd.DataFrame:
    """Rows whose column equals the value, or is in the list; None matches NA;
    float columns compare at 6 decimals."""
    mask = np.ones(len(scores), dtype=bool)
    for column, value in filters.items():
        if value is None:
            mask &= scores[column].isna().to_numpy()
            continue
        values = list(value) if isinstance(value, (list, tuple, set, np.ndarray)) else [value]
        want_na = any(v is None for v in values)
        values = [v for v in values if v is not None]
        col = scores[column]
        if pd.api.types.is_float_dtype(col):  # fractions: 0.1 from YAML vs 0.1 from Parquet
            col, values = col.round(6), [round(float(v), 6) for v in values]
        hit = col.isin(values).fillna(False).to_numpy(dtype=bool)
        if want_na:
            hit |= scores[column].isna().to_numpy()
        mask &= hit
    return scores[mask]


def concept_scores(scores: pd.DataFrame, by: Sequence[str] = ()) -> pd.DataFrame:
    """One row per (by..., method, latent_dim, concept): F1 averaged over folds,
    counts summed, training-side facts averaged over folds."""
    keys = list(by) + ["method", "latent_dim", "concept"]
    agg = {
        "f1": ("f1", "mean"),
        "n_folds": ("fold", "nunique"),
        "tp": ("tp", "sum"),
        "fp": ("fp", "sum"),
        "fn": ("fn", "sum"),
    }
    if "category" not in keys:
        agg["category"] = ("category", "first")
    for extra in ("n_train_pos", "n_train_neg", "n_train_mentions", "n_pos_instances"):
        if extra in scores.columns:
            agg[extra] = (extra, "mean")
    if scores.empty:
        return pd.DataFrame(columns=keys + list(agg))
    return scores.groupby(keys, dropna=False, sort=True).agg(**agg).reset_index()
