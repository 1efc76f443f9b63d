"""The pretraining job: `n_seeds` VAEs per (fold, latent size), each fit on the
training images it is given (every training-fold image under the paper's
protocol), and the embedding Z = [mu, sigma] of every image by each.

Nothing from a test fold reaches training: the standardizer and the VAE see the
training rows only (in image_id order, so the batch order cannot depend on test
rows either); test images are only embedded with the finished model.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd
import torch

from udm.core.artifacts import atomic_write
from udm.core.errors import InputError
from udm.core.seeds import derive_seed
from udm.core.workers import UnitMap, in_process
from udm.models.embedding.vae import VAE, check_vae_params, embed, fit_vae
from udm.models.standardize import Standardizer

ID_COLUMNS = ("image_id", "instance_id")

# the VAE's settings (defaults and ranges: config schema, vae)
PARAM_KEYS = ("hidden_units", "epochs", "batch_size", "learning_rate", "weight_decay")
# config keys of the vae section that say which VAEs to train, not how
PLAN_KEYS = ("pretrain_on", "n_seeds")
# every VAE trains on one torch thread, whatever the job's cores (which go to
# worker processes instead): a float sum's result depends on how it is split
VAE_THREADS = 1


def vae_params(params: Mapping[str, object]) -> dict[str, object]:
    """The VAE settings of the validated config, checked: exactly `PARAM_KEYS`
    (a missing or misspelt key would otherwise train with something unintended)."""
    params = {k: v for k, v in params.items() if k not in PLAN_KEYS}
    if sorted(params) != sorted(PARAM_KEYS):
        raise InputError(None, f"vae parameters {sorted(params)}; expected exactly {sorted(PARAM_KEYS)}")
    out = dict(params)
    check_vae_params(latent_dim=1, **out)
    return out


def feature_matrix(features: pd.DataFrame, source: str = "features") -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(image ids sorted, X float32 in that order, feature column names).
    Every column except the id columns is a feature."""
    missing = [c for c in ID_COLUMNS if c not in features.columns]
    if missing:
        raise InputError(source, f"missing id column(s) {missing}")
    columns = [c for c in features.columns if c not in ID_COLUMNS]
    if not columns:
        raise InputError(source, "no feature columns")
    bad = [
        c for c in columns if not pd.api.types.is_numeric_dtype(features[c]) or pd.api.types.is_bool_dtype(features[c])
    ]
    if bad:
        raise InputError(source, f"non-numeric feature column(s) {bad[:5]}")
    table = features.sort_values("image_id", kind="mergesort").reset_index(drop=True)
    duplicated = table["image_id"].duplicated()
    if duplicated.any():
        raise InputError(
            source,
            f"duplicate image_id {table['image_id'][duplicated].iloc[0]!r}",
            where=f"row {int(np.flatnonzero(duplicated)[0])}",
        )
    X = table[columns].to_numpy(dtype=np.float32)
    finite = np.isfinite(X)
    if not finite.all():
        row, col = np.argwhere(~finite)[0]
        raise InputError(
            source, f"non-finite value in column {columns[col]!r}", where=f"image {table['image_id'][row]}"
        )
    return table["image_id"].astype(str).to_numpy(), X, columns


def _training_mask(image_ids: np.ndarray, train_ids: np.ndarray, fold: int, source: str) -> np.ndarray:
    train_ids = np.asarray(train_ids).astype(str)
    unknown = np.setdiff1d(train_ids, image_ids)
    if unknown.size:
        raise InputError(
            source,
            f"fold {fold}: {unknown.size} training image id(s) not in the feature table, e.g. {unknown[:3].tolist()}",
        )
    mask = np.isin(image_ids, train_ids)
    if not mask.any():
        raise InputError(source, f"fold {fold}: no training images")
    return mask


def embedding_frame(
    fold: int, latent_dim: int, vae_seed: int, image_ids: np.ndarray, train: np.ndarray, Z: np.ndarray
) -> pd.DataFrame:
    """Rows of the 'embeddings' artifact for one (fold, latent size, VAE seed)."""
    n = len(image_ids)
    data: dict[str, object] = {
        "fold": np.full(n, fold, dtype=np.int16),
        "latent_dim": np.full(n, latent_dim, dtype=np.int16),
        "vae_seed": np.full(n, vae_seed, dtype=np.int16),
        "image_id": pd.array(image_ids, dtype="str"),
        "train": np.asarray(train, dtype=bool),
    }
    for i in range(latent_dim):
        data[f"mu__{i}"] = Z[:, i]
    for i in range(latent_dim):
        data[f"sigma__{i}"] = Z[:, latent_dim + i]
    return pd.DataFrame(data)


def loss_frame(fold: int, latent_dim: int, vae_seed: int, losses: list[float]) -> pd.DataFrame:
    """Rows of the 'vae_loss' artifact: mean per-example loss of each epoch (from 1)."""
    n = len(losses)
    return pd.DataFrame(
        {
            "fold": np.full(n, fold, dtype=np.int16),
            "latent_dim": np.full(n, latent_dim, dtype=np.int16),
            "vae_seed": np.full(n, vae_seed, dtype=np.int16),
            "epoch": np.arange(1, n + 1, dtype=np.int32),
            "loss": np.asarray(losses, dtype=np.float64),
        }
    )


@dataclass(frozen=True)
class VAEUnit:
    """One VAE to train: its fold's images (standardized with the training rows'
    statistics), which of them train it, and its seed."""

    fold: int
    latent_dim: int
    vae_seed: int
    torch_seed: int
    label: str
    X: np.ndarray
    train: np.ndarray
    settings: Mapping[str, object]


@dataclass(frozen=True)
class TrainedVAE:
    """A `VAEUnit`'s result: the weights as arrays (they pickle from a worker
    process without torch's shared-memory tensors), the loss of each epoch and
    the embedding Z of every image."""

    weights: dict[str, np.ndarray]
    losses: list[float]
    Z: np.ndarray


def fit_and_embed(unit: VAEUnit) -> TrainedVAE:
    """Train one VAE on its training rows and embed every image."""
    model, losses = fit_vae(
        unit.X[unit.train],
        latent_dim=unit.latent_dim,
        seed=unit.torch_seed,
        threads=VAE_THREADS,
        label=unit.label,
        **unit.settings,
    )
    weights = {name: v.detach().numpy().copy() for name, v in model.state_dict().items()}
    return TrainedVAE(weights, losses, embed(model, unit.X))


def vae_seed(seed: int, fold: int, latent: int, k: int) -> int:
    """The torch seed of the k-th VAE of (fold, latent size); seed 0 keeps the
    single-VAE derivation, so n_seeds=1 is the old run."""
    return derive_seed(seed, "vae", fold, latent) if k == 0 else derive_seed(seed, "vae", fold, latent, k)


def pretrain_fold_vaes(
    features: pd.DataFrame,
    train_image_ids: Mapping[int, np.ndarray],
    *,
    latent_dims: list[int],
    params: Mapping[str, object],
    seed: int,
    n_seeds: int = 1,
    source: str = "features",
    map_units: UnitMap = in_process,
) -> tuple[dict[int, pd.DataFrame], pd.DataFrame, dict]:
    """Fit `n_seeds` independently seeded VAEs per (fold, latent size) and embed
    every image with each (VAE training is noisy: the seeds show how much).

    Returns ({latent_dim: embeddings table over all folds and seeds}, per-epoch
    losses, {(fold, latent_dim, vae_seed): {"model": state_dict, "mean", "scale",
    ...}} for torch.save). `source` names the feature table in error messages.
    The VAEs are trained through `map_units` (`udm.core.workers.unit_map`: in
    this process, or over worker processes with the same results).
    """
    settings = vae_params(params)
    if not latent_dims:
        raise ValueError("latent_dims must name at least one latent size")
    if not train_image_ids:
        raise ValueError("train_image_ids must name at least one fold")
    for latent in latent_dims:
        check_vae_params(latent_dim=latent)
    image_ids, X, columns = feature_matrix(features, source)
    units, scalers = _vae_units(image_ids, X, train_image_ids, latent_dims, settings, seed, n_seeds, source)
    trained = map_units(fit_and_embed, units)
    embeddings: dict[int, list[pd.DataFrame]] = {int(L): [] for L in latent_dims}
    losses: list[pd.DataFrame] = []
    states: dict[tuple[int, int, int], dict] = {}
    for unit, result in zip(units, trained):
        fold, latent, k = unit.fold, unit.latent_dim, unit.vae_seed
        embeddings[latent].append(embedding_frame(fold, latent, k, image_ids, unit.train, result.Z))
        losses.append(loss_frame(fold, latent, k, result.losses))
        scaler = scalers[fold]
        states[(fold, latent, k)] = {
            "model": {name: torch.from_numpy(w) for name, w in result.weights.items()},
            "mean": torch.from_numpy(scaler.mean_.copy()),
            "scale": torch.from_numpy(scaler.scale_.copy()),
            "feature_columns": list(columns),
            "n_features": len(columns),
            "latent_dim": latent,
            "hidden_units": int(settings["hidden_units"]),
            "seed": unit.torch_seed,
        }
    tables = {L: pd.concat(frames, ignore_index=True) for L, frames in embeddings.items()}
    return tables, pd.concat(losses, ignore_index=True), states


def _vae_units(
    image_ids: np.ndarray,
    X: np.ndarray,
    train_image_ids: Mapping[int, np.ndarray],
    latent_dims: list[int],
    settings: Mapping[str, object],
    seed: int,
    n_seeds: int,
    source: str,
) -> tuple[list[VAEUnit], dict[int, Standardizer]]:
    """Every VAE of the job in training order (fold, latent size, seed), and each
    fold's standardizer. Every fold's training ids are checked here, before any
    VAE is trained."""
    n_vaes = len(train_image_ids) * len(latent_dims) * n_seeds
    units: list[VAEUnit] = []
    scalers: dict[int, Standardizer] = {}
    for fold in sorted(int(k) for k in train_image_ids):
        train = _training_mask(image_ids, train_image_ids[fold], fold, source)
        scalers[fold] = Standardizer().fit(X[train])
        Xs = scalers[fold].transform(X)
        for latent in (int(L) for L in latent_dims):
            for k in range(n_seeds):
                number = len(units) + 1
                label = f"VAE {number} of {n_vaes} (fold {fold}, latent {latent}, seed {k}, {int(train.sum())} images)"
                units.append(VAEUnit(fold, latent, k, vae_seed(seed, fold, latent, k), label, Xs, train, settings))
    return units, scalers


def save_vae_states(states: Mapping, path: str | os.PathLike) -> None:
    """Write VAE states (`pretrain_fold_vaes`'s third result) to `path`, atomically.

    torch.save given a file name records that name inside its archive, and
    atomic_write's temporary name is random; given an open file it records a
    fixed one, so the same states give the same bytes on every run.
    """
    with atomic_write(path) as tmp, open(tmp, "wb") as fh:
        torch.save(dict(states), fh)


def load_fold_vae(state: Mapping[str, object]) -> tuple[VAE, Standardizer]:
    """Rebuild a trained VAE and its standardizer from one `states` entry."""
    model = VAE(int(state["n_features"]), int(state["latent_dim"]), int(state["hidden_units"]))
    model.load_state_dict(state["model"])
    model.eval()
    scaler = Standardizer()
    scaler.mean_ = state["mean"].numpy()
    scaler.scale_ = state["scale"].numpy()
    return model, scaler
