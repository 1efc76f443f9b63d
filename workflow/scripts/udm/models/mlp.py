"""Method ``mlp``: a small multi-layer perceptron per concept on the features.

Written as a plug-in is (docs/methods.md): scikit-learn's MLPClassifier, one
hidden ReLU layer, L2 penalty `alpha`, trained by L-BFGS (full batch: no
minibatch shuffling, so the concept's seed - its initial weights - fixes the
result), with balanced sample weights by default (as the logistic methods'
`classifier.class_weight`). Config: `methods.mlp.params`.
"""

from __future__ import annotations

import warnings

import numpy as np

INPUT = "features"


def check_params(params: dict) -> None:
    """The schema's ranges, for values that bypass it (a study's factor values)."""
    if "class_weight" in params and params["class_weight"] not in ("balanced", None):
        raise ValueError(f"class_weight must be 'balanced' or null, got {params['class_weight']!r}")
    for name, low, high in (("hidden_units", 1, 4096), ("max_iter", 1, 100000)):
        value = params.get(name, low)
        if not (isinstance(value, int) and not isinstance(value, bool) and low <= value <= high):
            raise ValueError(f"{name} must be an integer from {low} to {high}, got {value!r}")
    alpha = params.get("alpha", 0.0)
    if not (isinstance(alpha, (int, float)) and not isinstance(alpha, bool) and alpha >= 0):
        raise ValueError(f"alpha must be a number >= 0, got {alpha!r}")


def fit(X, y, *, seed, hidden_units=32, alpha=0.01, class_weight="balanced", max_iter=200):
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.neural_network import MLPClassifier

    model = MLPClassifier(
        hidden_layer_sizes=(int(hidden_units),), alpha=alpha, solver="lbfgs", max_iter=max_iter, random_state=seed
    )
    weight = None
    if class_weight == "balanced":  # n / (2 n_class) per row, as scikit-learn's "balanced"
        counts = np.bincount(y, minlength=2)
        weight = (len(y) / (2.0 * counts))[y]
    with warnings.catch_warnings():
        # the iteration cap is a setting: L-BFGS stopping at it is not news per concept
        warnings.simplefilter("ignore", ConvergenceWarning)
        return model.fit(X, y, sample_weight=weight)


def predict_proba(model, X):
    return model.predict_proba(X)[:, 1]
