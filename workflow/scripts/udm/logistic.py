"""Many binary logistic regressions on one shared design matrix, solved together.

Every concept c minimizes scikit-learn's L2 objective (intercept not penalized)

    f_c(w, b) = 0.5 * ||w||^2 + C * sum_i s_ci * logloss(y_ci, x_i . w + b)

where ``s_ci`` is the sample weight of row i for concept c (0 = the row is not in
the concept's training set).  All concepts share X, so the batched Newton solver
works in whichever space is smaller:

* dual (N rows <= d columns): the optimum and every Newton iterate started at
  w = 0 lie in the row space of X, so w = X^T alpha.  The d x d block of the
  Hessian is inverted with the Woodbury identity through the N x N matrix
  M = I + C R G R (G = X X^T shared, R = diag(sqrt(s p (1-p)))), which is SPD with
  eigenvalues >= 1; the unpenalized intercept is handled by a Schur complement.
* primal (N > d): the exact (d+1) x (d+1) Hessian, batched Cholesky.

A backtracking (Armijo) line search makes every step decrease f, so the solver
converges from any start.  `fit_logistic_sklearn` is the reference (one
scikit-learn lbfgs fit per concept) used by the tests and selectable in config.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import torch

# concepts solved per chunk: bounds memory at about chunk * N^2 * 8 bytes * a few
DEFAULT_CHUNK = 256


def class_weights(Y: np.ndarray, included: np.ndarray, mode: Literal["balanced"] | None) -> np.ndarray:
    """Sample weights S (K x N) for labels Y (K x N, 0/1) and an inclusion mask.

    ``"balanced"`` follows scikit-learn's ``compute_class_weight``: a row of class
    k gets n_included / (2 * n_included_of_class_k); ``None`` gives 1.  Excluded
    rows get 0.
    """
    Y = np.asarray(Y)
    inc = np.asarray(included, dtype=bool)
    if Y.shape != inc.shape:
        raise ValueError(f"Y {Y.shape} and included {inc.shape} differ in shape")
    S = inc.astype(np.float64)
    if mode is None:
        return S
    if mode != "balanced":
        raise ValueError(f"class_weight must be 'balanced' or None, got {mode!r}")
    pos = (Y == 1) & inc
    neg = (Y != 1) & inc
    n = inc.sum(axis=1, keepdims=True).astype(np.float64)
    n_pos = pos.sum(axis=1, keepdims=True)
    n_neg = neg.sum(axis=1, keepdims=True)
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


def objective(X: np.ndarray, Y: np.ndarray, S: np.ndarray, coef: np.ndarray, intercept: np.ndarray, *, C: float) -> np.ndarray:
    """f_c(w_c, b_c) for every concept (K values), the quantity both solvers minimize."""
    X, Y, S = _check(X, Y, S)
    m = np.asarray(coef, dtype=np.float64) @ X.T + np.asarray(intercept, dtype=np.float64)[:, None]
    loss = np.logaddexp(0.0, m) - Y * m
    return 0.5 * (np.asarray(coef, dtype=np.float64) ** 2).sum(axis=1) + C * (S * loss).sum(axis=1)


def predict_proba(X: np.ndarray, coef: np.ndarray, intercept: np.ndarray) -> np.ndarray:
    """P(y = 1) for every concept and row: K x N."""
    m = np.asarray(coef, dtype=np.float64) @ np.asarray(X, dtype=np.float64).T
    m += np.asarray(intercept, dtype=np.float64)[:, None]
    return 1.0 / (1.0 + np.exp(-m))


def _loss_sum(m: torch.Tensor, Y: torch.Tensor, S: torch.Tensor, C: float) -> torch.Tensor:
    return C * (S * (torch.nn.functional.softplus(m) - Y * m)).sum(dim=1)


def _line_search(
    f0: torch.Tensor,
    decrement: torch.Tensor,
    value_at: "callable",
    active: torch.Tensor,
    max_halvings: int = 50,
) -> torch.Tensor:
    """Per-concept Armijo backtracking: the largest t in 1, 1/2, ... with
    f(t) <= f0 - 1e-4 * t * decrement.  Concepts that find no such t (only at
    round-off level, i.e. converged) get t = 0."""
    t = torch.ones_like(f0)
    done = ~active
    for _ in range(max_halvings):
        ok = value_at(t) <= f0 - 1e-4 * t * decrement
        done = done | ok
        if bool(done.all()):
            break
        t = torch.where(done, t, 0.5 * t)
    return torch.where(done & active, t, torch.zeros_like(t))


def _fit_dual(X, Y, S, C, max_iter, tol):
    """Newton in alpha (w = X^T alpha) with Woodbury + Schur solves; see module doc."""
    K, N = Y.shape
    G = X @ X.T  # N x N, shared by all concepts
    pos = (S * Y).sum(1)
    neg = (S * (1 - Y)).sum(1)
    alpha = torch.zeros((K, N), dtype=X.dtype)
    b = torch.log(pos / neg)
    eye = torch.eye(N, dtype=X.dtype)
    active = torch.ones(K, dtype=torch.bool)

    def parts(alpha, b):
        Ga = alpha @ G  # K x N (G symmetric)
        m = Ga + b[:, None]
        f = 0.5 * (alpha * Ga).sum(1) + _loss_sum(m, Y, S, C)
        return Ga, m, f

    Ga, m, f = parts(alpha, b)
    for _ in range(max_iter):
        p = torch.sigmoid(m)
        e = C * S * (p - Y)  # gradient of the loss part w.r.t. the margins
        dvec = S * p * (1 - p)
        r = torch.sqrt(dvec)
        M = eye + C * (r[:, :, None] * G[None] * r[:, None, :])
        L, info = torch.linalg.cholesky_ex(M)
        # right-hand sides in alpha coordinates: gradient (alpha + e) and C*d (column of H for b)
        V = torch.stack([alpha + e, C * dvec], dim=2)  # K x N x 2
        GV = torch.einsum("ij,kjr->kir", G, V)
        Z = torch.cholesky_solve(r[:, :, None] * GV, L)
        Z = V - C * r[:, :, None] * Z  # A^{-1} applied, in alpha coordinates
        z1, z2 = Z[..., 0], Z[..., 1]
        Gz1 = z1 @ G
        Gz2 = z2 @ G
        gb = e.sum(1)
        schur = C * dvec.sum(1) - C * (dvec * Gz2).sum(1)
        schur = torch.clamp(schur, min=1e-300)
        db = (gb - C * (dvec * Gz1).sum(1)) / schur
        dalpha = z1 - z2 * db[:, None]
        Gda = Gz1 - Gz2 * db[:, None]  # G @ dalpha
        # Newton decrement g^T H^{-1} g, in alpha coordinates
        decrement = ((alpha + e) * Gda).sum(1) + gb * db
        active = active & (0.5 * decrement > tol * torch.clamp(f.abs(), min=1.0)) & (info == 0)
        if not bool(active.any()):
            break
        dm = Gda + db[:, None]
        aGa = (alpha * Ga).sum(1)
        aGd = (alpha * Gda).sum(1)
        dGd = (dalpha * Gda).sum(1)

        def value_at(t):
            mt = m - t[:, None] * dm
            return 0.5 * (aGa - 2 * t * aGd + t * t * dGd) + _loss_sum(mt, Y, S, C)

        t = _line_search(f, decrement, value_at, active)
        alpha = alpha - t[:, None] * dalpha
        b = b - t * db
        Ga, m, f = parts(alpha, b)
    return alpha @ X, b


def _fit_primal(X, Y, S, C, max_iter, tol):
    """Newton with the exact (d+1) x (d+1) Hessian, intercept last and unpenalized."""
    K, N = Y.shape
    d = X.shape[1]
    X1 = torch.cat([X, torch.ones((N, 1), dtype=X.dtype)], dim=1)
    P = torch.eye(d + 1, dtype=X.dtype)
    P[d, d] = 0.0
    pos = (S * Y).sum(1)
    neg = (S * (1 - Y)).sum(1)
    theta = torch.zeros((K, d + 1), dtype=X.dtype)
    theta[:, d] = torch.log(pos / neg)
    active = torch.ones(K, dtype=torch.bool)

    def value(theta):
        m = theta @ X1.T
        return m, 0.5 * (theta[:, :d] ** 2).sum(1) + _loss_sum(m, Y, S, C)

    m, f = value(theta)
    for _ in range(max_iter):
        p = torch.sigmoid(m)
        g = C * (S * (p - Y)) @ X1 + theta @ P
        dvec = C * S * p * (1 - p)
        H = torch.einsum("ni,kn,nj->kij", X1, dvec, X1) + P
        L, info = torch.linalg.cholesky_ex(H)
        step = torch.cholesky_solve(g[:, :, None], L)[..., 0]
        decrement = (g * step).sum(1)
        active = active & (0.5 * decrement > tol * torch.clamp(f.abs(), min=1.0)) & (info == 0)
        if not bool(active.any()):
            break
        dm = step @ X1.T

        def value_at(t):
            th = theta[:, :d] - t[:, None] * step[:, :d]
            return 0.5 * (th**2).sum(1) + _loss_sum(m - t[:, None] * dm, Y, S, C)

        t = _line_search(f, decrement, value_at, active)
        theta = theta - t[:, None] * step
        m, f = value(theta)
    return theta[:, :d], theta[:, d]


def fit_logistic_batched(
    X: np.ndarray,
    Y: np.ndarray,
    S: np.ndarray,
    *,
    C: float,
    max_iter: int = 100,
    tol: float = 1e-10,
    space: Literal["auto", "dual", "primal"] = "auto",
    chunk: int = DEFAULT_CHUNK,
) -> tuple[np.ndarray, np.ndarray]:
    """Fit K logistic regressions on the shared X (N x d): returns coef (K x d)
    and intercept (K,), float64.

    Y (K x N) holds 0/1 labels, S (K x N) sample weights (0 = row not used by that
    concept).  Each concept needs a positive and a negative row of weight > 0.
    ``tol`` bounds half the Newton decrement (an estimate of f - f*) relative to
    max(1, |f|).  ``space="auto"`` solves in the dual when N <= d, else primal.
    Threads: torch's (set `torch.set_num_threads` in the caller).
    """
    X, Y, S = _check(X, Y, S)
    if C <= 0:
        raise ValueError(f"C must be > 0, got {C}")
    N, d = X.shape
    if space == "auto":
        space = "dual" if N <= d else "primal"
    if space not in ("dual", "primal"):
        raise ValueError(f"space must be 'auto', 'dual' or 'primal', got {space!r}")
    solve = _fit_dual if space == "dual" else _fit_primal
    Xt = torch.from_numpy(X)
    coefs, intercepts = [], []
    for start in range(0, Y.shape[0], chunk):
        sl = slice(start, start + chunk)
        w, b = solve(Xt, torch.from_numpy(Y[sl]), torch.from_numpy(S[sl]), float(C), max_iter, tol)
        coefs.append(w.numpy())
        intercepts.append(b.numpy())
    if not coefs:
        return np.zeros((0, d)), np.zeros(0)
    return np.concatenate(coefs), np.concatenate(intercepts)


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
