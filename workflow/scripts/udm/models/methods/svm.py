"""Method ``svm``: a linear SVM per concept with Platt-calibrated probabilities,
the standard per-attribute classifier of the grounded-language literature.

Written as a plug-in is (docs/methods.md), one concept at a time. The SVM is
the L2-regularized squared-hinge ("L2-SVM") linear SVM, scikit-learn
LinearSVC's default loss, with `C` and `class_weight` as there and its bias not
penalized (as in SVC). With n <= ~240 training rows and 700-2700 features it
is solved in the dual, on the linear kernel (the n x n Gram matrix of the
concept's rows), exactly: Newton's method on the active set (the rows inside
the margin), whose step solves one linear system on those rows, until the
active set stops changing (Keerthi and DeCoste 2005; Chapelle 2007). A few
small solves replace libsvm's thousands of SMO steps on these nearly separable
concepts. The probability is Platt's: a sigmoid of the SVM's decision value,
fit on held-out decision values (`calibration_folds` stratified folds, shuffled
with the concept's seed; too few positives or negatives for two folds: on the
training decision values) with Platt's smoothed targets, by the Newton solver
the calibration maps use (`udm.models.calibration.fit_platt`). A model is the
primal weights w, b of the final SVM and the sigmoid's a, c:
P = 1 / (1 + exp(-(a (x.w + b) + c))). Config: `methods.svm.params`.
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


def fit(X, y, *, seed, C=1.0, class_weight="balanced", calibration_folds=3):
    """One concept's model: X its training rows, y their 0/1 labels."""
    X, y = np.asarray(X, dtype=np.float64), np.asarray(y, dtype=np.int64)
    K = X @ X.T  # the linear kernel of the concept's training rows
    decision = _held_out_decisions(K, y, C, class_weight, int(calibration_folds), int(seed))
    cost = float(C) * _class_weights(y, class_weight)
    beta, b = l2_svm(K, 2.0 * y - 1.0, cost)
    a, c = platt(decision if decision is not None else K @ beta + b, y)
    return {"w": beta @ X, "b": float(b), "a": a, "c": c}  # w: the primal weights of the dual solution


def predict_proba(model, X):
    margin = model["a"] * (X @ model["w"] + model["b"]) + model["c"]
    return 1.0 / (1.0 + np.exp(-np.clip(margin, -500, 500)))


def _class_weights(y, class_weight):
    if class_weight != "balanced":
        return np.ones(len(y))
    counts = np.bincount(y, minlength=2)  # n / (2 n_class) per row, as scikit-learn's "balanced"
    return (len(y) / (2.0 * np.maximum(counts, 1)))[y]


def l2_svm(K, s, cost, max_iter=100):
    """(beta, b) of the squared-hinge SVM min 1/2 |w|^2 + sum_i cost_i max(0, 1 - s_i (w.x_i + b))^2
    on the kernel K (w = sum_i beta_i x_i; s_i = +-1), exactly.

    On a fixed active set A (the rows with s_i f_i < 1) the optimum solves
    [K_AA + diag(1 / (2 cost_A)), 1; 1', 0] [beta_A; b] = [s_A; 0] (beta = 0
    off A); Newton's method moves towards it (halving the step until the
    objective falls) and stops when a full step keeps the active set: then the
    point is the optimum."""
    n = len(s)
    beta, b = np.zeros(n), 0.0
    active = np.ones(n, bool)  # at w = 0, b = 0 every row is inside the margin
    value = _l2_objective(K, s, cost, beta, b)
    for _ in range(max_iter):
        A = np.flatnonzero(active)
        if len(A) == 0:  # every row outside the margin: not an optimum, but no system to solve
            break
        system = np.empty((len(A) + 1, len(A) + 1))
        system[:-1, :-1] = K[np.ix_(A, A)]
        system[np.diag_indices(len(A))] += 0.5 / cost[A]
        system[:-1, -1] = system[-1, :-1] = 1.0
        system[-1, -1] = 0.0
        solution = np.linalg.solve(system, np.r_[s[A], 0.0])
        target = np.zeros(n)
        target[A] = solution[:-1]
        step = 1.0
        while True:
            new_beta, new_b = beta + step * (target - beta), b + step * (solution[-1] - b)
            new_value = _l2_objective(K, s, cost, new_beta, new_b)
            if new_value <= value or step < 1e-10:
                break
            step /= 2
        beta, b, value = new_beta, new_b, new_value
        now = s * (K @ beta + b) < 1.0
        if step == 1.0 and np.array_equal(now, active):
            break
        active = now
    return beta, float(b)


def _l2_objective(K, s, cost, beta, b):
    Kb = K @ beta
    slack = np.maximum(0.0, 1.0 - s * (Kb + b))
    return 0.5 * float(beta @ Kb) + float(cost @ slack**2)


def _held_out_decisions(K, y, C, class_weight, folds, seed):
    """Every row's decision value from an SVM that did not train on it, or None
    when a class has fewer rows than two folds need."""
    from sklearn.model_selection import StratifiedKFold

    folds = min(folds, int(np.bincount(y, minlength=2).min()))
    if folds < 2:
        return None
    out = np.empty(len(y))
    s = 2.0 * y - 1.0
    for train, held in StratifiedKFold(folds, shuffle=True, random_state=seed).split(K, y):
        if len(np.unique(y[train])) < 2:
            return None
        fold_cost = float(C) * _class_weights(y[train], class_weight)  # the fold's own balance
        beta, b = l2_svm(K[np.ix_(train, train)], s[train], fold_cost)
        out[held] = K[np.ix_(held, train)] @ beta + b
    return out


def platt(decision, y):
    """Platt's sigmoid (a, c), P = 1 / (1 + exp(-(a f + c))), of decision values f:
    his smoothed targets, fit by the calibration maps' Newton solver
    (`udm.models.calibration.fit_platt`, one group)."""
    from udm.models.calibration import fit_platt, smoothed_targets

    f, y = np.asarray(decision, dtype=np.float64), np.asarray(y, dtype=np.int64)
    w = np.ones(len(f))
    a, c = fit_platt(f, smoothed_targets(y, w), w, np.zeros(len(f), dtype=np.int64), 1)
    return float(a[0]), float(c[0])
