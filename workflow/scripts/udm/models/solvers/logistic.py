"""Many binary logistic regressions on one shared design matrix.

Every concept c minimizes scikit-learn's L2 objective (intercept not penalized)

    f_c(w, b) = 0.5 * ||w||^2 + C * sum_i s_ci * logloss(y_ci, x_i . w + b)

where ``s_ci`` is the sample weight of row i for concept c (0 = the row is not in
the concept's training set).  `fit_logistic_batched` solves all concepts with
Newton's method, one concept after another in compiled code (`udm.models.solvers.newton`),
each in whichever space is smaller:

* dual (n rows <= d columns): the optimum and every Newton iterate started at
  w = 0 lie in the row space of the concept's rows, so w = X^T alpha.  The
  Newton system is the concept's n x n Gram block plus a diagonal; the
  unpenalized intercept is handled by a Schur complement.
* primal (n > d): the exact (d+1) x (d+1) Hessian from the concept's rows.

Problems with many rows and many columns, where the primal Hessian's n d^2
dominates, go instead to `udm.models.solvers.newton_cg`: truncated Newton whose
Newton systems are solved by conjugate gradients for all those concepts at
once (GEMMs over the shared X, linear in the rows); `newton_paths` says which
concepts take which path.

Newton systems are factored in float32 (in float64 where that does not solve
the system to a relative residual of 1e-3) while gradients, objectives and the
line search stay in float64.  Every step is Chebyshev's third-order step, which
reuses the Newton step's factorization.  The step size along it comes from a
few 1-D Newton steps on f (far from the optimum the best step is 2-3 times
Newton's), guarded by Armijo backtracking, so every step decreases f and the
solver converges from any start.  `fit_logistic_sklearn` is the reference (one
scikit-learn lbfgs fit per concept) used by the tests and selectable in config.
"""

from __future__ import annotations

import logging
import time
import warnings
from typing import Literal

import numpy as np

# imported here, not on first use: it loads scipy's BLAS, which the callers'
# threadpoolctl limits only cover if it is loaded before they are set
from udm.models.solvers import newton, skeleton
from udm.models.solvers import newton_cg as truncated_newton

log = logging.getLogger(__name__)

# third-order (Chebyshev) steps; off only to compare with plain Newton in tests
_THIRD_ORDER = True
# G = X X^T serves the dual concepts' Gram blocks up to this many entries
# (256 MB); beyond it each block is formed from the concept's rows
MAX_GRAM_ENTRIES = 2**25
# Newton-CG takes the primal concepts of a call with at least CG_MIN_COLUMNS
# columns and at least CG_MIN_ROW_SHARE of X's rows (its products cover all of
# them), if there are at least CG_MIN_CONCEPTS such concepts (they share the
# products): where it is faster than the direct path (docs/performance.md,
# "Classifiers", perf/large_primal.py measures it).  256, not ~200: the default
# pipeline's primal problems (<= 201 columns) keep the direct path's results bit
# for bit.
CG_MIN_COLUMNS = 256
CG_MIN_CONCEPTS = 32
CG_MIN_ROW_SHARE = 0.25


def solver_is_compiled() -> bool:
    """Whether the compiled solver is loaded, or cached on disk for this source
    (numba's cache index; reading it is numba-internal, so when that fails the
    answer is False and the compile is announced anyway)."""
    fn = newton.fit_concepts
    if fn.signatures:
        return True
    try:
        return bool(fn._cache._cache_file._load_index())
    except Exception:  # numba internals moved: announce rather than stay silent
        return False


def announce_compile() -> bool:
    """Log, before the first solver call of a process, that it compiles (once
    per machine and solver version) when there is no cached build; returns
    whether it will."""
    if solver_is_compiled():
        return False
    log.info(
        "compiling the classifier solver (numba), once per machine and solver version: "
        "it is cached in %s for every later job and run",
        newton.fit_concepts.stats.cache_path,
    )
    return True


def class_weights(Y: np.ndarray, included: np.ndarray, mode: Literal["balanced", "tile"] | None) -> np.ndarray:
    """Sample weights S (K x N) for labels Y (K x N, 0/1) and an inclusion mask.

    ``"balanced"`` follows scikit-learn's ``compute_class_weight``: a row of class
    k gets n_included / (2 * n_included_of_class_k).  ``"tile"`` is the
    original research code's oversampling: the minority class's rows repeated
    n_majority // n_minority times (a row repeated r times is a row of weight
    r in the objective), the majority's once.  ``None`` gives 1.  Excluded
    rows get 0.
    """
    Y = np.asarray(Y)
    inc = np.asarray(included, dtype=bool)
    if Y.shape != inc.shape:
        raise ValueError(f"Y {Y.shape} and included {inc.shape} differ in shape")
    S = inc.astype(np.float64)
    if mode is None:
        return S
    if mode not in ("balanced", "tile"):
        raise ValueError(f"class_weight must be 'balanced', 'tile' or None, got {mode!r}")
    pos = (Y == 1) & inc
    neg = (Y != 1) & inc
    n = inc.sum(axis=1, keepdims=True).astype(np.float64)
    n_pos = pos.sum(axis=1, keepdims=True)
    n_neg = neg.sum(axis=1, keepdims=True)
    if mode == "tile":
        w_pos = np.where((n_pos > 0) & (n_pos < n_neg), n_neg // np.maximum(n_pos, 1), 1.0)
        w_neg = np.where((n_neg > 0) & (n_neg < n_pos), n_pos // np.maximum(n_neg, 1), 1.0)
        return np.where(pos, w_pos, 0.0) + np.where(neg, w_neg, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        w_pos = np.where(n_pos > 0, n / (2.0 * n_pos), 0.0)
        w_neg = np.where(n_neg > 0, n / (2.0 * n_neg), 0.0)
    return np.where(pos, w_pos, 0.0) + np.where(neg, w_neg, 0.0)


def _check(X: np.ndarray, Y: np.ndarray, S: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    X = np.asarray(X, dtype=np.float64)
    Y = np.atleast_2d(np.asarray(Y, dtype=np.float64))
    S = np.atleast_2d(np.asarray(S, dtype=np.float64))
    if X.ndim != 2:
        raise ValueError(f"X must be 2-D, got shape {X.shape}")
    if Y.shape != S.shape or Y.shape[1] != X.shape[0]:
        raise ValueError(f"shapes disagree: X {X.shape}, Y {Y.shape}, S {S.shape}")
    if not np.isfinite(X).all():
        raise ValueError("X contains NaN or infinite values")
    if (S < 0).any() or not np.isfinite(S).all():
        raise ValueError("sample weights must be finite and >= 0")
    if not np.isin(Y, (0.0, 1.0)).all():
        raise ValueError("labels must be 0 or 1")
    pos = (S * Y).sum(axis=1)
    neg = (S * (1 - Y)).sum(axis=1)
    bad = np.flatnonzero((pos <= 0) | (neg <= 0))
    if len(bad):
        raise ValueError(
            f"concepts {bad[:10].tolist()} lack a positive or a negative row with weight > 0: "
            "the unpenalized intercept would diverge"
        )
    return X, Y, S


def objective(
    X: np.ndarray, Y: np.ndarray, S: np.ndarray, coef: np.ndarray, intercept: np.ndarray, *, C: float
) -> np.ndarray:
    """f_c(w_c, b_c) for every concept (K values), the quantity both solvers
    minimize (`skeleton.loss` plus the penalty)."""
    X, Y, S = _check(X, Y, S)
    m = np.asarray(coef, dtype=np.float64) @ X.T + np.asarray(intercept, dtype=np.float64)[:, None]
    return 0.5 * (np.asarray(coef, dtype=np.float64) ** 2).sum(axis=1) + skeleton.loss(m, Y, S, C)


def predict_proba(X: np.ndarray, coef: np.ndarray, intercept: np.ndarray) -> np.ndarray:
    """P(y = 1) for every concept and row: K x N."""
    m = np.asarray(coef, dtype=np.float64) @ np.asarray(X, dtype=np.float64).T
    m += np.asarray(intercept, dtype=np.float64)[:, None]
    # exp overflows to inf for very negative margins, which correctly gives 0
    with np.errstate(over="ignore"):
        return 1.0 / (1.0 + np.exp(-m))


def newton_paths(
    n_rows: np.ndarray, n_columns: int, n_total_rows: int, space: str = "auto", newton_cg: bool | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Which path solves each concept, from its number of rows (weight > 0):
    masks (dual, cg) over the concepts; the others are solved by the direct
    primal Newton.  ``newton_cg`` None applies the module's rule (CG_MIN_*) when
    ``space`` is "auto" (an explicit space keeps the direct solver), True sends
    every primal concept to Newton-CG, False none."""
    n_rows = np.asarray(n_rows)
    dual = (n_rows <= n_columns) if space == "auto" else np.full(len(n_rows), space == "dual")
    primal = ~dual
    if newton_cg is None and space != "auto":
        cg = np.zeros_like(primal)
    elif newton_cg is None:
        wide = primal & (n_columns >= CG_MIN_COLUMNS) & (n_rows >= CG_MIN_ROW_SHARE * n_total_rows)
        cg = wide if wide.sum() >= CG_MIN_CONCEPTS else np.zeros_like(wide)
    else:
        cg = primal & bool(newton_cg)
    return dual, cg


def fit_logistic_batched(
    X: np.ndarray,
    Y: np.ndarray,
    S: np.ndarray,
    *,
    C: float,
    max_iter: int = 100,
    tol: float = 1e-6,
    space: Literal["auto", "dual", "primal"] = "auto",
    newton_cg: bool | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Fit K logistic regressions on the shared X (N x d): returns coef (K x d)
    and intercept (K,), float64.

    Y (K x N) holds 0/1 labels, S (K x N) sample weights (0 = row not used by that
    concept).  Each concept needs a positive and a negative row of weight > 0.
    Rows of weight 0 do not enter the objective.  ``space="auto"`` solves a
    concept in the dual when it has at most d rows, else in the primal, by
    Newton-CG where the problem is large enough (`newton_paths`; ``newton_cg``
    True or False forces or forbids it).  ``tol`` bounds half the Newton
    decrement (an estimate of f - f*) relative to max(1, |f|); a concept below
    it takes one last full (third-order) step, which cubes that error
    (Newton-CG: a second-order step from a stricter test, `udm.models.solvers.newton_cg`).
    Threads: BLAS's (threadpoolctl in the caller).
    """
    X, Y, S = _check(X, Y, S)
    if C <= 0:
        raise ValueError(f"C must be > 0, got {C}")
    if space not in ("auto", "dual", "primal"):
        raise ValueError(f"space must be 'auto', 'dual' or 'primal', got {space!r}")
    if not (isinstance(max_iter, (int, np.integer)) and max_iter >= 1):
        raise ValueError(f"max_iter must be a positive integer, got {max_iter!r}")
    N, d = X.shape
    K = Y.shape[0]
    dual, cg = newton_paths((S > 0).sum(axis=1), d, N, space, newton_cg)
    direct = ~cg
    coef, intercept = np.zeros((K, d)), np.zeros(K)
    converged, errors = np.ones(K, bool), np.zeros(K, np.int64)
    if direct.all():  # the usual case: no copies of Y and S
        coef, intercept, converged, errors = _fit_direct(X, Y, S, dual, C, tol, max_iter)
    elif direct.any():
        coef[direct], intercept[direct], converged[direct], errors[direct] = _fit_direct(
            X, Y[direct], S[direct], dual[direct], C, tol, max_iter
        )
    if cg.any():
        coef[cg], intercept[cg], converged[cg] = truncated_newton.fit_concepts(X, Y[cg], S[cg], C, tol, max_iter)
    if errors.any():
        raise FloatingPointError(
            f"the Newton systems of concepts {np.flatnonzero(errors)[:10].tolist()} are not positive definite "
            "(NaN or inf in the data?)"
        )
    if not converged.all():
        warnings.warn(
            f"{int((~converged).sum())} of {K} logistic regressions did not converge in {max_iter} Newton steps "
            f"(concepts {np.flatnonzero(~converged)[:10].tolist()})",
            RuntimeWarning,
            stacklevel=2,
        )
    return coef, intercept


def _fit_direct(X, Y, S, dual, C, tol, max_iter):
    """The compiled direct Newton (`udm.models.solvers.newton`): coef, intercept,
    converged and error flags."""
    N = X.shape[0]
    G = X @ X.T if dual.any() and N * N <= MAX_GRAM_ENTRIES else np.empty((0, 0))
    compiling, start = announce_compile(), time.perf_counter()
    result = newton.fit_concepts(
        np.ascontiguousarray(X),
        G,
        np.ascontiguousarray(Y),
        np.ascontiguousarray(S),
        np.ascontiguousarray(dual),
        float(C),
        float(tol),
        int(max_iter),
        bool(_THIRD_ORDER),
    )
    if compiling:
        log.info("the classifier solver is compiled (%.0f s with its first fits)", time.perf_counter() - start)
    return result


def fit_logistic_sklearn(
    X: np.ndarray,
    Y: np.ndarray,
    S: np.ndarray,
    *,
    C: float,
    max_iter: int = 1000,
    tol: float = 1e-8,
) -> tuple[np.ndarray, np.ndarray]:
    """Reference: one scikit-learn ``LogisticRegression`` (L2, lbfgs) per concept,
    with ``sample_weight = S`` on the rows where S > 0."""
    from sklearn.linear_model import LogisticRegression

    X, Y, S = _check(X, Y, S)
    coef = np.zeros((Y.shape[0], X.shape[1]))
    intercept = np.zeros(Y.shape[0])
    for k in range(Y.shape[0]):
        rows = S[k] > 0
        model = LogisticRegression(C=C, solver="lbfgs", max_iter=max_iter, tol=tol)
        model.fit(X[rows], Y[k, rows].astype(int), sample_weight=S[k, rows])
        coef[k] = model.coef_[0]
        intercept[k] = model.intercept_[0]
    return coef, intercept
