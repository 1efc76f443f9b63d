"""Method ``mlp``: a small multi-layer perceptron per concept on the features.

Written as a plug-in is (docs/methods.md): one hidden ReLU layer
(`hidden_units`), a logistic output, the mean log-loss (balanced sample weights
by default, as the logistic methods' `classifier.class_weight`) plus the L2
penalty alpha / (2 n) of the weights (not the biases) - scikit-learn
MLPClassifier's objective and Glorot-uniform initialization - minimized by
L-BFGS (scipy's, at most `max_iter` iterations, scikit-learn's gradient
tolerance 1e-4). Full batch, no shuffling: the concept's seed (its initial
weights) fixes the result, and each concept is fitted alone.

Why it is fast: the concept's n training rows (n <= ~240) span a subspace of
the d feature columns (700-2700). The loss sees the first layer's weights W
only through X W, and the L2 penalty grows with W's part outside the rows'
span, so every optimum has W in that span: W = V A with V an orthonormal
basis of the span (d x r, r <= n). The MLP is therefore trained, exactly, on
the coordinates X V (n x r) and its weights mapped back (W = V A) for
prediction. Only the initial weights differ from training on X: they are
drawn in the span (Glorot for r inputs). Config: `methods.mlp.params`.
"""

from __future__ import annotations

import numpy as np

INPUT = "features"
# a model is d x hidden_units first-layer weights (90-340 KB): low_resource's ~6,000 fold
# models per feature set would make classifiers.parquet 0.5-2 GB, so only final models are kept
SAVE_FOLD_MODELS = False
TOL = 1e-4  # L-BFGS's gradient tolerance (scikit-learn's MLPClassifier tol)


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
    from scipy.optimize import minimize

    X, y = np.asarray(X, dtype=np.float64), np.asarray(y, dtype=np.float64)
    M, B = row_span(X)
    n, r, h = len(y), B.shape[1], int(hidden_units)
    weight = np.ones(n)
    if class_weight == "balanced":  # n / (2 n_class) per row, as scikit-learn's "balanced"
        counts = np.bincount(y.astype(np.int64), minlength=2)
        weight = (n / (2.0 * np.maximum(counts, 1)))[y.astype(np.int64)]
    rng = np.random.default_rng(seed)
    theta0 = np.concatenate([_glorot(rng, r, h, r * h), _glorot(rng, r, h, h), _glorot(rng, h, 1, h + 1)])
    penalty = float(alpha) / n

    def unpack(theta):
        return theta[: r * h].reshape(r, h), theta[r * h : r * h + h], theta[r * h + h : -1], theta[-1]

    def loss_grad(theta):
        W1, b1, w2, b2 = unpack(theta)
        A = B @ W1 + b1
        H = np.maximum(A, 0.0)
        z = H @ w2 + b2
        loss = weight @ (np.logaddexp(0.0, z) - y * z) / n + 0.5 * penalty * (W1.ravel() @ W1.ravel() + w2 @ w2)
        dz = weight * (_sigmoid(z) - y) / n
        dA = np.outer(dz, w2) * (A > 0)
        grad = np.concatenate([(B.T @ dA + penalty * W1).ravel(), dA.sum(0), H.T @ dz + penalty * w2, [dz.sum()]])
        return loss, grad

    res = minimize(
        loss_grad, theta0, jac=True, method="L-BFGS-B", options={"maxiter": int(max_iter), "maxfun": 15000, "gtol": TOL}
    )
    W1, b1, w2, b2 = unpack(res.x)
    # back to the d columns: W = V A = X' (M A), without forming V. Kept (and
    # used) in float32: the d x hidden_units weights are nearly all of a saved
    # model, and every fold's models are saved (results/<d>/classifiers/)
    W1 = W1 if M is None else X.T @ (M @ W1)
    return {"W1": W1.astype(np.float32), "b1": b1.copy(), "w2": w2.copy(), "b2": float(b2)}


def predict_proba(model, X):
    H = np.maximum(np.asarray(X, dtype=np.float64) @ model["W1"].astype(np.float64) + model["b1"], 0.0)
    return _sigmoid(H @ model["w2"] + model["b2"])


def row_span(X: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
    """(M, X V): the rows' coordinates X V (n x r) in an orthonormal basis
    V = X' M (d x r) of the span of X's rows, and M (n x r); (None, X) when X
    has no more columns than rows. From the eigenvectors of the Gram matrix
    X X' (n x n: cheap for n << d); directions of eigenvalue below 1e-10 of the
    largest carry no training signal and are left out."""
    n, d = X.shape
    if d <= n:
        return None, X
    lam, U = np.linalg.eigh(X @ X.T)
    keep = lam > max(float(lam[-1]), 0.0) * 1e-10
    if not keep.any():  # all-zero rows: nothing to learn from the features
        return np.zeros((n, 1)), np.zeros((n, 1))
    root = np.sqrt(lam[keep])
    return U[:, keep] / root, U[:, keep] * root


def _glorot(rng, fan_in: int, fan_out: int, size: int) -> np.ndarray:
    """scikit-learn's MLP initialization: uniform in +-sqrt(6 / (fan_in + fan_out))."""
    bound = np.sqrt(6.0 / (fan_in + fan_out))
    return rng.uniform(-bound, bound, size)


def _sigmoid(z):
    return 0.5 * (1.0 + np.tanh(0.5 * z))  # = 1 / (1 + exp(-z)), without overflow
