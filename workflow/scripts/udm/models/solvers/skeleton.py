"""What the two Newton paths share: the objective, the constants, the start and
the step along the ray with its Armijo test.  The inner solves sit beside it:
`newton` (the exact Hessian, factored; compiled, one concept after another) and
`newton_cg` (conjugate gradients; numpy, all the concepts of a call at once),
as scikit-learn's `_newton_solver` keeps one loop and line search apart from
each variant's inner solve.

The objective of one concept (`logistic` documents the problem)::

    f(w, b) = 0.5 ||w||^2 + C sum_i s_i logloss(y_i, m_i),   m_i = x_i . w + b
    logloss(y, m) = softplus(m) - y m

Both paths iterate the same way:

1. start at w = 0 and the intercept `start_intercept` (it fits the weighted
   class balance);
2. the inner solve gives a descent step d, slope g . d > 0 (path-specific);
3. a concept whose Newton decrement passes the test takes one last full step
   (t = 1) and is done;
4. otherwise the step size t along theta - t d: the penalty is the quadratic
   `ray_penalty` in t and the margins move linearly, m - t dm.
   `RAY_NEWTON_STEPS` 1-D Newton steps on f(t) from t = 1 (`ray_newton_update`,
   within [0, MAX_STEP]: far from the optimum the best step is 2-3 times
   Newton's) give the first trial; it is taken if it is > 0 and passes
   `armijo_holds`, else Armijo backtracking from t = 1 by halving, at most
   MAX_HALVINGS times; t = 0 where nothing decreases f enough (round-off level).

The formulas are written once, as numpy elementwise code: numpy evaluates them
on arrays (`newton_cg`, `logistic.objective`) and numba compiles them for
scalars where the compiled path calls them (`register_jitable`).  The sums over
rows are not shared: the compiled path adds row after row, numpy pairwise, and
each keeps its own order so that every result stays bit for bit what it was.
A compiled caller holds these functions in its build, so `newton` declares this
file to its cache (`solver_cache.cache_user_wide`): an edit here recompiles it.
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

ARMIJO = 1e-4  # sufficient decrease: f(t) <= f(0) - ARMIJO t slope
MAX_HALVINGS = 50
MAX_STEP = 16.0  # the 1-D minimizer's range for the step size: [0, MAX_STEP]
RAY_NEWTON_STEPS = 2
MIN_CURVATURE = 1e-300  # f(t)'s curvature floor in the 1-D Newton step


@register_jitable
def softplus(m):
    """log(1 + e^m) without overflow."""
    return np.maximum(m, 0.0) + np.log1p(np.exp(-np.abs(m)))


@register_jitable
def logloss(m, y):
    """The logistic loss of label y (0/1) at margin m."""
    return softplus(m) - y * m


def loss(M: np.ndarray, Y: np.ndarray, S: np.ndarray, C: float) -> np.ndarray:
    """C sum_i s_i logloss(y_i, m_i) per concept (row of M, Y and S), numpy's sums."""
    return C * (S * logloss(M, Y)).sum(axis=1)


@register_jitable
def start_intercept(positive, negative):
    """The intercept (w = 0) that fits the weighted class balance, from the
    weight of the positive and of the negative rows."""
    return np.log(positive / negative)


@register_jitable
def ray_penalty(t, q0, q1, q2):
    """0.5 |w - t sw|^2 from q0 = w . w, q1 = w . sw, q2 = sw . sw."""
    return 0.5 * (q0 - 2.0 * t * q1 + t * t * q2)


@register_jitable
def ray_newton_update(t, slope, curvature):
    """One 1-D Newton step on f(t) from f'(t) and f''(t), kept within [0, MAX_STEP]."""
    return np.minimum(np.maximum(t - slope / np.maximum(curvature, MIN_CURVATURE), 0.0), MAX_STEP)


@register_jitable
def armijo_holds(f_trial, f0, t, slope):
    """Whether f at step size t decreases f0 enough along a step of slope -f'(0) > 0."""
    return f_trial <= f0 - ARMIJO * t * slope
