"""Method ``svm``: a linear SVM per concept with Platt-calibrated probabilities,
the standard per-attribute classifier of the grounded-language literature.

Written as a plug-in is (docs/methods.md), fitting many concepts at once: the
concepts of a fold share their input, so the linear kernel (the Gram matrix
of the training rows) is computed once and every concept's SVM (scikit-learn's
SVC, hinge loss, L2) is solved on its rows' block of it - with ~240 training
rows and 700-2700 features that is far cheaper than a primal solver per
concept. The probability is Platt's: a sigmoid of the SVM's decision value,
fit on held-out decision values (`calibration_folds` stratified folds,
shuffled with the concept's seed; too few positives or negatives for two
folds: on the training decision values). A model is the primal weights w, b
of the final SVM and the sigmoid's a, c: P = 1 / (1 + exp(-(a (x.w + b) + c))).
Config: `methods.svm.params`.
"""

from __future__ import annotations

import numpy as np

INPUT = "features"


def check_params(params: dict) -> None:
    """The schema's ranges, for values that bypass it (a study's factor values)."""
    if "class_weight" in params and params["class_weight"] not in ("balanced", None):
        raise ValueError(f"class_weight must be 'balanced' or null, got {params['class_weight']!r}")
    if "C" in params and not (_number(params["C"]) and params["C"] > 0):
        raise ValueError(f"C must be a number > 0, got {params['C']!r}")
    folds = params.get("calibration_folds", 3)
    if not (_integer(folds) and 2 <= folds <= 10):
        raise ValueError(f"calibration_folds must be an integer from 2 to 10, got {folds!r}")


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _integer(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def fit_many(X, Y, W, *, seed, C=1.0, class_weight="balanced", calibration_folds=3):
    """One model per concept k: Y[k] its labels over X's rows, W[k] its training rows."""
    gram = X @ X.T  # the linear kernel of every training row, shared by the concepts
    rng = np.random.default_rng(seed)
    models = []
    for k in range(len(Y)):
        rows = np.flatnonzero(W[k])
        y = Y[k][rows]
        K = gram[np.ix_(rows, rows)]
        opts = dict(C=C, class_weight=class_weight)
        decision = _held_out_decisions(K, y, int(calibration_folds), int(rng.integers(2**31)), opts)
        alpha, b = _svm(K, y, opts)
        w = alpha @ X[rows]  # primal weights of the linear kernel's dual solution
        a, c = _platt(decision if decision is not None else K @ alpha + b, y)
        models.append({"w": w, "b": float(b), "a": a, "c": c})
    return models


def predict_proba(model, X):
    margin = model["a"] * (X @ model["w"] + model["b"]) + model["c"]
    return 1.0 / (1.0 + np.exp(-np.clip(margin, -500, 500)))


def _svm(K, y, opts):
    """(dual coefficients over the rows, intercept) of an SVC on the precomputed kernel K."""
    from sklearn.svm import SVC

    svc = SVC(kernel="precomputed", **opts).fit(K, y)
    alpha = np.zeros(len(y))
    alpha[svc.support_] = svc.dual_coef_[0]
    return alpha, float(svc.intercept_[0])


def _held_out_decisions(K, y, folds, seed, opts):
    """Every row's decision value from an SVM that did not train on it, or None
    when a class has fewer rows than two folds need."""
    from sklearn.model_selection import StratifiedKFold

    folds = min(folds, int(np.bincount(y, minlength=2).min()))
    if folds < 2:
        return None
    out = np.empty(len(y))
    for train, held in StratifiedKFold(folds, shuffle=True, random_state=seed).split(K, y):
        if len(np.unique(y[train])) < 2:
            return None
        alpha, b = _svm(K[np.ix_(train, train)], y[train], opts)
        out[held] = K[np.ix_(held, train)] @ alpha + b
    return out


def _platt(decision, y):
    """Platt's sigmoid (a, c) of decision values, with his smoothed targets."""
    from sklearn.linear_model import LogisticRegression

    n_pos, n_neg = int(y.sum()), int(len(y) - y.sum())
    target = np.where(y == 1, (n_pos + 1.0) / (n_pos + 2.0), 1.0 / (n_neg + 2.0))
    # the smoothed targets as two weighted copies of every row (LogisticRegression takes 0/1 labels)
    Xd = np.concatenate([decision, decision])[:, None]
    labels = np.r_[np.ones(len(y)), np.zeros(len(y))]
    weight = np.r_[target, 1.0 - target]
    lr = LogisticRegression(C=1e6).fit(Xd, labels, sample_weight=weight)
    return float(lr.coef_[0, 0]), float(lr.intercept_[0])
