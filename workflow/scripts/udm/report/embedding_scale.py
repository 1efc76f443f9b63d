"""Why rescaling the embedding moves UDM: the scale of Z's columns and where
UDM's classifiers put their weight.

The encoder's sigma columns barely vary between images, its mu columns vary a
lot. Rescaling every column to unit variance multiplies the sigma columns'
small, mostly noisy variation by a large factor, and under the same L2 penalty
the classifiers then spend weight on them. For each feature set this table
gives, over the training images of every fold and VAE seed, the mean per-column
standard deviation of mu and of sigma, and for the UDM classifiers trained on the
raw and on the rescaled embedding the share of their weight that falls on the
sigma columns: of the coefficient norm, and of the logit's spread over the
training images (coefficient x the column's standard deviation, squared).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

COLUMNS = [
    "features",
    "embedding_input",
    "latent_dim",
    "fraction",
    "mu_sd",
    "sigma_sd",
    "sd_ratio",
    "n_classifiers",
    "sigma_coef_share",
    "sigma_logit_share",
]


def column_spreads(embedding: pd.DataFrame) -> dict[tuple[int, int], tuple[np.ndarray, np.ndarray]]:
    """Per (fold, VAE seed): the standard deviation of each mu and each sigma
    column over that VAE's training images."""
    mu = [c for c in embedding.columns if c.startswith("mu__")]
    sigma = [c for c in embedding.columns if c.startswith("sigma__")]
    train = embedding[embedding["train"].astype(bool)]
    out = {}
    for (fold, seed), part in train.groupby(["fold", "vae_seed"], sort=True):
        out[(int(fold), int(seed))] = (part[mu].to_numpy(float).std(axis=0), part[sigma].to_numpy(float).std(axis=0))
    return out


def _sigma_shares(classifiers: pd.DataFrame, spreads: dict, rescaled: bool) -> tuple[np.ndarray, np.ndarray]:
    """Per classifier: the sigma columns' share of |w|^2 and of the logit's spread
    (w_j * sd_j)^2, where sd_j is 1 for a rescaled input."""
    coef_share, logit_share = [], []
    for fold, seed, coef in zip(classifiers["fold"], classifiers["vae_seed"], classifiers["coef"]):
        w = np.asarray(coef, dtype=float)
        half = len(w) // 2
        mu_sd, sigma_sd = spreads[(int(fold), int(seed))]
        sd = np.ones_like(w) if rescaled else np.concatenate([mu_sd, sigma_sd])
        wsq, lsq = w**2, (w * sd) ** 2
        coef_share.append(wsq[half:].sum() / wsq.sum() if wsq.sum() > 0 else np.nan)
        logit_share.append(lsq[half:].sum() / lsq.sum() if lsq.sum() > 0 else np.nan)
    return np.asarray(coef_share), np.asarray(logit_share)


def embedding_scale_table(
    embeddings: dict[str, pd.DataFrame],
    classifiers: dict[str, dict[str, pd.DataFrame]],
    *,
    latent_dim: int,
    fraction: float,
    language: str,
    negatives: str,
) -> pd.DataFrame:
    """`embeddings`: feature set -> its embedding table at `latent_dim`;
    `classifiers`: "raw" / "standardized" -> feature set -> the classifiers
    artifact of the run that read the embedding that way ([mu, sigma] inputs)."""
    rows = []
    for features, embedding in embeddings.items():
        spreads = column_spreads(embedding)
        mu_sd = float(np.mean([m.mean() for m, _ in spreads.values()]))
        sigma_sd = float(np.mean([s.mean() for _, s in spreads.values()]))
        for label, by_features in classifiers.items():
            table = by_features[features]
            keep = (
                (table["method"].astype(str) == "udm")
                & (table["latent_dim"].astype("Int64") == latent_dim)
                & np.isclose(table["fraction"].astype(float), fraction)
                & (table["language"].astype(str) == language)
                & (table["negatives"].astype(str) == negatives)
            )
            part = table[keep.to_numpy(dtype=bool)]
            coef_share, logit_share = _sigma_shares(part, spreads, rescaled=label == "standardized")
            rows.append(
                {
                    "features": features,
                    "embedding_input": label,
                    "latent_dim": latent_dim,
                    "fraction": float(fraction),
                    "mu_sd": mu_sd,
                    "sigma_sd": sigma_sd,
                    "sd_ratio": mu_sd / sigma_sd if sigma_sd > 0 else np.nan,
                    "n_classifiers": len(part),
                    "sigma_coef_share": float(np.nanmedian(coef_share)) if len(part) else np.nan,
                    "sigma_logit_share": float(np.nanmedian(logit_share)) if len(part) else np.nan,
                }
            )
    return pd.DataFrame(rows, columns=COLUMNS)
