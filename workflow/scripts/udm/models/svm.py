"""Method ``svm``: a linear SVM per concept with Platt-calibrated probabilities,
the standard per-attribute classifier of the grounded-language literature.

Written as a plug-in is (docs/methods.md): scikit-learn's LinearSVC (squared
hinge, L2), calibrated by a sigmoid fit on held-out decision values
(CalibratedClassifierCV, stratified folds shuffled with the concept's seed);
a concept with too few positives or negatives for two calibration folds is
calibrated on its training decision values instead. Config: `methods.svm.params`.
"""

from __future__ import annotations

import warnings
from contextlib import contextmanager

import numpy as np

INPUT = "features"


def check_params(params: dict) -> None:
    if "class_weight" in params and params["class_weight"] not in ("balanced", None):
        raise ValueError(f"class_weight must be 'balanced' or null, got {params['class_weight']!r}")


def fit(X, y, *, seed, C=1.0, class_weight="balanced", calibration_folds=3, max_iter=1000):
    from sklearn.calibration import CalibratedClassifierCV
    from sklearn.model_selection import StratifiedKFold
    from sklearn.svm import LinearSVC

    svm = LinearSVC(C=C, class_weight=class_weight, max_iter=max_iter, random_state=seed)
    folds = min(int(calibration_folds), int(np.bincount(y, minlength=2).min()))
    with _quiet():
        if folds >= 2:
            cv = StratifiedKFold(folds, shuffle=True, random_state=seed)
            return CalibratedClassifierCV(svm, method="sigmoid", cv=cv).fit(X, y)
        from sklearn.linear_model import LogisticRegression

        svm.fit(X, y)
        platt = LogisticRegression(class_weight=class_weight).fit(svm.decision_function(X)[:, None], y)
        return svm, platt


def predict_proba(model, X):
    if isinstance(model, tuple):
        svm, platt = model
        return platt.predict_proba(svm.decision_function(X)[:, None])[:, 1]
    return model.predict_proba(X)[:, 1]


@contextmanager
def _quiet():
    """LinearSVC warns when max_iter ends the fit: the cap is a setting, not
    news worth a line per concept."""
    from sklearn.exceptions import ConvergenceWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        yield
