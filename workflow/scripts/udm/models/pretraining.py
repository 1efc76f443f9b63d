"""The pretraining job: one VAE per (fold, latent size), fit on the fold's training
images only, and the embedding Z = [mu, sigma] of every image.

Nothing from a test fold reaches training: the standardizer and the VAE see the
training rows only (in image_id order, so the batch order cannot depend on test
rows either); test images are only embedded with the finished model.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
import torch

from udm.core.errors import InputError
from udm.core.seeds import derive_seed
from udm.models.standardize import Standardizer
from udm.models.vae import VAE, check_vae_params, embed, fit_vae

ID_COLUMNS = ("image_id", "instance_id")

# the VAE's settings (defaults and ranges: config schema, vae)
PARAM_KEYS = ("hidden_units", "epochs", "batch_size", "learning_rate", "weight_decay")
# config keys of the vae section that say which VAEs to train, not how
PLAN_KEYS = ("pretrain_on", "n_seeds")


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


def pretrain_fold_vaes(
    features: pd.DataFrame,
    train_image_ids: Mapping[int, np.ndarray],
    *,
    latent_dims: list[int],
    params: Mapping[str, object],
    seed: int,
    threads: int,
    n_seeds: int = 1,
    source: str = "features",
) -> tuple[dict[int, pd.DataFrame], pd.DataFrame, dict]:
    """Fit `n_seeds` independently seeded VAEs per (fold, latent size) and embed
    every image with each (VAE training is noisy: the seeds show how much).

    Returns ({latent_dim: embeddings table over all folds and seeds}, per-epoch
    losses, {(fold, latent_dim, vae_seed): {"model": state_dict, "mean", "scale",
    ...}} for torch.save). `source` names the feature table in error messages.
    """
    settings = vae_params(params)
    if not latent_dims:
        raise ValueError("latent_dims must name at least one latent size")
    if not train_image_ids:
        raise ValueError("train_image_ids must name at least one fold")
    for latent in latent_dims:
        check_vae_params(latent_dim=latent, threads=threads)
    image_ids, X, columns = feature_matrix(features, source)
    n_vaes, done = len(train_image_ids) * len(latent_dims) * n_seeds, 0
    embeddings: dict[int, list[pd.DataFrame]] = {int(L): [] for L in latent_dims}
    losses: list[pd.DataFrame] = []
    states: dict[tuple[int, int], dict] = {}
    for fold in sorted(int(k) for k in train_image_ids):
        train = _training_mask(image_ids, train_image_ids[fold], fold, source)
        scaler = Standardizer().fit(X[train])
        Xs = scaler.transform(X)
        for latent in latent_dims:
            latent = int(latent)
            for k in range(n_seeds):
                # seed 0 keeps the single-VAE derivation, so n_seeds=1 is the old run
                torch_seed = (
                    derive_seed(seed, "vae", fold, latent) if k == 0 else derive_seed(seed, "vae", fold, latent, k)
                )
                done += 1
                label = f"VAE {done} of {n_vaes} (fold {fold}, latent {latent}, seed {k}, {int(train.sum())} images)"
                model, epoch_losses = fit_vae(
                    Xs[train], latent_dim=latent, seed=torch_seed, threads=threads, label=label, **settings
                )
                embeddings[latent].append(embedding_frame(fold, latent, k, image_ids, train, embed(model, Xs)))
                losses.append(loss_frame(fold, latent, k, epoch_losses))
                states[(fold, latent, k)] = {
                    "model": {name: v.detach().clone() for name, v in model.state_dict().items()},
                    "mean": torch.from_numpy(scaler.mean_.copy()),
                    "scale": torch.from_numpy(scaler.scale_.copy()),
                    "feature_columns": list(columns),
                    "n_features": len(columns),
                    "latent_dim": latent,
                    "hidden_units": int(settings["hidden_units"]),
                    "seed": torch_seed,
                }
    tables = {L: pd.concat(frames, ignore_index=True) for L, frames in embeddings.items()}
    return tables, pd.concat(losses, ignore_index=True), states


def load_fold_vae(state: Mapping[str, object]) -> tuple[VAE, Standardizer]:
    """Rebuild a trained VAE and its standardizer from one `states` entry."""
    model = VAE(int(state["n_features"]), int(state["latent_dim"]), int(state["hidden_units"]))
    model.load_state_dict(state["model"])
    model.eval()
    scaler = Standardizer()
    scaler.mean_ = state["mean"].numpy()
    scaler.scale_ = state["scale"].numpy()
    return model, scaler
