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
* primal (N > d): the exact (d+1) x (d+1) Hessian, batched Cholesky.  For
  large d it is formed from its block lower triangle, and where forming it
  dominates a step (n (d+1)^2 >= 1e8), steps get Chebyshev's third-order
  correction, which reuses the factorization.

Newton systems are factored in float32 (falling back to float64 where that is
not accurate enough) while gradients, objectives and the line search stay in
float64.  The step size along each Newton direction comes from a few 1-D Newton
steps on f (far from the optimum the best step is 2-3 times Newton's), guarded
by Armijo backtracking, so every step decreases f and the solver converges
from any start.  `fit_logistic_sklearn` is the reference (one
scikit-learn lbfgs fit per concept) used by the tests and selectable in config.
"""

from __future__ import annotations

import warnings
from typing import Literal

import numpy as np
import torch

# at most this many concepts per batch, and at most this many float64 elements in
# a batch's main tensor (K x n x n): small batches stay in cache, while big fresh
# allocations page-fault and made the solver several times slower
DEFAULT_CHUNK = 64
DEFAULT_BUDGET = 300_000
# primal batches whose Hessian costs at least this many multiply-adds per concept
# (n (d+1)^2) take Chebyshev steps: 15-20% fewer Newton steps there, while on
# smaller problems the extra solve costs more than the saved factorizations
THIRD_ORDER_MIN_WORK = 10**8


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
    # exp overflows to inf for very negative margins, which correctly gives 0
    with np.errstate(over="ignore"):
        return 1.0 / (1.0 + np.exp(-m))


def _loss_sum(m: torch.Tensor, Y: torch.Tensor, S: torch.Tensor, C: float) -> torch.Tensor:
    return C * (S * (torch.nn.functional.softplus(m) - Y * m)).sum(dim=1)


class _Ray:
    """The objective of every concept along its step: f(t) at (w, b) - t * step.

    The penalty is a quadratic in t, 0.5 * (q0 - 2 t q1 + t^2 q2), and the margins
    move linearly, m - t dm, so f, f' and f'' along the ray cost O(K n) each."""

    def __init__(self, q0, q1, q2, m, dm, Y, S, C):
        self.q0, self.q1, self.q2, self.m, self.dm, self.Y, self.S, self.C = q0, q1, q2, m, dm, Y, S, C

    def value(self, t: torch.Tensor) -> torch.Tensor:
        penalty = 0.5 * (self.q0 - 2 * t * self.q1 + t * t * self.q2)
        return penalty + _loss_sum(self.m - t[:, None] * self.dm, self.Y, self.S, self.C)

    def minimizer(self, t: torch.Tensor, steps: int) -> torch.Tensor:
        """A few 1-D Newton steps on the convex f(t), from t, kept within [0, 16]."""
        w = self.C * self.S * self.dm
        w2 = w * self.dm
        offset = self.q1 - (w * self.Y).sum(1)
        for _ in range(steps):
            p = torch.sigmoid(self.m - t[:, None] * self.dm)
            slope = t * self.q2 - offset - (w * p).sum(1)
            curvature = self.q2 + (w2 * (p - p * p)).sum(1)
            t = torch.clamp(t - slope / torch.clamp(curvature, min=1e-300), 0.0, 16.0)
        return t


def _line_search(f0: torch.Tensor, decrement: torch.Tensor, ray: _Ray, active: torch.Tensor, max_halvings: int = 50) -> torch.Tensor:
    """Per-concept step size along the Newton direction.

    Far from the optimum the best step is often 2-3 times the Newton step, so
    a few 1-D Newton steps on f(t) from t = 1 come first; near the optimum they
    return t ~ 1, which keeps Newton's quadratic convergence.  That t is kept if
    it satisfies Armijo; otherwise Armijo backtracking from 1 (the largest t in
    1, 1/2, ... with f(t) <= f0 - 1e-4 * t * decrement).  Inactive concepts, and
    those that find no such t (only at round-off level, i.e. converged), get
    t = 0."""
    one = torch.ones_like(f0)
    t_best = ray.minimizer(one, steps=2)
    good = ray.value(t_best) <= f0 - 1e-4 * t_best * decrement
    t = active.to(f0.dtype)
    done = ~active | good
    for _ in range(max_halvings):
        if bool(done.all()):
            break
        ok = ray.value(t) <= f0 - 1e-4 * t * decrement
        done = done | ok
        t = torch.where(done, t, 0.5 * t)
    t = torch.where(good, t_best, t)
    return torch.where(done & active, t, torch.zeros_like(t))


def _step_sizes(f, decrement, slope, active, tol, ray):
    """Step sizes and the concepts still active after this step.

    `decrement` is the Newton decrement g^T H^-1 g (about 2 (f - f*)), `slope`
    the directional derivative g^T s of the step s actually taken.  A concept
    whose half decrement is below tol * max(1, |f|) takes the full step once
    more (the error is squared, cubed with Chebyshev steps, or multiplied by
    about cond * 6e-8 with a float32 factor) and stops; the others take a
    line-searched step."""
    small = 0.5 * decrement <= tol * torch.clamp(f.abs(), min=1.0)
    finishing = active & small
    active = active & ~small
    t = _line_search(f, slope, ray, active) if bool(active.any()) else torch.zeros_like(f)
    t = torch.where(finishing, torch.ones_like(t), t)
    return t, active


def _chebyshev_step(newton: torch.Tensor, correction: torch.Tensor, g: torch.Tensor, decrement: torch.Tensor):
    """Chebyshev's step s = s_N + H^-1 T[s_N, s_N] / 2 where it is a descent
    direction (per concept), else Newton's s_N; returns the step and g^T s.

    T is the loss's third derivative along the margins' change dm:
    T[s, s] = X1^T (C s p (1 - p) (1 - 2p) dm^2).  Applying H^-1 to it reuses the
    step's factorization, so the correction costs two matrix-vector products and
    a triangular solve, and it makes Newton's quadratic convergence cubic."""
    step = newton + 0.5 * correction
    slope = (g * step).sum(1)
    better = slope > 0
    return torch.where(better[:, None], step, newton), torch.where(better, slope, decrement)


def _newton_direction(direction: "callable", active: torch.Tensor, dtype: torch.dtype) -> tuple[tuple, torch.dtype]:
    """``direction(dtype)``, with its Newton system factored in float32 unless
    that is not accurate enough; returns the result and the dtype to use next.

    The factor only shapes the step: gradients, objective values and the line
    search stay in float64, so a float32 factor gives an inexact Newton step
    that converges to the same float64 optimum (each step's error is multiplied
    by about cond * 6e-8 on top of Newton's squaring), at half the cost.  If a
    float32 factorization fails or a step is not a descent direction, the
    batch is redone, and continues, in float64.  ``direction`` returns (info,
    decrement, ...), info being the Cholesky status per concept."""
    out = direction(dtype)
    info, decrement = out[0], out[1]
    if dtype != torch.float64 and bool((active & ((info != 0) | ~(decrement > 0))).any()):
        dtype = torch.float64
        out = direction(dtype)
    if bool((active & (out[0] != 0)).any()):
        raise FloatingPointError("a Newton system is not positive definite (NaN or inf in the data?)")
    return out, dtype


def _fit_dual(G, Y, S, C, max_iter, tol):
    """Newton in alpha (w = X^T alpha) with Woodbury + Schur solves; see module doc.

    G is the batch of per-concept Gram matrices (K x n x n) of the rows kept for
    each concept; returns alpha (K x n), b (K) and the still-unconverged mask."""
    K, n = Y.shape
    G_in = {torch.float64: G, torch.float32: G.to(torch.float32)}
    pos = (S * Y).sum(1)
    neg = (S * (1 - Y)).sum(1)
    alpha = torch.zeros((K, n), dtype=G.dtype)
    b = torch.log(pos / neg)
    active = torch.ones(K, dtype=torch.bool)
    Ga = torch.zeros_like(alpha)  # G @ alpha, kept up to date
    m = Ga + b[:, None]
    f = _loss_sum(m, Y, S, C)
    dtype = torch.float32  # of the Newton systems; see _newton_direction
    for _ in range(max_iter):
        p = torch.sigmoid(m)
        e = C * S * (p - Y)  # gradient of the loss part w.r.t. the margins
        dvec = S * p * (1 - p)
        r = torch.sqrt(C * dvec)

        def direction(dtype):
            # M = I + R G R with R = diag(sqrt(C d)): SPD, eigenvalues >= 1
            rr = r.to(dtype)
            M = torch.bmm(rr[:, :, None], rr[:, None, :]).mul_(G_in[dtype])
            M.diagonal(dim1=1, dim2=2).add_(1.0)
            L, info = torch.linalg.cholesky_ex(M)
            # A^{-1} X^T v = X^T (v - R M^{-1} R G v) for the two right-hand sides
            # v = alpha + e (the gradient) and v = C d (the Hessian's column for b)
            V = torch.stack([alpha + e, C * dvec], dim=2)  # K x n x 2
            RGV = (r[:, :, None] * torch.bmm(G, V)).to(dtype)
            Z = V - r[:, :, None] * torch.cholesky_solve(RGV, L).to(G.dtype)
            GZ = torch.bmm(G, Z)
            z1, z2, Gz1, Gz2 = Z[..., 0], Z[..., 1], GZ[..., 0], GZ[..., 1]
            # Schur complement for the unpenalized intercept
            gb = e.sum(1)
            schur = torch.clamp(C * (dvec.sum(1) - (dvec * Gz2).sum(1)), min=1e-300)
            db = (gb - C * (dvec * Gz1).sum(1)) / schur
            dalpha = z1 - z2 * db[:, None]
            Gda = Gz1 - Gz2 * db[:, None]
            decrement = ((alpha + e) * Gda).sum(1) + gb * db  # g^T H^{-1} g
            return info, decrement, dalpha, Gda, db

        (_, decrement, dalpha, Gda, db), dtype = _newton_direction(direction, active, dtype)
        dm = Gda + db[:, None]
        ray = _Ray((alpha * Ga).sum(1), (alpha * Gda).sum(1), (dalpha * Gda).sum(1), m, dm, Y, S, C)
        t, active = _step_sizes(f, decrement, decrement, active, tol, ray)
        alpha = alpha - t[:, None] * dalpha
        Ga = Ga - t[:, None] * Gda
        b = b - t * db
        m = Ga + b[:, None]
        f = 0.5 * (alpha * Ga).sum(1) + _loss_sum(m, Y, S, C)
        if not bool(active.any()):
            break
    return alpha, b, active


def _weighted_gram(X: torch.Tensor, weight: torch.Tensor, block: int = 256) -> torch.Tensor:
    """X^T diag(weight) X for a batch (K x n x d -> K x d x d).

    For large d only the block lower triangle is multiplied out and mirrored:
    about 40% fewer flops than one full bmm, and this product is what a primal
    Newton step with n >> d spends its time on."""
    K, n, d = X.shape
    Xw = weight.unsqueeze(2) * X
    if d < 2 * block:
        return torch.bmm(X.transpose(1, 2), Xw)
    H = torch.empty((K, d, d), dtype=X.dtype)
    for a in range(0, d, block):
        b = min(a + block, d)
        rows = torch.bmm(X[:, :, a:b].transpose(1, 2), Xw[:, :, :b])  # H[a:b, :b]
        H[:, a:b, :b] = rows
        H[:, :a, a:b] = rows[:, :, :a].transpose(1, 2)
    return H


def _fit_primal(X1, Y, S, C, max_iter, tol, third_order):
    """Newton with the exact (d+1) x (d+1) Hessian, intercept last and unpenalized.

    X1 is the batch of per-concept rows with a trailing column of ones (K x n x d+1);
    returns theta = [w, b] (K x d+1) and the still-unconverged mask.  With
    `third_order`, steps get Chebyshev's correction (see _chebyshev_step)."""
    K, n, d1 = X1.shape
    d = d1 - 1
    X1_in = {torch.float64: X1, torch.float32: X1.to(torch.float32)}
    pos = (S * Y).sum(1)
    neg = (S * (1 - Y)).sum(1)
    theta = torch.zeros((K, d1), dtype=X1.dtype)
    theta[:, d] = torch.log(pos / neg)
    active = torch.ones(K, dtype=torch.bool)
    X1T = X1.transpose(1, 2)

    def margins(th):
        return torch.bmm(X1, th.unsqueeze(2)).squeeze(2)

    m = margins(theta)
    f = _loss_sum(m, Y, S, C)
    dtype = torch.float32  # of the Newton systems; see _newton_direction
    for _ in range(max_iter):
        p = torch.sigmoid(m)
        g = torch.bmm(X1T, (C * S * (p - Y)).unsqueeze(2)).squeeze(2)
        g[:, :d] += theta[:, :d]
        weight = C * S * p * (1 - p)

        def direction(dtype):
            H = _weighted_gram(X1_in[dtype], weight.to(dtype))
            H.diagonal(dim1=1, dim2=2)[:, :d].add_(1.0)
            L, info = torch.linalg.cholesky_ex(H)

            def solve(v):
                return torch.cholesky_solve(v.to(dtype).unsqueeze(2), L).squeeze(2).to(g.dtype)

            step = solve(g)
            return info, (g * step).sum(1), step, solve

        (_, decrement, step, solve), dtype = _newton_direction(direction, active, dtype)
        slope = decrement
        if third_order:
            dm = margins(step)
            third = weight * (1 - 2 * p) * dm * dm
            correction = solve(torch.bmm(X1T, third.unsqueeze(2)).squeeze(2))
            step, slope = _chebyshev_step(step, correction, g, decrement)
        dm = margins(step)
        w, sw = theta[:, :d], step[:, :d]
        ray = _Ray((w * w).sum(1), (w * sw).sum(1), (sw * sw).sum(1), m, dm, Y, S, C)
        t, active = _step_sizes(f, decrement, slope, active, tol, ray)
        theta = theta - t[:, None] * step
        m = m - t[:, None] * dm
        f = 0.5 * (theta[:, :d] ** 2).sum(1) + _loss_sum(m, Y, S, C)
        if not bool(active.any()):
            break
    return theta, active


def _chunks(n_rows: np.ndarray, per_concept: np.ndarray, chunk: int, budget: int) -> list[np.ndarray]:
    """Concept indices grouped so that concepts of similar row counts are solved
    together (little padding) and a batch's main tensor stays within `budget`
    float64 elements (small batches stay in cache; large ones page-fault)."""
    order = np.argsort(n_rows, kind="stable")
    out, current = [], []
    for k in order:
        # concepts come in increasing size, so the newest one sets the padded size
        if current and (len(current) >= chunk or (len(current) + 1) * per_concept[k] > budget):
            out.append(np.array(current))
            current = []
        current.append(k)
    if current:
        out.append(np.array(current))
    return out


def fit_logistic_batched(
    X: np.ndarray,
    Y: np.ndarray,
    S: np.ndarray,
    *,
    C: float,
    max_iter: int = 100,
    tol: float = 1e-8,
    space: Literal["auto", "dual", "primal"] = "auto",
    chunk: int = DEFAULT_CHUNK,
    budget: int = DEFAULT_BUDGET,
) -> tuple[np.ndarray, np.ndarray]:
    """Fit K logistic regressions on the shared X (N x d): returns coef (K x d)
    and intercept (K,), float64.

    Y (K x N) holds 0/1 labels, S (K x N) sample weights (0 = row not used by that
    concept).  Each concept needs a positive and a negative row of weight > 0.
    Rows of weight 0 do not enter the objective, so each concept is solved on its
    own included rows only; concepts with similar row counts n are batched
    together (padded with weight-0 rows).  ``space="auto"`` solves a batch in the
    dual when n <= d, else in the primal.  ``tol`` bounds half the Newton decrement
    (an estimate of f - f*) relative to max(1, |f|); a converged concept takes one
    last full Newton step.  `chunk`/`budget` only bound batch sizes.  Threads: torch's (set
    `torch.set_num_threads` in the caller).
    """
    X, Y, S = _check(X, Y, S)
    if C <= 0:
        raise ValueError(f"C must be > 0, got {C}")
    if space not in ("auto", "dual", "primal"):
        raise ValueError(f"space must be 'auto', 'dual' or 'primal', got {space!r}")
    N, d = X.shape
    K = Y.shape[0]
    coef = np.zeros((K, d))
    intercept = np.zeros(K)
    if K == 0:
        return coef, intercept
    included = S > 0
    n_rows = included.sum(axis=1)
    dual = (n_rows <= d) if space == "auto" else np.full(K, space == "dual")
    per_concept = np.where(dual, n_rows**2, n_rows * (d + 1) + (d + 1) ** 2)
    Xt = torch.from_numpy(X)
    G = Xt @ Xt.T if dual.any() else None  # shared by every dual batch
    unconverged = np.zeros(K, dtype=bool)
    for part in (np.flatnonzero(dual), np.flatnonzero(~dual)):
        for ks in _chunks(n_rows[part], per_concept[part], chunk, budget):
            ks = part[ks]
            coef[ks], intercept[ks], unconverged[ks] = _solve_batch(
                Xt, G if dual[ks[0]] else None, Y[ks], S[ks], float(C), max_iter, tol
            )
    if unconverged.any():
        warnings.warn(
            f"{int(unconverged.sum())} of {K} logistic regressions did not converge in {max_iter} Newton steps "
            f"(concepts {np.flatnonzero(unconverged)[:10].tolist()})",
            RuntimeWarning,
            stacklevel=2,
        )
    return coef, intercept


def _solve_batch(Xt, G, Y, S, C, max_iter, tol) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One batch on its concepts' included rows; dual when the Gram matrix G is given.
    Returns coef, intercept and which concepts did not converge within max_iter."""
    N, d = Xt.shape
    included = S > 0
    n = int(included.sum(axis=1).max())
    # included rows first (in original order), weight-0 rows as padding
    idx = torch.from_numpy(np.argsort(~included, axis=1, kind="stable")[:, :n])
    Yk = torch.from_numpy(Y).gather(1, idx)
    Sk = torch.from_numpy(S).gather(1, idx)
    if G is not None:
        alpha, b, unconverged = _fit_dual(G[idx[:, :, None], idx[:, None, :]], Yk, Sk, C, max_iter, tol)
        full = torch.zeros((len(Y), N), dtype=Xt.dtype).scatter_(1, idx, alpha)
        return (full @ Xt).numpy(), b.numpy(), unconverged.numpy()
    Xk = Xt[idx]
    X1 = torch.cat([Xk, torch.ones((*Xk.shape[:2], 1), dtype=Xt.dtype)], dim=2)
    # the correction pays off where forming the Hessian dominates a step
    third_order = n * (d + 1) ** 2 >= THIRD_ORDER_MIN_WORK
    theta, unconverged = _fit_primal(X1, Yk, Sk, C, max_iter, tol, third_order)
    return theta[:, :d].numpy(), theta[:, d].numpy(), unconverged.numpy()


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
