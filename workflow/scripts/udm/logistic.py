"""Many binary logistic regressions on one shared design matrix, solved together.

Every concept c minimizes scikit-learn's L2 objective (intercept not penalized)

    f_c(w, b) = 0.5 * ||w||^2 + C * sum_i s_ci * logloss(y_ci, x_i . w + b)

where ``s_ci`` is the sample weight of row i for concept c (0 = the row is not in
the concept's training set).  All concepts share X, so the batched Newton solver
keeps every concept's margins, gradients and steps over the shared N rows and
gets them from matrix products with X (or G = X X^T) for all concepts at once;
only the Newton systems are per concept.  A concept is solved in whichever
space is smaller:

* dual (n rows <= d columns): the optimum and every Newton iterate started at
  w = 0 lie in the row space of the concept's rows, so w = X^T alpha.  The
  Newton system is the concept's n x n Gram block plus a diagonal (see
  _DualSystems); the unpenalized intercept is handled by a Schur complement.
* primal (n > d): the exact (d+1) x (d+1) Hessian from the concept's rows.

Concepts are sorted by row count and factored in slices (batched Cholesky) with
little padding.  Newton systems are factored in float32 (falling back to
float64 where that is not accurate enough) while gradients, objectives and the
line search stay in float64.  Every step is Chebyshev's third-order step, which
reuses the Newton step's factorization.  The step size along it comes from a
few 1-D Newton steps on f (far from the optimum the best step is 2-3 times
Newton's), guarded by Armijo backtracking, so every step decreases f and the
solver converges from any start.  `fit_logistic_sklearn` is the reference (one
scikit-learn lbfgs fit per concept) used by the tests and selectable in config.
"""
from __future__ import annotations

import warnings
from typing import Literal

import numpy as np
import torch

# at most this many concepts per slice, and at most this many elements in a
# slice's main tensor (k x n x n): small slices stay in cache, while big fresh
# allocations page-fault and made the solver several times slower
DEFAULT_CHUNK = 64
DEFAULT_BUDGET = 300_000
# third-order (Chebyshev) steps; off only to compare with plain Newton in tests
_THIRD_ORDER = True
# a float32-factored Newton step must solve its system to this relative
# residual; worse, and the slice is refactored (and continues) in float64, so
# a concept's last step still leaves at most ~1e-6 of its error.  On the
# default data residuals reach 2e-3: 7 of 181 slice-steps are redone
MAX_RESIDUAL = 1e-3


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
    # t = 0 (the minimizer clamped where f is far from quadratic) passes Armijo trivially
    good = (t_best > 0) & (ray.value(t_best) <= f0 - 1e-4 * t_best * decrement)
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


def _cholesky_solve(L: torch.Tensor, B: torch.Tensor) -> torch.Tensor:
    """(L L^T)^-1 B for a batch of lower factors, by two triangular solves
    (cheaper here than torch.cholesky_solve, which copies L)."""
    return torch.linalg.solve_triangular(L.mT, torch.linalg.solve_triangular(L, B, upper=False), upper=True)


def _chebyshev(step, correction, slope_of):
    """Chebyshev's step s = s_N + H^-1 T[s_N, s_N] / 2 where it is a descent
    direction, else Newton's s_N; returns the step and its slope g^T s.

    T is the loss's third derivative along the margins' change dm,
    T[s, s] = X1^T (C s p (1 - p) (1 - 2p) dm^2).  Applying H^-1 to it reuses the
    step's factorization, so it costs a solve, not a factorization, and it makes
    Newton's quadratic convergence cubic: 15-20% fewer steps.  `step` and
    `correction` are tuples of tensors (K x ... each); `slope_of` gives g^T s."""
    newton_slope = slope_of(*step)
    cheb = tuple(s + 0.5 * c for s, c in zip(step, correction))
    slope = slope_of(*cheb)
    better = slope > 0
    pick = tuple(torch.where(better.view(-1, *([1] * (s.dim() - 1))), c, s) for s, c in zip(step, cheb))
    return pick, torch.where(better, slope, newton_slope)


class _Slice:
    """Concepts a:b of the size-sorted order, factored together: each one's
    included rows first (in original order), then excluded rows as padding up
    to the slice's largest row count n."""

    def __init__(self, a: int, b: int, included: np.ndarray):
        self.a, self.b = a, b
        inc = included[a:b]
        self.n = int(inc.sum(axis=1).max())
        idx = np.argsort(~inc, axis=1, kind="stable")[:, : self.n]
        self.idx = torch.from_numpy(np.ascontiguousarray(idx))
        self.pad = torch.from_numpy(~np.take_along_axis(inc, idx, axis=1))
        self.dtype = torch.float32  # of its Newton systems; see _refactor


def _slices(included: np.ndarray, per_concept: np.ndarray, chunk: int, budget: int) -> tuple[np.ndarray, list[_Slice]]:
    """Concepts sorted by row count, cut into slices of at most `chunk` concepts
    whose padded main tensor stays within `budget` elements (small slices stay
    in cache; large fresh allocations page-fault).  Returns the order and the
    slices (over the sorted concepts)."""
    n_rows = included.sum(axis=1)
    order = np.argsort(n_rows, kind="stable")
    bounds, start = [], 0
    for j, k in enumerate(order):
        # concepts come in increasing size, so the newest one sets the padded size
        if j > start and (j - start >= chunk or (j - start + 1) * per_concept[k] > budget):
            bounds.append((start, j))
            start = j
    bounds.append((start, len(order)))
    return order, [_Slice(a, b, included[order]) for a, b in bounds]


def _refactor(slices, live, factor, bad: torch.Tensor, first: int = 0) -> bool:
    """Move the float32 slices with a bad concept to float64 and refactor them;
    True if any was (`bad` covers concepts first, first + 1, ...).  A float32 factor only shapes the step (gradients,
    objectives and the line search stay in float64), so it gives an inexact
    Newton step that converges to the same optimum at half the cost; where it
    fails, or a step is not a descent direction, the slice is redone and
    continues in float64."""
    redo = [j for j in live if slices[j].dtype == torch.float32 and bool(bad[slices[j].a - first : slices[j].b - first].any())]
    for j in redo:
        slices[j].dtype = torch.float64
        factor(j)
    return bool(redo)


def _relative(r: torch.Tensor, g: torch.Tensor) -> torch.Tensor:
    return r.norm(dim=1) / torch.clamp(g.norm(dim=1), min=1e-300)


def _bad_step(info: torch.Tensor, decrement: torch.Tensor, residual: torch.Tensor) -> torch.Tensor:
    """Concepts whose Newton step needs a float64 factorization: the factor
    failed, the step is no descent direction, or it solves the Newton system
    worse than MAX_RESIDUAL (relative; float32 on an ill-conditioned Hessian,
    e.g. thousands of rows, can give steps that stall the line search)."""
    return (info != 0) | ~(decrement > 0) | ~(residual <= MAX_RESIDUAL)


def _not_positive_definite():
    return FloatingPointError("a Newton system is not positive definite (NaN or inf in the data?)")


class _DualSystems:
    """One iterate's dual Newton systems, factored slice by slice.

    With w = X^T alpha, applying the inverse Hessian to X^T v needs
    v - R M^-1 R G v with M = I + R G R (R = diag(sqrt(C s p (1-p)))) on the
    concept's rows; R M^-1 R G v = (G + R^-2)^-1 G v, whose matrix is the
    concept's Gram block plus a diagonal: one copy per factorization.  Rows
    with tiny weight get huge diagonals and drop out, as they should.  The
    unpenalized intercept is eliminated by a Schur complement.  Products with
    G go through X instead when X is given (cheaper for N > 2 d)."""

    def __init__(self, G, X, blocks, slices, live, cd):
        self.G, self.X, self.blocks, self.slices, self.live, self.cd = G, X, blocks, slices, live, cd
        self.inv_r2 = 1.0 / torch.clamp(cd, min=1e-30)
        self.factors = {}
        self.info = torch.zeros(cd.shape[0], dtype=torch.int32)
        for j in live:
            self.factor(j)

    def factor(self, j: int) -> None:
        s = self.slices[j]
        M = self.blocks(s).clone()
        diag = self.inv_r2[s.a : s.b].gather(1, s.idx).masked_fill_(s.pad, 1.0)
        M.diagonal(dim1=1, dim2=2).add_(diag.to(M.dtype))
        self.factors[j], self.info[s.a : s.b] = torch.linalg.cholesky_ex(M)

    def product(self, V: torch.Tensor) -> torch.Tensor:
        """G V for stacked vectors (... x N): through X where that is cheaper (N > 2 d)."""
        flat = V.reshape(-1, V.shape[-1])
        out = flat @ self.G if self.X is None else (flat @ self.X) @ self.X.T
        return out.view(V.shape)

    def apply(self, V: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Z = V - (G + R^-2)^-1 G V for q stacked vectors per concept (q x K x N), G Z and G V."""
        q = V.shape[0]
        GV = self.product(V)
        Z = V.clone()
        for j in self.live:
            s = self.slices[j]
            idx = s.idx.expand(q, -1, -1)
            rhs = GV[:, s.a : s.b].gather(2, idx).masked_fill_(s.pad, 0.0).permute(1, 2, 0)
            U = _cholesky_solve(self.factors[j], rhs.to(s.dtype)).to(V.dtype)
            Z[:, s.a : s.b].scatter_add_(2, idx, -U.permute(2, 0, 1))
        return Z, self.product(Z), GV

    def residual(self, step, v, gb) -> torch.Tensor:
        """|H s - g| / |g| in the primal for the step s = [X^T da; db] and the
        gradient g = [X^T v; gb] (|X^T u|^2 = u^T G u)."""
        da, Gda, db = step
        cdm = self.cd * (Gda + db[:, None])
        q = da + cdm - v
        r2 = (q * self.product(q)).sum(1) + (cdm.sum(1) - gb) ** 2
        return torch.sqrt(torch.clamp(r2, min=0.0) / torch.clamp(self.gradient2, min=1e-300))

    def newton(self, v: torch.Tensor, gb: torch.Tensor):
        """H^-1 [X^T v; gb] as (d alpha, G d alpha, d b); the intercept column's
        solve is kept for `solve`, the gradient's norm for `residual`."""
        Z, GZ, GV = self.apply(torch.stack([v, self.cd]))
        self.gradient2 = (v * GV[0]).sum(1) + gb**2  # |g|^2, for `residual`
        self.z2, self.Gz2 = Z[1], GZ[1]
        self.schur = torch.clamp(self.cd.sum(1) - (self.cd * self.Gz2).sum(1), min=1e-300)
        return self._eliminate(Z[0], GZ[0], gb)

    def solve(self, v: torch.Tensor, gb: torch.Tensor):
        Z, GZ, _ = self.apply(v[None])
        return self._eliminate(Z[0], GZ[0], gb)

    def _eliminate(self, z1, Gz1, gb):
        db = (gb - (self.cd * Gz1).sum(1)) / self.schur
        return z1 - self.z2 * db[:, None], Gz1 - self.Gz2 * db[:, None], db


def _gram_blocks(G: torch.Tensor, slices: list[_Slice], cache_bytes: int = 2**28):
    """Each slice's per-concept Gram blocks G[rows, rows] (padding zeroed), in
    the slice's dtype; kept between Newton steps when they fit in cache_bytes."""
    G32 = G.to(torch.float32)
    keep = sum((s.b - s.a) * s.n**2 * 4 for s in slices) <= cache_bytes
    cache = {}

    def blocks(s: _Slice) -> torch.Tensor:
        key = (id(s), s.dtype)
        if key in cache:
            return cache[key]
        source = G32 if s.dtype == torch.float32 else G
        k, n = s.idx.shape
        # rows by index_select, then columns by gather: 2-3x faster than 2-D fancy indexing
        B = source.index_select(0, s.idx.reshape(-1)).view(k, n, -1).gather(2, s.idx[:, None, :].expand(k, n, n))
        B.masked_fill_(s.pad[:, :, None] | s.pad[:, None, :], 0.0)
        if keep:
            cache[key] = B
        return B

    return blocks


def _fit_dual(Xt, Y, S, C, max_iter, tol, chunk, budget):
    """Newton in alpha (w = X^T alpha, alpha zero off a concept's rows) for
    every concept at once; see _DualSystems.  Returns coef, intercept and the
    unconverged mask (numpy, in the given concept order)."""
    K, N = Y.shape
    G = Xt @ Xt.T
    included = S > 0
    order, slices = _slices(included, included.sum(axis=1) ** 2, chunk, budget)
    blocks = _gram_blocks(G, slices)
    Y, S = torch.from_numpy(Y[order]), torch.from_numpy(S[order])
    alpha = torch.zeros((K, N), dtype=G.dtype)
    b = torch.log((S * Y).sum(1) / (S * (1 - Y)).sum(1))
    active = torch.ones(K, dtype=torch.bool)
    Ga = torch.zeros_like(alpha)  # G @ alpha, kept up to date
    m = Ga + b[:, None]
    f = _loss_sum(m, Y, S, C)
    for _ in range(max_iter):
        p = torch.sigmoid(m)
        e = C * S * (p - Y)  # gradient of the loss part w.r.t. the margins
        cd = C * S * p * (1 - p)
        v, gb = alpha + e, e.sum(1)  # the gradient is [X^T v; gb]
        live = [j for j, s in enumerate(slices) if bool(active[s.a : s.b].any())]
        systems = _DualSystems(G, Xt if N > 2 * Xt.shape[1] else None, blocks, slices, live, cd)
        step = systems.newton(v, gb)

        def slope_of(da, Gda, db):
            return (v * Gda).sum(1) + gb * db

        decrement = slope_of(*step)
        residual = systems.residual(step, v, gb)
        if _refactor(slices, live, systems.factor, active & _bad_step(systems.info, decrement, residual)):
            step = systems.newton(v, gb)
            decrement = slope_of(*step)
        if bool((active & (systems.info != 0)).any()):
            raise _not_positive_definite()
        slope = decrement
        if _THIRD_ORDER:
            dm = step[1] + step[2][:, None]
            third = cd * (1 - 2 * p) * dm * dm
            step, slope = _chebyshev(step, systems.solve(third, third.sum(1)), slope_of)
        dalpha, Gda, db = step
        dm = Gda + db[:, None]
        ray = _Ray((alpha * Ga).sum(1), (alpha * Gda).sum(1), (dalpha * Gda).sum(1), m, dm, Y, S, C)
        t, active = _step_sizes(f, decrement, slope, active, tol, ray)
        alpha = alpha - t[:, None] * dalpha
        Ga = Ga - t[:, None] * Gda
        b = b - t * db
        m = Ga + b[:, None]
        f = 0.5 * (alpha * Ga).sum(1) + _loss_sum(m, Y, S, C)
        if not bool(active.any()):
            break
    back = np.argsort(order)
    return (alpha @ Xt).numpy()[back], b.numpy()[back], active.numpy()[back]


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


def _groups(slices: list[_Slice], bytes_per_concept: int, limit: int = 2**26) -> list[list[_Slice]]:
    """Consecutive slices whose factors together stay within `limit` bytes:
    a group's products with X are one matrix product (X streams through the
    cache once per group), while memory holds one group's factors."""
    out, current, size = [], [], 0
    for s in slices:
        k = s.b - s.a
        if current and size + k * bytes_per_concept > limit:
            out.append(current)
            current, size = [], 0
        current.append(s)
        size += k * bytes_per_concept
    if current:
        out.append(current)
    return out


def _primal_direction(group: list[_Slice], X1_in: dict, g, weight, p, active, d: int):
    """One group's steps, end to end: Newton's step from each concept's
    (d+1) x (d+1) Hessian of its rows, slice by slice, redone in float64 for
    slices where the float32 one is not good enough (see _refactor and
    _bad_step), then Chebyshev's correction.  Inputs are the group's rows of
    the iterate's tensors; returns the steps, their margins over all rows, the
    Newton decrements and the steps' slopes g^T s."""
    X1 = X1_in[torch.float64]
    first = group[0].a
    live = [j for j, s in enumerate(group) if bool(active[s.a - first : s.b - first].any())]
    factors, info = {}, torch.zeros(len(g), dtype=torch.int32)

    def factor(j):
        s = group[j]
        rows = X1_in[s.dtype].index_select(0, s.idx.reshape(-1)).view(s.b - s.a, s.n, d + 1)
        H = _weighted_gram(rows, weight[s.a - first : s.b - first].gather(1, s.idx).to(s.dtype))
        H.diagonal(dim1=1, dim2=2)[:, :d].add_(1.0)
        factors[j], info[s.a - first : s.b - first] = torch.linalg.cholesky_ex(H)

    def solve(v):
        out = torch.zeros_like(v)
        for j in live:
            s = group[j]
            rows = slice(s.a - first, s.b - first)
            out[rows] = _cholesky_solve(factors[j], v[rows].to(s.dtype).unsqueeze(2)).squeeze(2).to(v.dtype)
        return out

    def slope_of(step):
        return (g * step).sum(1)

    def newton():
        """Newton's step, its margins, g^T s and its relative residual |H s - g| / |g|."""
        step = solve(g)
        dm = step @ X1.T
        Hs = (weight * dm) @ X1
        Hs[:, :d] += step[:, :d]
        return step, dm, slope_of(step), _relative(Hs - g, g)

    for j in live:
        factor(j)
    step, dm, decrement, residual = newton()
    if _refactor(group, live, factor, active & _bad_step(info, decrement, residual), first):
        step, dm, decrement, residual = newton()
    if bool((active & (info != 0)).any()):
        raise _not_positive_definite()
    slope = decrement
    if _THIRD_ORDER:
        (step,), slope = _chebyshev((step,), (solve((weight * (1 - 2 * p) * dm * dm) @ X1),), slope_of)
        dm = step @ X1.T
    return step, dm, decrement, slope


def _fit_primal(Xt, Y, S, C, max_iter, tol, chunk, budget):
    """Newton with the exact (d+1) x (d+1) Hessian (intercept last, not
    penalized) for every concept at once: margins and gradients are products
    with the shared X, only the Hessians take each concept's rows (group by
    group, see _primal_direction).  Returns coef, intercept and the
    unconverged mask (numpy, in the given order)."""
    K, N = Y.shape
    d = Xt.shape[1]
    X1 = torch.cat([Xt, torch.ones((N, 1), dtype=Xt.dtype)], dim=1)
    X1_in = {torch.float64: X1, torch.float32: X1.to(torch.float32)}
    included = S > 0
    order, slices = _slices(included, included.sum(axis=1) * (d + 1) + (d + 1) ** 2, chunk, budget)
    groups = _groups(slices, 8 * (d + 1) ** 2)
    Y, S = torch.from_numpy(Y[order]), torch.from_numpy(S[order])
    theta = torch.zeros((K, d + 1), dtype=Xt.dtype)
    theta[:, d] = torch.log((S * Y).sum(1) / (S * (1 - Y)).sum(1))
    active = torch.ones(K, dtype=torch.bool)
    m = theta @ X1.T
    f = _loss_sum(m, Y, S, C)
    for _ in range(max_iter):
        p = torch.sigmoid(m)
        g = (C * S * (p - Y)) @ X1
        g[:, :d] += theta[:, :d]
        weight = C * S * p * (1 - p)
        step, dm = torch.zeros_like(theta), torch.zeros_like(m)
        decrement, slope = torch.zeros(K, dtype=m.dtype), torch.zeros(K, dtype=m.dtype)
        for group in groups:
            rows = slice(group[0].a, group[-1].b)
            if bool(active[rows].any()):
                step[rows], dm[rows], decrement[rows], slope[rows] = _primal_direction(
                    group, X1_in, g[rows], weight[rows], p[rows], active[rows], d
                )
        w, sw = theta[:, :d], step[:, :d]
        ray = _Ray((w * w).sum(1), (w * sw).sum(1), (sw * sw).sum(1), m, dm, Y, S, C)
        t, active = _step_sizes(f, decrement, slope, active, tol, ray)
        theta = theta - t[:, None] * step
        m = m - t[:, None] * dm
        f = 0.5 * (theta[:, :d] ** 2).sum(1) + _loss_sum(m, Y, S, C)
        if not bool(active.any()):
            break
    back = np.argsort(order)
    return theta[:, :d].numpy()[back], theta[:, d].numpy()[back], active.numpy()[back]


def fit_logistic_batched(
    X: np.ndarray,
    Y: np.ndarray,
    S: np.ndarray,
    *,
    C: float,
    max_iter: int = 100,
    tol: float = 1e-6,
    space: Literal["auto", "dual", "primal"] = "auto",
    chunk: int = DEFAULT_CHUNK,
    budget: int = DEFAULT_BUDGET,
) -> tuple[np.ndarray, np.ndarray]:
    """Fit K logistic regressions on the shared X (N x d): returns coef (K x d)
    and intercept (K,), float64.

    Y (K x N) holds 0/1 labels, S (K x N) sample weights (0 = row not used by that
    concept).  Each concept needs a positive and a negative row of weight > 0.
    Rows of weight 0 do not enter the objective.  ``space="auto"`` solves a
    concept in the dual when it has at most d rows, else in the primal.
    ``tol`` bounds half the Newton decrement (an estimate of f - f*) relative
    to max(1, |f|); a concept below it takes one last full (third-order) step,
    which cubes that error.  `chunk`/`budget` only bound how many concepts are
    factored together.  Threads: torch's (set `torch.set_num_threads` in the
    caller).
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
    unconverged = np.zeros(K, dtype=bool)
    n_rows = (S > 0).sum(axis=1)
    dual = (n_rows <= d) if space == "auto" else np.full(K, space == "dual")
    Xt = torch.from_numpy(X)
    for part, fit in ((np.flatnonzero(dual), _fit_dual), (np.flatnonzero(~dual), _fit_primal)):
        if len(part):
            coef[part], intercept[part], unconverged[part] = fit(Xt, Y[part], S[part], float(C), max_iter, tol, chunk, budget)
    if unconverged.any():
        warnings.warn(
            f"{int(unconverged.sum())} of {K} logistic regressions did not converge in {max_iter} Newton steps "
            f"(concepts {np.flatnonzero(unconverged)[:10].tolist()})",
            RuntimeWarning,
            stacklevel=2,
        )
    return coef, intercept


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
