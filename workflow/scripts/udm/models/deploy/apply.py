"""Applying final models to new images: every concept's probability for every
new image, ranked both ways (the words of an image; the images of a word).

The new images' features are standardized with the final models' training
statistics (the ``standardization`` artifact) and, for UDM, embedded by the
saved VAEs (with the VAE's own training standardization); nothing is fit on
the new images. With several VAE seeds a UDM probability is the mean over the
seeds' classifiers.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from udm.core.artifacts import order_table
from udm.core.errors import InputError
from udm.models.training.saved import EMBEDDING_INPUT, FEATURES_INPUT, score

ID_COLUMNS = ("image_id", "instance_id")


def embed_with(state: Mapping, features: pd.DataFrame, source: str) -> np.ndarray:
    """[mu, sigma] of every row of `features` under one saved VAE state
    (`udm.models.embedding.pretraining` states: model, mean, scale, feature_columns)."""
    from udm.models.embedding.pretraining import load_fold_vae
    from udm.models.embedding.vae import embed

    columns = list(state["feature_columns"])
    missing = [c for c in columns if c not in features.columns]
    if missing:
        raise InputError(source, f"the VAE reads feature column {missing[0]!r}, which the new features lack")
    model, scaler = load_fold_vae(state)
    X = features[columns].to_numpy(dtype=np.float32)
    return embed(model, scaler.transform(X))


def word_probabilities(
    features: pd.DataFrame,
    classifiers: pd.DataFrame,
    standardization: pd.DataFrame,
    vae_states: Mapping[tuple, Mapping],
    source: str = "final models",
    methods: Mapping | None = None,
) -> pd.DataFrame:
    """The ``word_probabilities`` artifact: one row per (language, method,
    latent_dim, image, concept) of the final `classifiers`, with the image's
    rank of the concept (1 = its most probable word) and the concept's rank of
    the image (1 = the concept's most probable image). `methods`: the
    `udm.models.methods.interface.Method` of every classifier saved as a model."""
    if features.empty:
        raise InputError(source, "no new images to predict")
    names = [c for c in features.columns if c not in ID_COLUMNS]
    inputs = {(FEATURES_INPUT, None, None): (names, features[names].to_numpy(dtype=np.float32))}
    for fold, latent, seed in sorted(vae_states):
        Z = embed_with(vae_states[(fold, latent, seed)], features, source)
        L = int(latent)
        cols = [f"mu__{i}" for i in range(L)] + [f"sigma__{i}" for i in range(L)]
        inputs[(EMBEDDING_INPUT, L, int(seed))] = (cols, Z)
    embedded = classifiers["latent_dim"].notna()
    if embedded.any() and not vae_states:
        raise InputError(source, "UDM classifiers need the VAE states they were trained on (vae.pt is empty)")
    P = score(classifiers.reset_index(drop=True), standardization, inputs, source, methods)
    n = len(features)
    long = pd.DataFrame(
        {
            "language": np.repeat(classifiers["language"].to_numpy(), n),
            "features": np.repeat(classifiers["features"].to_numpy(), n),
            "method": np.repeat(classifiers["method"].to_numpy(), n),
            "latent_dim": np.repeat(classifiers["latent_dim"].to_numpy(), n),
            "concept": np.repeat(classifiers["concept"].to_numpy(), n),
            "category": np.repeat(classifiers["category"].to_numpy(), n),
            "image_id": np.tile(features["image_id"].astype(str).to_numpy(), len(classifiers)),
            "instance_id": np.tile(features["instance_id"].astype(str).to_numpy(), len(classifiers)),
            "probability": P.reshape(-1),
        }
    )
    keys = ["language", "features", "method", "latent_dim", "concept", "image_id", "instance_id"]
    # UDM: the mean over the VAE seeds' classifiers
    out = long.groupby(keys, dropna=False, sort=True).agg(
        category=("category", "first"), probability=("probability", "mean")
    )
    out = out.reset_index()
    out["latent_dim"] = pd.array(out["latent_dim"], dtype="Int16")
    out["probability"] = out["probability"].astype("float32")
    group = ["language", "features", "method", "latent_dim"]
    # ranks: by probability (descending), ties by concept / image id (rows are sorted so)
    by_image = out.sort_values([*group, "image_id", "probability", "concept"], ascending=[True] * 5 + [False, True])
    out["rank"] = (by_image.groupby([*group, "image_id"], dropna=False).cumcount() + 1).astype("int32")
    by_concept = out.sort_values([*group, "concept", "probability", "image_id"], ascending=[True] * 5 + [False, True])
    out["image_rank"] = (by_concept.groupby([*group, "concept"], dropna=False).cumcount() + 1).astype("int32")
    return order_table(out, "word_probabilities")
