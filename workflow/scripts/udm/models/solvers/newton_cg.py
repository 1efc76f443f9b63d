"""Truncated Newton (Newton-CG) for many L2 logistic regressions on one shared X,
vectorized across the concepts of a call; `udm.models.solvers.logistic.fit_logistic_batched`
is its API, documents the objective and decides which concepts come here.

The direct solver (`udm.models.solvers.newton`) forms and factors each concept's exact
(d+1) x (d+1) Hessian: n d^2 per Newton step, which dominates when there are
many rows and many columns.  Here each Newton system H_c s_c = g_c is solved by
preconditioned conjugate gradients (CG), the systems of all concepts advanced
together, so that the arithmetic is matrix-matrix products over the shared
X1 = [X, 1] (N x (d+1)), linear in N:

* margins and gradients: float64 GEMMs, once per Newton step;
* Hessian-vector products X1^T (W_c * (X1 v_c)) + penalty: two float32 GEMMs
  per CG iteration for all concepts in flight (W_c = C s_c p_c (1 - p_c) is 0
  on the rows outside concept c).  float32 suffices: CG needs the products to
  ~1e-3; gradients, margins, objectives and the line search, which decide
  where the iterates end, are float64.

Preconditioner (`_Preconditioner`): H_c = I' + X1^T diag(W_c) X1 is approximated
by P_c = I + a_c A + B_c^T B_c.  A = X1^T diag(w_bar) X1, w_bar the concepts'
mean W, is shared: one syrk and one eigendecomposition A = Q diag(lam) Q^T for
all concepts, refreshed a few times per call (`_Basis`); a_c scales it to the
concept's curvature outside its heaviest rows, and B_c holds those rows
(sqrt(w_i) x_i, the HEAVY_ROWS with the largest w_i |x_i|^2): near the optimum
of a nearly separable concept its curvature sits on a few dozen rows, which no
shared matrix has.  CG runs in the eigenbasis Q, where the shared part is
diagonal and Woodbury's identity inverts P_c through an m x m system.  The
identity covers the intercept too (H_c leaves it unpenalized): that keeps P_c
positive definite (>= I) whatever the weights are; CG corrects the difference.

Stopping: a concept's CG stops at a relative preconditioned residual of
CG_TOL, or CG_TOL_FINAL once its decrement (g . s: a lower bound that CG raises
towards g^T H^-1 g) is within FINAL_MARGIN of the stopping test, so that the
decrement is accurate when it is compared with `tol` and the last step is a
near-exact Newton step.  Where the direct solver's last step is third-order,
this one is second-order: its test is FINISH_SCALE times stricter, which kept
the answers as close to the optimum as the direct solver's, or closer, in the
measurements (perf/large_primal.py, the 16x-scaled synthetic data).  A
concept's answer depends on the others in its call within that tolerance (they
share the basis), not beyond it.

Step sizes: the skeleton's line search (`skeleton`: a few 1-D Newton steps on
f along the step, guarded by Armijo backtracking; margins move linearly, m - t
dm: O(N) per concept and trial), for a batch of concepts at once.  Concepts
need different numbers of CG iterations, so they are not kept in lockstep: a
round of CG iterations ends when ROUND_SHARE of the systems in flight are
solved; those concepts take their steps and start their next systems, which
join the unsolved ones (`_Fit.run`).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import eigh
from scipy.linalg.blas import ssyrk, strsm
from scipy.linalg.lapack import spotrf
from scipy.special import expit

from udm.models.solvers.skeleton import (
    MAX_HALVINGS,
    RAY_NEWTON_STEPS,
    armijo_holds,
    loss,
    ray_newton_update,
    ray_penalty,
    start_intercept,
)

# relative preconditioned residual |r|_P^-1 / |g|_P^-1 at which a concept's CG stops:
# loose for an ordinary step (inexact Newton), tight once the step may be the last
CG_TOL = 0.3
CG_TOL_FINAL = 3e-3
FINAL_MARGIN = 100.0
# the decrement test is this much stricter than `tol` (the last step is second-order, not third)
FINISH_SCALE = 0.1
MAX_CG = 250  # CG iterations per Newton step; beyond, the step is taken as it is
# heavy rows per concept in the preconditioner; a concept whose last CG took
# more than ESCALATE_AFTER iterations gets HEAVY_ROWS_BIG (the slowest ones set the call's length)
HEAVY_ROWS = 32
HEAVY_ROWS_BIG = 128
ESCALATE_AFTER = 20
# a round of CG iterations ends when this share of the systems in flight is solved
ROUND_SHARE = 0.5
# solved systems leave the products when at most this share of the rows is live
COMPACT_BELOW = 0.85
# the shared basis is refreshed after BASIS_FIRST, then BASIS_GROWTH times as many, Newton steps per concept
BASIS_FIRST = 2.0
BASIS_GROWTH = 2.0


def _start(Y: np.ndarray, S: np.ndarray) -> np.ndarray:
    """`skeleton.start_intercept` of every concept (row)."""
    return start_intercept((S * Y).sum(axis=1), (S * (1.0 - Y)).sum(axis=1))


class _Design:
    """The shared X1 = [X, 1] in float64 (margins, gradients) and float32 (the basis)."""

    def __init__(self, X: np.ndarray):
        N, d = X.shape
        self.d = d
        self.X1 = np.ones((N, d + 1))
        self.X1[:, :d] = X
        self.X32 = self.X1.astype(np.float32)

    def margins(self, Theta: np.ndarray) -> np.ndarray:
        """X1 theta_c for every row theta_c of Theta (K x (d+1)): K x N."""
        return Theta @ self.X1.T

    def gradient(self, Theta: np.ndarray, E: np.ndarray) -> np.ndarray:
        """X1^T e_c + [w_c; 0] for the loss's margin gradients E (K x N)."""
        G = E @ self.X1
        G[:, : self.d] += Theta[:, : self.d]
        return G


class _Basis:
    """The eigenbasis Q of A = X1^T diag(w_bar) X1 (w_bar the concepts' mean W),
    in which CG runs on XQ = X1 Q (float32) and A is diagonal."""

    def __init__(self, design: _Design, W: np.ndarray):
        w_bar = W.mean(axis=0)
        rows = np.flatnonzero(w_bar > 0)
        B = design.X32[rows] * np.sqrt(w_bar[rows]).astype(np.float32)[:, None]
        lam, Q = eigh(ssyrk(1.0, B, trans=1, lower=0), lower=False, driver="evd", overwrite_a=True, check_finite=False)
        self.lam = np.maximum(lam, 0.0)
        self.w_bar_sum = w_bar.sum()
        self.Q = Q.astype(np.float64)
        self.XQ = design.X32 @ Q
        self.row_norm2 = np.einsum("ij,ij->i", self.XQ, self.XQ)
        self.intercept = self.Q[design.d]  # the intercept's coordinates in the basis

    def to_basis(self, V: np.ndarray) -> np.ndarray:
        return V @ self.Q

    def from_basis(self, V: np.ndarray) -> np.ndarray:
        return V @ self.Q.T

    def hessian_times(self, V: np.ndarray, W32: np.ndarray) -> np.ndarray:
        """H_c v_c for every row, in the basis: XQ^T (w_c * (XQ v_c)) plus the
        penalty, the identity but for the intercept's direction."""
        U = V.astype(np.float32) @ self.XQ.T
        U *= W32
        HV = (U @ self.XQ).astype(np.float64)
        HV += V - np.outer(V @ self.intercept, self.intercept)
        return HV


class _Preconditioner:
    """P_c = I + a_c A + B_c^T B_c for concepts with the same number m of heavy
    rows (module doc).  In the basis, with D = diag(1 / (1 + a_c lam)) and
    Bq = B_c Q (m x (d+1)), Woodbury gives P_c^-1 = D - U^T U for
    U = L^-1 Bq D, L the Cholesky factor of I + Bq D Bq^T; float32."""

    def __init__(self, D: np.ndarray, U: np.ndarray):
        self.D, self.U = D, U

    @classmethod
    def build(cls, basis: _Basis, W: np.ndarray, m: int) -> _Preconditioner:
        m = min(m, W.shape[1])
        heavy = np.argpartition(W * basis.row_norm2, -m, axis=1)[:, -m:]
        w_heavy = np.take_along_axis(W, heavy, axis=1)
        scale = (W.sum(axis=1) - w_heavy.sum(axis=1)) / max(basis.w_bar_sum, 1e-300)
        D = (1.0 / (1.0 + scale[:, None] * basis.lam)).astype(np.float32)
        root_D = np.sqrt(D)
        U = basis.XQ[heavy]  # becomes Bq D^1/2, then U, in place
        U *= np.sqrt(w_heavy).astype(np.float32)[:, :, None]
        U *= root_D[:, None, :]
        eye = np.eye(m, dtype=np.float32)
        for k in range(len(U)):
            # U[k].T is column-major (d+1) x m, as BLAS/LAPACK take it: no copies
            L, _ = spotrf(ssyrk(1.0, U[k].T, trans=1, beta=1.0, c=eye, lower=1), lower=1, clean=0)
            strsm(1.0, L, U[k].T, side=1, lower=1, trans_a=1, overwrite_b=1)  # U[k]^T L^-T
        U *= root_D[:, None, :]
        return cls(D, U)

    def take(self, rows: np.ndarray) -> _Preconditioner:
        return _Preconditioner(self.D[rows], self.U[rows])

    def extend(self, other: _Preconditioner) -> _Preconditioner:
        return _Preconditioner(np.concatenate((self.D, other.D)), np.concatenate((self.U, other.U)))

    def solve(self, R: np.ndarray) -> np.ndarray:
        """P_c^-1 r_c for every row of R (one per concept)."""
        R32 = R.astype(np.float32)
        UR = np.matmul(self.U, R32[:, :, None])
        Z = R32 * self.D - np.matmul(self.U.transpose(0, 2, 1), UR)[:, :, 0]
        return Z.astype(np.float64)


class _Preconditioners:
    """One `_Preconditioner` per number of heavy rows; `rows_m` (one entry per
    concept, in order) says which serves which concept."""

    def __init__(self, rows_m: np.ndarray, parts: dict[int, _Preconditioner]):
        self.rows_m, self.parts = rows_m, parts

    @classmethod
    def build(cls, basis: _Basis, W: np.ndarray, rows_m: np.ndarray) -> _Preconditioners:
        parts = {int(m): _Preconditioner.build(basis, W[rows_m == m], int(m)) for m in np.unique(rows_m)}
        return cls(rows_m.copy(), parts)

    def take(self, rows: np.ndarray) -> _Preconditioners:
        kept_m = self.rows_m[rows]
        parts = {}
        for m, part in self.parts.items():
            position = np.cumsum(self.rows_m == m) - 1  # each concept's index in its part
            mine = rows[kept_m == m]
            if len(mine):
                parts[m] = part.take(position[mine])
        return _Preconditioners(kept_m, parts)

    def extend(self, other: _Preconditioners) -> _Preconditioners:
        parts = dict(self.parts)
        for m, part in other.parts.items():
            parts[m] = parts[m].extend(part) if m in parts else part
        return _Preconditioners(np.concatenate((self.rows_m, other.rows_m)), parts)

    def solve(self, R: np.ndarray) -> np.ndarray:
        Z = np.empty_like(R)
        for m, part in self.parts.items():
            rows = np.flatnonzero(self.rows_m == m)
            Z[rows] = part.solve(R[rows])
        return Z


class _Solves:
    """Preconditioned CG on the Newton systems H_c s_c = g_c of the concepts in
    flight (in one basis), advanced together; concepts join as their Newton
    steps start and leave when their systems are solved."""

    # per-system state, one row per concept in flight: concept id, gradient, the
    # solution so far, residual, search direction, r . P^-1 r (now, at the start),
    # the decrement test, float32 W, iterations, still iterating, tolerance met
    _STATE = ("ids", "G", "S", "R", "Pdir", "rz", "rz0", "finish_at", "W32", "iters", "live", "met")

    def __init__(self, basis: _Basis):
        self.basis = basis
        self.P: _Preconditioners | None = None
        self.solved: list[tuple[np.ndarray, ...]] = []  # (ids, S, met, iters) since the last `take`

    def __len__(self) -> int:
        return 0 if self.P is None else len(self.ids)

    def add(self, ids, G, W, finish_at, rows_m) -> None:
        """Start the systems of these concepts: gradients G (in the basis), W (K x N),
        decrement tests, heavy rows."""
        P = _Preconditioners.build(self.basis, W, rows_m)
        Z = P.solve(G)
        rz = (G * Z).sum(axis=1)
        new = dict(
            ids=ids, G=G, S=np.zeros_like(G), R=G.copy(), Pdir=Z, rz=rz, rz0=rz.copy(), finish_at=finish_at,
            W32=W.astype(np.float32), iters=np.zeros(len(ids), np.int64), live=rz > 0, met=rz <= 0,
        )  # fmt: skip
        if self.P is None:
            self.P = P
            for name in self._STATE:
                setattr(self, name, new[name])
        else:
            self.P = self.P.extend(P)
            for name in self._STATE:
                setattr(self, name, np.concatenate((getattr(self, name), new[name])))

    def n_live(self) -> int:
        return 0 if self.P is None else int(self.live.sum())

    def n_solved(self) -> int:
        return sum(len(parts[0]) for parts in self.solved) + len(self) - self.n_live()

    def iterate(self) -> None:
        """One CG iteration of every live system."""
        live = self.live
        HP = self.basis.hessian_times(self.Pdir, self.W32)
        pq = (self.Pdir * HP).sum(axis=1)
        curved = pq > 0
        # no curvature along the first direction (round-off): keep that direction, P^-1 g, a descent one
        flat = live & ~curved & (self.iters == 0)
        self.S[flat] = self.Pdir[flat]
        alpha = np.where(curved & live, self.rz / np.where(curved, pq, 1.0), 0.0)
        self.S += alpha[:, None] * self.Pdir
        self.R -= alpha[:, None] * HP
        Z = self.P.solve(self.R)
        rz = (self.R * Z).sum(axis=1)
        decrement = (self.G * self.S).sum(axis=1)
        relative = np.sqrt(np.maximum(rz, 0.0) / np.where(live, self.rz0, 1.0))
        target = np.where(decrement <= FINAL_MARGIN * self.finish_at, CG_TOL_FINAL, CG_TOL)
        self.iters += live
        met = live & curved & (relative <= target)
        self.met |= met
        self.live = live & ~met & curved & (self.iters < MAX_CG)
        self.Pdir = Z + (rz / np.where(self.rz > 0, self.rz, 1.0))[:, None] * self.Pdir
        self.rz = rz
        if self.live.mean() <= COMPACT_BELOW:
            self._compact()

    def _compact(self) -> None:
        """Move the systems that stopped out of the products."""
        out, keep = np.flatnonzero(~self.live), np.flatnonzero(self.live)
        self.solved.append((self.ids[out], self.S[out], self.met[out], self.iters[out]))
        self.P = self.P.take(keep)
        for name in self._STATE:
            setattr(self, name, getattr(self, name)[keep])

    def take(self, everything: bool = False):
        """The systems that stopped (all, if `everything`): concept ids, steps
        in the basis, whether their CG met its tolerance, its iterations."""
        if everything and len(self):
            self.live[:] = False
        if len(self) and not self.live.all():
            self._compact()
        if not self.solved:
            return np.empty(0, np.int64), np.empty((0, len(self.basis.Q))), np.empty(0, bool), np.empty(0, np.int64)
        ids, S, met, iters = (np.concatenate(parts) for parts in zip(*self.solved))
        self.solved = []
        return ids, S, met, iters


def _ray_value(t, f_parts, M, dM, Y, S, C):
    """f at theta - t d: the penalty is a quadratic in t, the margins move linearly."""
    q0, q1, q2 = f_parts
    Mt = M - t[:, None] * dM
    return ray_penalty(t, q0, q1, q2) + loss(Mt, Y, S, C)


def _ray_minimizer(f_parts, M, dM, Y, S, C):
    """RAY_NEWTON_STEPS 1-D Newton steps on the convex f(t) from t = 1 (`skeleton.ray_newton_update`)."""
    _, q1, q2 = f_parts
    t = np.ones(M.shape[0])
    CdM = C * S * dM
    offset = q1 - (CdM * Y).sum(axis=1)
    for _ in range(RAY_NEWTON_STEPS):
        p = expit(M - t[:, None] * dM)
        slope = t * q2 - offset - (CdM * p).sum(axis=1)
        curvature = q2 + (CdM * dM * p * (1.0 - p)).sum(axis=1)
        t = ray_newton_update(t, slope, curvature)
    return t


def _step_sizes(finishing, near, f, slope, f_parts, M, dM, Y, S, C):
    """Per concept: 1 for the finishing ones (a last full Newton step), else the
    1-D minimizer's step if it passes Armijo (not for those `near` the optimum,
    where it is 1), else Armijo backtracking from 1 (0 where nothing decreases f
    enough: round-off level).  Returns t and f there."""
    K = M.shape[0]
    trial = np.ones(K)
    todo = np.flatnonzero(~finishing & ~near)
    if len(todo):
        parts = tuple(q[todo] for q in f_parts)
        first = _ray_minimizer(parts, M[todo], dM[todo], Y[todo], S[todo], C)
        trial[todo] = np.where(first > 0, first, 1.0)
    backtracking = trial == 1.0  # the minimizer's step is tried first, then 1, 1/2, ...
    t = np.zeros(K)
    f_new = f.copy()  # t = 0: no decrease found
    pending = np.arange(K)
    for _ in range(MAX_HALVINGS + 2):
        if not len(pending):
            break
        parts = tuple(q[pending] for q in f_parts)
        f_trial = _ray_value(trial[pending], parts, M[pending], dM[pending], Y[pending], S[pending], C)
        ok = finishing[pending] | armijo_holds(f_trial, f[pending], trial[pending], slope[pending])
        t[pending[ok]] = trial[pending[ok]]
        f_new[pending[ok]] = f_trial[ok]
        pending = pending[~ok]
        trial[pending] = np.where(backtracking[pending], 0.5 * trial[pending], 1.0)
        backtracking[pending] = True
    return t, f_new


class _Fit:
    """One call: every concept's iterate, and the Newton systems being solved."""

    def __init__(self, X, Y, S, C, tol, max_iter):
        self.design = _Design(X)
        self.Y, self.S, self.C, self.tol, self.max_iter = Y, S, C, tol, max_iter
        K = Y.shape[0]
        d = self.design.d
        self.Theta = np.zeros((K, d + 1))
        self.Theta[:, d] = _start(Y, S)
        self.M = np.repeat(self.Theta[:, d : d + 1], X.shape[0], axis=1)
        self.f = loss(self.M, Y, S, C)
        self.G = np.zeros_like(self.Theta)  # the gradients where the current steps started
        self.finish_at = np.zeros(K)  # the decrement tests of the current steps
        self.steps = np.zeros(K, np.int64)
        self.cg_iters = np.zeros(K, np.int64)  # of each concept's last step
        self.converged = np.zeros(K, bool)
        self.solves: _Solves | None = None
        self.bases = 0
        self.steps_in_basis = 0
        self.basis_steps = 0.0

    def run(self):
        ready = np.arange(len(self.f))
        while len(ready) or (self.solves is not None and len(self.solves)):
            if len(ready):
                self._start_steps(ready)
            target = ROUND_SHARE * (self.solves.n_live() + self.solves.n_solved())
            while self.solves.n_live() and self.solves.n_solved() < target:
                self.solves.iterate()
            ready = self._take_steps(*self.solves.take())
        d = self.design.d
        return self.Theta[:, :d].copy(), self.Theta[:, d].copy(), self.converged

    def _start_steps(self, ready: np.ndarray) -> None:
        """Start a Newton step, its system, for each of these concepts; first
        refresh the basis when it is due (the systems in flight stop where they are)."""
        if self.solves is not None and self.steps_in_basis >= self.basis_steps:
            ready = np.union1d(ready, self._take_steps(*self.solves.take(everything=True)))
            self.solves = None
        Ma, Sa = self.M[ready], self.S[ready]
        p = expit(Ma)
        W = self.C * Sa * p * (1.0 - p)
        if self.solves is None:
            self.solves = _Solves(_Basis(self.design, W))
            self.basis_steps = len(ready) * BASIS_FIRST * BASIS_GROWTH**self.bases
            self.bases += 1
            self.steps_in_basis = 0
        G = self.design.gradient(self.Theta[ready], self.C * Sa * (p - self.Y[ready]))
        self.G[ready] = G
        self.finish_at[ready] = 2.0 * self.tol * FINISH_SCALE * np.maximum(1.0, np.abs(self.f[ready]))
        rows_m = np.where(self.cg_iters[ready] > ESCALATE_AFTER, HEAVY_ROWS_BIG, HEAVY_ROWS)
        self.solves.add(ready, self.solves.basis.to_basis(G), W, self.finish_at[ready], rows_m)
        self.steps_in_basis += len(ready)

    def _take_steps(self, ids, Sq, met, iters) -> np.ndarray:
        """Move these concepts along their Newton steps Sq (in the basis);
        returns those that go on."""
        if not len(ids):
            return ids
        self.cg_iters[ids] = iters
        d = self.design.d
        step = self.solves.basis.from_basis(Sq)
        Ma, Ya, Sa = self.M[ids], self.Y[ids], self.S[ids]
        slope = (self.G[ids] * step).sum(axis=1)
        finishing = met & (slope <= self.finish_at[ids])
        dM = self.design.margins(step)
        w, sw = self.Theta[ids, :d], step[:, :d]
        f_parts = ((w * w).sum(axis=1), (w * sw).sum(axis=1), (sw * sw).sum(axis=1))
        near = slope <= FINAL_MARGIN * self.finish_at[ids]
        t, f_new = _step_sizes(finishing, near, self.f[ids], slope, f_parts, Ma, dM, Ya, Sa, self.C)
        t[~finishing & ~(slope > 0)] = 0.0  # no descent left (round-off level), or not finite
        moved = t > 0
        self.Theta[ids[moved]] -= t[moved, None] * step[moved]
        self.M[ids[moved]] = Ma[moved] - t[moved, None] * dM[moved]
        self.f[ids[moved]] = f_new[moved]
        self.steps[ids] += 1
        self.converged[ids[finishing]] = True
        return ids[~finishing & moved & (self.steps[ids] < self.max_iter)]


def fit_concepts(X, Y, S, C, tol, max_iter):
    """Every concept (row of Y and S, K x N) on the shared X (N x d): coef (K x d),
    intercepts (K) and converged flags, like `udm.models.solvers.newton.fit_concepts`."""
    return _Fit(X, Y, S, C, tol, max_iter).run()
