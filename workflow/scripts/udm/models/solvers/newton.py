"""Compiled (numba) Newton solver of one L2-regularized logistic regression per
concept, concept after concept; `udm.models.solvers.logistic.fit_logistic_batched` is its API
and documents the objective and the method.

Each concept's whole Newton step (its rows' system, the factorization, the
solves, the products and the line search) runs here without returning to
Python: on the small systems of this pipeline (n = 20-240) the per-call cost of
batched array libraries was larger than the arithmetic.  Factorizations and
triangular solves are LAPACK's (scipy's, bound by symbol name so the compiled
code is cached on disk, user-wide: `udm.models.solvers.solver_cache`), products BLAS's
(numba's np.dot).
"""

from __future__ import annotations

import llvmlite.binding as llvm
import numpy as np
from numba import njit, types
from numba.extending import get_cython_function_address

from udm.models.solvers import skeleton
from udm.models.solvers.skeleton import (
    MAX_HALVINGS,
    RAY_NEWTON_STEPS,
    armijo_holds,
    logloss,
    ray_newton_update,
    ray_penalty,
    start_intercept,
)
from udm.models.solvers.solver_cache import cache_user_wide

# compiled once per machine, not once per checkout (before any function is
# decorated); the build holds the skeleton's functions too
cache_user_wide(__file__, depends_on=(skeleton.__file__,))

for _module, _names in (
    ("scipy.linalg.cython_lapack", ("spotrf", "dpotrf", "spotrs", "dpotrs")),
    ("scipy.linalg.cython_blas", ("ssyrk", "dsyrk")),
):
    for _name in _names:
        llvm.add_symbol(f"udm_{_name}", get_cython_function_address(_module, _name))
_char, _int = types.CPointer(types.int8), types.CPointer(types.int32)
_f32, _f64 = types.CPointer(types.float32), types.CPointer(types.float64)
_spotrf = types.ExternalFunction("udm_spotrf", types.void(_char, _int, _f32, _int, _int))
_dpotrf = types.ExternalFunction("udm_dpotrf", types.void(_char, _int, _f64, _int, _int))
_spotrs = types.ExternalFunction("udm_spotrs", types.void(_char, _int, _int, _f32, _int, _f32, _int, _int))
_dpotrs = types.ExternalFunction("udm_dpotrs", types.void(_char, _int, _int, _f64, _int, _f64, _int, _int))
# syrk(uplo, trans, n, k, alpha, A, lda, beta, C, ldc): C := alpha A A^T + beta C
_ssyrk = types.ExternalFunction("udm_ssyrk", types.void(_char, _char, _int, _int, _f32, _f32, _int, _f32, _f32, _int))
_dsyrk = types.ExternalFunction("udm_dsyrk", types.void(_char, _char, _int, _int, _f64, _f64, _int, _f64, _f64, _int))

# a float32-factored Newton step must solve its system to this relative
# residual; worse, and the concept is refactored (and continues) in float64
MAX_RESIDUAL = 1e-3

_jit = njit(cache=True, nogil=True)


# Fortran LAPACK / BLAS take every argument by pointer: sizes and info as int32
# arrays [n, nrhs or k, info], flags as characters
_LOWER, _NO_TRANSPOSE = 76, 78  # 'L', 'N'


@_jit
def _sizes(n: int, m: int) -> np.ndarray:
    a = np.zeros(3, np.int32)
    a[0], a[1] = n, m
    return a


@_jit
def _flag(char: int) -> np.ndarray:
    return np.full(1, char, np.int8)


@_jit
def _factor32(M: np.ndarray) -> int:
    """Cholesky of the symmetric M in place (LAPACK's column-major lower
    triangle, i.e. M's upper triangle); returns LAPACK's info (0 = done)."""
    a = _sizes(M.shape[0], 0)
    _spotrf(_flag(_LOWER).ctypes, a[0:].ctypes, M.ctypes, a[0:].ctypes, a[2:].ctypes)
    return a[2]


@_jit
def _factor64(M: np.ndarray) -> int:
    a = _sizes(M.shape[0], 0)
    _dpotrf(_flag(_LOWER).ctypes, a[0:].ctypes, M.ctypes, a[0:].ctypes, a[2:].ctypes)
    return a[2]


@_jit
def _solve32(L: np.ndarray, B: np.ndarray) -> None:
    """Rows of B (nrhs x n) := M^-1 rows, in place, L the factor of M from _factor32."""
    a = _sizes(L.shape[0], B.shape[0])
    _spotrs(
        _flag(_LOWER).ctypes, a[0:].ctypes, a[1:].ctypes, L.ctypes, a[0:].ctypes, B.ctypes, a[0:].ctypes, a[2:].ctypes
    )


@_jit
def _solve64(L: np.ndarray, B: np.ndarray) -> None:
    a = _sizes(L.shape[0], B.shape[0])
    _dpotrs(
        _flag(_LOWER).ctypes, a[0:].ctypes, a[1:].ctypes, L.ctypes, a[0:].ctypes, B.ctypes, a[0:].ctypes, a[2:].ctypes
    )


@_jit
def _factor_gram(Gc, inv_cd, M32, M64, use64) -> int:
    """Factor the dual system Gc + diag(inv_cd) in the chosen precision, into
    the buffer of that precision (where `_solve` finds it)."""
    n = Gc.shape[0]
    if use64:
        M64[:, :] = Gc
        for i in range(n):
            M64[i, i] += inv_cd[i]
        return _factor64(M64)
    for i in range(n):
        for j in range(n):
            M32[i, j] = Gc[i, j]
        M32[i, i] += inv_cd[i]
    return _factor32(M32)


@_jit
def _factor_hessian(X1, X32, weight, M32, M64, use64) -> int:
    """Factor the primal Hessian X1^T diag(weight) X1 + I (the intercept's
    entry unpenalized) in the chosen precision, as `_factor_gram`.  The product
    is BLAS's syrk of the rows scaled by sqrt(weight): one triangle, half the
    flops of a full product; it is the triangle that the factorization reads."""
    n, d1 = X1.shape
    a = _sizes(d1, n)
    lower, plain = _flag(_LOWER), _flag(_NO_TRANSPOSE)
    r = np.sqrt(weight)
    if use64:
        B = X1 * r.reshape(n, 1)
        one, zero = np.ones(1), np.zeros(1)
        _dsyrk(
            lower.ctypes,
            plain.ctypes,
            a[0:].ctypes,
            a[1:].ctypes,
            one.ctypes,
            B.ctypes,
            a[0:].ctypes,
            zero.ctypes,
            M64.ctypes,
            a[0:].ctypes,
        )
        for j in range(d1 - 1):
            M64[j, j] += 1.0
        return _factor64(M64)
    B32 = X32 * r.astype(np.float32).reshape(n, 1)
    one32, zero32 = np.ones(1, np.float32), np.zeros(1, np.float32)
    _ssyrk(
        lower.ctypes,
        plain.ctypes,
        a[0:].ctypes,
        a[1:].ctypes,
        one32.ctypes,
        B32.ctypes,
        a[0:].ctypes,
        zero32.ctypes,
        M32.ctypes,
        a[0:].ctypes,
    )
    for j in range(d1 - 1):
        M32[j, j] += 1.0
    return _factor32(M32)


@_jit
def _solve(B: np.ndarray, M32: np.ndarray, M64: np.ndarray, use64: bool) -> np.ndarray:
    """M^-1 applied to the rows of B (float64, nrhs x n), by the factor of M
    in the current precision's buffer."""
    if use64:
        out = B.copy()
        _solve64(M64, out)
        return out
    out32 = B.astype(np.float32)
    _solve32(M32, out32)
    return out32.astype(np.float64)


@_jit
def _times(R: np.ndarray, A: np.ndarray) -> np.ndarray:
    """Each row of R times the symmetric A (matrix-vector products)."""
    out = np.empty_like(R)
    for q in range(R.shape[0]):
        out[q] = np.dot(A, R[q])
    return out


@_jit
def sigmoid(x: float) -> float:
    if x >= 0:
        return 1.0 / (1.0 + np.exp(-x))
    e = np.exp(x)
    return e / (1.0 + e)


@_jit
def ray_value(t, q0, q1, q2, m, dm, y, s, C) -> float:
    """f at the iterate minus t times the step: the penalty is a quadratic in t
    (0.5 (q0 - 2 t q1 + t^2 q2)), the margins move linearly (m - t dm)."""
    f = ray_penalty(t, q0, q1, q2)
    for i in range(m.shape[0]):
        f += C * s[i] * logloss(m[i] - t * dm[i], y[i])
    return f


@_jit
def ray_minimizer(t, steps, q1, q2, m, dm, y, s, C) -> float:
    """`steps` 1-D Newton steps on the convex f(t) from t (`skeleton.ray_newton_update`)."""
    offset = q1
    for i in range(m.shape[0]):
        offset -= C * s[i] * dm[i] * y[i]
    for _ in range(steps):
        slope = t * q2 - offset
        curvature = q2
        for i in range(m.shape[0]):
            w = C * s[i] * dm[i]
            p = sigmoid(m[i] - t * dm[i])
            slope -= w * p
            curvature += w * dm[i] * p * (1.0 - p)
        t = ray_newton_update(t, slope, curvature)
    return t


@_jit
def line_search(t_first, f0, slope, q0, q1, q2, m, dm, y, s, C) -> float:
    """Step size along a step whose slope (-f'(0)) is `slope` > 0.

    Far from the optimum the best step is often 2-3 times the Newton step, so
    `t_first` (from ray_minimizer) is kept if it is > 0 (t = 0 passes Armijo
    trivially) and satisfies Armijo; otherwise Armijo backtracking from 1.
    Returns 0 where no t in 1, 1/2, ... decreases f enough (round-off level)."""
    if t_first > 0 and armijo_holds(ray_value(t_first, q0, q1, q2, m, dm, y, s, C), f0, t_first, slope):
        return t_first
    t = 1.0
    for _ in range(MAX_HALVINGS):
        if armijo_holds(ray_value(t, q0, q1, q2, m, dm, y, s, C), f0, t, slope):
            return t
        t *= 0.5
    return 0.0


@_jit
def _loss(m, y, s, C) -> float:
    f = 0.0
    for i in range(m.shape[0]):
        f += C * s[i] * logloss(m[i], y[i])
    return f


@_jit
def _start(y, s) -> float:
    """`skeleton.start_intercept` of the concept's rows."""
    pos = 0.0
    neg = 0.0
    for i in range(y.shape[0]):
        pos += s[i] * y[i]
        neg += s[i] * (1.0 - y[i])
    return start_intercept(pos, neg)


@_jit
def _step_size(finishing, f, slope, q0, q1, q2, m, dm, y, s, C) -> float:
    if finishing:
        return 1.0  # converged: the full step once more squares (cubes) the error
    t_first = ray_minimizer(1.0, RAY_NEWTON_STEPS, q1, q2, m, dm, y, s, C)
    return line_search(t_first, f, slope, q0, q1, q2, m, dm, y, s, C)


@_jit
def fit_dual(Gc, y, s, C, tol, max_iter, third_order):
    """One concept in the dual, w = X_c^T alpha, from its Gram block Gc (n x n).

    The Newton step applies H^-1 to [X^T v; gb] as v - R M^-1 R G v with
    M = I + R G R (R = diag(sqrt(C s p (1-p)))); R M^-1 R G v equals
    (G + R^-2)^-1 G v, whose matrix is the Gram block plus a diagonal.  The
    unpenalized intercept is eliminated by a Schur complement.  Returns alpha,
    b, whether it converged and an error flag (1: not positive definite).

    v - (G + D)^-1 G v (D = R^-2) and the Schur complement 1^T cd - cd^T G
    (G + D)^-1 1 are differences of near-equal terms when D is small (large C)
    and the intercept is nearly in the span of X's columns (near-constant
    columns, e.g. raw VAE sigmas): at C = 1e5 they can lose every digit, and
    the step is no descent.  A step that finds no decrease is therefore redone,
    and the concept finished, in the *stable* form, in float64: the same
    quantities as solves with no subtraction, (G + D)^-1 D v and 1^T (G +
    D)^-1 1.  Concepts whose steps all decrease f keep the first form bit for
    bit."""
    n = Gc.shape[0]
    alpha = np.zeros(n)
    Ga = np.zeros(n)
    b = _start(y, s)
    m = np.full(n, b)
    f = _loss(m, y, s, C)
    M32 = np.empty((n, n), np.float32)
    M64 = np.empty((n, n))
    V = np.empty((2, n))  # rows: v and cd
    p = np.empty(n)
    inv_cd = np.empty(n)
    use64 = False
    stable = False
    for _ in range(max_iter):
        gb = 0.0
        for i in range(n):
            p[i] = sigmoid(m[i])
            e = C * s[i] * (p[i] - y[i])  # the loss's gradient w.r.t. the margin
            V[0, i] = alpha[i] + e  # the gradient is [X^T v; gb]
            V[1, i] = C * s[i] * p[i] * (1.0 - p[i])
            inv_cd[i] = 1.0 / max(V[1, i], 1e-30)
            gb += e
        v, cd = V[0], V[1]
        GV = _times(V, Gc)
        gradient2 = v @ GV[0] + gb * gb
        while True:
            info = _factor_gram(Gc, inv_cd, M32, M64, use64)
            if stable:
                # Z = (G + D)^-1 D V; with v = alpha + e, gb - cd^T G Z[0] = 1^T Z[0] - 1^T alpha
                Z = _solve(V * inv_cd, M32, M64, use64)
                GZ = _times(Z, Gc)
                schur = max(Z[1].sum(), 1e-300)
                db = (Z[0].sum() - alpha.sum()) / schur
            else:
                Z = V - _solve(GV, M32, M64, use64)
                GZ = _times(Z, Gc)
                schur = max(cd.sum() - cd @ GZ[1], 1e-300)
                db = (gb - cd @ GZ[0]) / schur
            da = Z[0] - Z[1] * db
            Gda = GZ[0] - GZ[1] * db
            decrement = v @ Gda + gb * db
            ok = info == 0 and decrement > 0
            if ok and not use64:
                # |H s - g| / |g| in the primal, with |X^T u|^2 = u^T G u
                cdm = cd * (Gda + db)
                q = da + cdm - v
                r2 = q @ (Gc @ q) + (cdm.sum() - gb) ** 2
                ok = np.sqrt(max(r2, 0.0) / max(gradient2, 1e-300)) <= MAX_RESIDUAL
            if ok or use64:
                break
            use64 = True  # float32 was not accurate enough: redo, and stay, in float64
        if info != 0:
            return alpha, b, False, 1  # not positive definite even in float64
        slope = decrement
        if third_order:
            # Chebyshev: s_N + H^-1 T[s_N, s_N] / 2, T the loss's third derivative
            dm = Gda + db
            third = cd * (1.0 - 2.0 * p) * dm * dm
            T = np.empty((1, n))
            T[0] = third
            if stable:
                Zt = _solve(T * inv_cd, M32, M64, use64)
                GZt = _times(Zt, Gc)
                dbt = Zt[0].sum() / schur
            else:
                Zt = T - _solve(_times(T, Gc), M32, M64, use64)
                GZt = _times(Zt, Gc)
                dbt = (third.sum() - cd @ GZt[0]) / schur
            ca, cGa, cb = da + 0.5 * (Zt[0] - Z[1] * dbt), Gda + 0.5 * (GZt[0] - GZ[1] * dbt), db + 0.5 * dbt
            cheb_slope = v @ cGa + gb * cb
            if cheb_slope > 0:
                da, Gda, db, slope = ca, cGa, cb, cheb_slope
        dm = Gda + db
        finishing = 0.5 * decrement <= tol * max(1.0, abs(f))
        t = _step_size(finishing, f, slope, alpha @ Ga, alpha @ Gda, da @ Gda, m, dm, y, s, C)
        if t == 0.0 and not stable:  # no decrease (t = 1 when finishing): redo the step in the stable form
            stable = use64 = True
            continue
        alpha = alpha - t * da
        Ga = Ga - t * Gda
        b -= t * db
        m = Ga + b
        f = 0.5 * (alpha @ Ga) + _loss(m, y, s, C)
        if finishing:
            return alpha, b, True, 0
        if t == 0.0:
            return alpha, b, False, 0  # no decrease found: round-off level
    return alpha, b, False, 0


@_jit
def fit_primal(X1, y, s, C, tol, max_iter, third_order):
    """One concept in the primal from its rows X1 (n x (d+1), the intercept's
    column of ones last, not penalized): the exact (d+1) x (d+1) Hessian.
    Returns theta = [w; b], whether it converged and an error flag."""
    n, d1 = X1.shape
    d = d1 - 1
    X32 = X1.astype(np.float32)
    theta = np.zeros(d1)
    theta[d] = _start(y, s)
    m = np.full(n, theta[d])
    f = _loss(m, y, s, C)
    M32 = np.empty((d1, d1), np.float32)
    M64 = np.empty((d1, d1))
    G = np.empty((1, d1))
    use64 = False
    for _ in range(max_iter):
        p = np.empty(n)
        for i in range(n):
            p[i] = sigmoid(m[i])
        weight = C * s * p * (1.0 - p)
        g = (C * s * (p - y)) @ X1
        g[:d] += theta[:d]
        G[0] = g
        while True:
            info = _factor_hessian(X1, X32, weight, M32, M64, use64)
            direction = _solve(G, M32, M64, use64)[0]
            dm = X1 @ direction
            decrement = g @ direction
            ok = info == 0 and decrement > 0
            if ok and not use64:
                Hs = (weight * dm) @ X1
                Hs[:d] += direction[:d]
                ok = np.sqrt(((Hs - g) ** 2).sum() / max((g * g).sum(), 1e-300)) <= MAX_RESIDUAL
            if ok or use64:
                break
            use64 = True
        if info != 0:
            return theta, False, 1
        slope = decrement
        if third_order:
            T = np.empty((1, d1))
            T[0] = (weight * (1.0 - 2.0 * p) * dm * dm) @ X1
            cheb = direction + 0.5 * _solve(T, M32, M64, use64)[0]
            cheb_slope = g @ cheb
            if cheb_slope > 0:
                direction, slope = cheb, cheb_slope
                dm = X1 @ direction
        w, sw = theta[:d], direction[:d]
        finishing = 0.5 * decrement <= tol * max(1.0, abs(f))
        t = _step_size(finishing, f, slope, w @ w, w @ sw, sw @ sw, m, dm, y, s, C)
        theta = theta - t * direction
        m = m - t * dm
        f = 0.5 * (theta[:d] @ theta[:d]) + _loss(m, y, s, C)
        if finishing:
            return theta, True, 0
        if t == 0.0:
            return theta, False, 0
    return theta, False, 0


@_jit
def fit_concepts(X, G, Y, S, dual, C, tol, max_iter, third_order):
    """Every concept (row of Y and S) on the shared X (N x d): coef (K x d),
    intercepts, converged flags and error flags (1 = a Newton system was not
    positive definite).  G = X X^T serves the dual concepts'
    Gram blocks (an empty array: from their rows instead); their coefficients
    X^T alpha come from one product at the end."""
    K, N = Y.shape
    d = X.shape[1]
    coef = np.zeros((K, d))
    intercept = np.zeros(K)
    converged = np.zeros(K, np.bool_)
    errors = np.zeros(K, np.int64)
    A = np.zeros((K, N))  # the dual concepts' alpha over all rows (zero for the primal ones)
    for k in range(K):
        rows = np.flatnonzero(S[k] > 0)
        n = rows.shape[0]
        y = Y[k][rows]
        s = S[k][rows]
        if dual[k]:
            if G.shape[0] == N:
                Gc = np.empty((n, n))
                for i in range(n):
                    for j in range(n):
                        Gc[i, j] = G[rows[i], rows[j]]
            else:
                Xc = np.empty((n, d))
                for i in range(n):
                    Xc[i] = X[rows[i]]
                Gc = Xc @ Xc.T
            alpha, b, done, error = fit_dual(Gc, y, s, C, tol, max_iter, third_order)
            for i in range(n):
                A[k, rows[i]] = alpha[i]
            intercept[k] = b
        else:
            X1 = np.ones((n, d + 1))
            for i in range(n):
                X1[i, :d] = X[rows[i]]
            theta, done, error = fit_primal(X1, y, s, C, tol, max_iter, third_order)
            coef[k] = theta[:d]
            intercept[k] = theta[d]
        converged[k] = done
        errors[k] = error
    duals = np.flatnonzero(dual)
    if duals.shape[0]:
        coef[duals] = A[duals] @ X
    return coef, intercept, converged, errors
