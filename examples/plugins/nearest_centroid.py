"""A word classifier of your own, as a plug-in (docs/methods.md): cosine
nearest centroid. A word applies to an image whose features point more the way
of the word's positive images than of its negatives.

Use it from a config (run from the repository, or put the file under your
working directory):

    methods:
      centroid: {module: examples.plugins.nearest_centroid, params: {temperature: 0.1}}
    experiments:
      table1: {..., methods: [lr, udm, centroid]}
"""

import numpy as np

INPUT = "features"  # standardized features; or "group", or "embedding" ([mu, sigma])


def check_params(params):
    if params.get("temperature", 0.1) <= 0:
        raise ValueError("temperature must be > 0")


def _unit(v):
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def fit(X, y, *, seed, temperature=0.1):
    """One concept: X (rows x features), y 1 for a positive row, 0 for a negative."""
    return {"pos": _unit(X[y == 1].mean(axis=0)), "neg": _unit(X[y == 0].mean(axis=0)), "t": temperature}


def predict_proba(model, X):
    """P(the word applies), one per row of X: a softmax of the two cosine similarities."""
    margin = (_unit(X) @ (model["pos"] - model["neg"])) / model["t"]
    return 1.0 / (1.0 + np.exp(-np.clip(margin, -500, 500)))
