"""The inputs a method reads, per fold: the feature columns (all, or one
category's group) and the VAE embedding of one latent size and seed,
standardized with the training rows' statistics; and where each image is."""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from udm.core.errors import InputError
from udm.models.standardize import Standardizer
from udm.models.training.saved import EMBEDDING_INPUT, FEATURES_INPUT, Scaling, identity_scaling


def source_name(sources: Mapping[str, str] | None, name: str) -> str:
    return (sources or {}).get(name, name)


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
    """`table.image_id` as an index, for `positions_of`; every id must be there once."""
    index = pd.Index(table["image_id"].astype(str))
    if not index.is_unique:
        dup = index[index.duplicated()][0]
        raise InputError(source, f"image_id '{dup}' appears more than once")
    return index


def positions_of(table: pd.DataFrame | pd.Index, ids: np.ndarray, what: str, source: str) -> np.ndarray:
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
        self._positions = positions_by(keys)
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


def positions_by(keys: Mapping[str, np.ndarray]) -> dict[tuple, np.ndarray]:
    """Row positions (in table order) of every combination of the key columns' values."""
    groups = pd.DataFrame(keys).groupby(list(keys), sort=False).indices
    return {k if isinstance(k, tuple) else (k,): pos for k, pos in groups.items()}


def embedding_view(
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
    te = positions_of(index, test_ids, f"fold {fold} test", source)
    if "train" in rows and rows["train"].to_numpy(dtype=bool)[te].any():
        bad = test_ids[rows["train"].to_numpy(dtype=bool)[te]][0]
        raise InputError(source, f"fold {fold}: test image '{bad}' is marked as a VAE training image")
    tr = positions_of(index, train_ids, f"fold {fold} training", source)
    names = mu + sigma if params["embedding"] == "mu_sigma" else mu
    Z = rows[names].to_numpy(dtype=np.float64)
    if not params["standardize_embedding"]:
        return Z[tr], Z[te], identity_scaling(fold, EMBEDDING_INPUT, latent_dim, vae_seed, names)
    Ztr, Zte, scaler = _standardized(Z[tr], Z[te])
    return Ztr, Zte, Scaling(fold, EMBEDDING_INPUT, latent_dim, vae_seed, names, scaler.mean_, scaler.scale_)


def category_lookup(categories: pd.DataFrame, source: str) -> dict[tuple[str, str], str]:
    cats = categories.dropna(subset=["category"])
    keys = list(zip(cats["language"].astype(str), cats["token"].astype(str)))
    if len(set(keys)) != len(keys):
        dup = pd.Series(keys)[pd.Series(keys).duplicated()].iloc[0]
        raise InputError(source, f"token '{dup[1]}' ({dup[0]}) has more than one category")
    return dict(zip(keys, cats["category"].astype(str)))
