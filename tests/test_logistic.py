"""The batched Newton solver against scikit-learn's LogisticRegression."""

import warnings

import numpy as np
import pytest
from sklearn.utils.class_weight import compute_class_weight
from threadpoolctl import threadpool_limits

from udm.models.solvers.logistic import (
    class_weights,
    fit_logistic_batched,
    fit_logistic_sklearn,
    objective,
    predict_proba,
)


@pytest.fixture(autouse=True)
def one_thread():
    """Small problems run fastest, and reproducibly, on one thread."""
    with threadpool_limits(1):
        yield


def make_problem(N=200, d=700, K=30, n_test=60, seed=0, mode="balanced"):
    """Shared correlated features, per-concept random included subsets and imbalance."""
    g = np.random.default_rng(seed)
    F = g.normal(size=(8, d))
    X = g.normal(size=(N + n_test, 8)) @ F + 0.8 * g.normal(size=(N + n_test, d))
    X = (X - X[:N].mean(0)) / X[:N].std(0)
    Xtr, Xte = X[:N], X[N:]
    W = g.normal(size=(K, d)) / np.sqrt(d)
    shift = g.uniform(-2.5, 0.5, size=(K, 1))  # imbalance: mostly rare positives
    Y = (g.random((K, N)) < 1 / (1 + np.exp(-(W @ Xtr.T * 3 + shift)))).astype(float)
    Y[:, 0], Y[:, 1] = 1.0, 0.0  # both classes present in every concept
    inc = g.random((K, N)) < g.uniform(0.3, 1.0, size=(K, 1))
    inc[:, :2] = True
    return Xtr, Xte, Y, class_weights(Y, inc, mode)


def test_balanced_weights_match_sklearn_compute_class_weight():
    g = np.random.default_rng(1)
    Y = (g.random((5, 40)) < 0.2).astype(float)
    Y[:, 0] = 1
    inc = g.random((5, 40)) < 0.7
    inc[:, 0] = True
    inc[:, 1] = True
    Y[:, 1] = 0
    S = class_weights(Y, inc, "balanced")
    for k in range(5):
        y = Y[k, inc[k]].astype(int)
        cw = compute_class_weight("balanced", classes=np.array([0, 1]), y=y)
        np.testing.assert_allclose(S[k, inc[k]], cw[y])
        assert (S[k, ~inc[k]] == 0).all()
    np.testing.assert_array_equal(class_weights(Y, inc, None), inc.astype(float))
    with pytest.raises(ValueError):
        class_weights(Y, inc, "weird")


def test_tile_weights_equal_repeating_the_minority_rows():
    """`class_weight: tile` is the research code's `minority *= n_major //
    n_minor`: the same fit as on the minority's rows repeated that often."""
    g = np.random.default_rng(4)
    X = g.normal(size=(23, 6))
    y = np.zeros(23)
    y[:5] = 1.0  # 5 positives, 18 negatives: each positive 18 // 5 = 3 times
    S = class_weights(y[None], np.ones((1, 23), bool), "tile")
    np.testing.assert_array_equal(S[0], np.where(y == 1, 3.0, 1.0))
    tiled = np.concatenate([np.tile(X[:5], (3, 1)), X[5:]])
    tiled_y = np.concatenate([np.ones(15), np.zeros(18)])
    for C in (1.0, 1e5):
        weighted = fit_logistic_batched(X, y[None], S, C=C)
        repeated = fit_logistic_batched(tiled, tiled_y[None], np.ones((1, 33)), C=C)
        np.testing.assert_allclose(weighted[0], repeated[0], rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(weighted[1], repeated[1], rtol=1e-6, atol=1e-8)
    # the majority positive: the negatives are tiled; excluded rows stay 0; balanced classes 1 each
    Y = np.array([[1, 1, 1, 1, 1, 0, 0, 0], [1, 1, 0, 0, 1, 0, 0, 0]], float)
    inc = np.array([[1, 1, 1, 1, 1, 1, 1, 0], [1, 1, 1, 1, 0, 0, 0, 0]], bool)
    np.testing.assert_array_equal(class_weights(Y, inc, "tile"), [[1, 1, 1, 1, 1, 2, 2, 0], [1, 1, 1, 1, 0, 0, 0, 0]])


@pytest.mark.parametrize("d, mode", [(700, "balanced"), (50, "balanced"), (50, None)])
def test_batched_agrees_with_sklearn(d, mode):
    Xtr, Xte, Y, S = make_problem(d=d, K=12, mode=mode, seed=d)
    C = 1.0
    cb, bb = fit_logistic_batched(Xtr, Y, S, C=C)
    cs, bs = fit_logistic_sklearn(Xtr, Y, S, C=C)
    pb, ps = predict_proba(Xte, cb, bb), predict_proba(Xte, cs, bs)
    assert np.abs(pb - ps).max() < 1e-4
    clear = np.abs(ps - 0.5) >= 1e-4
    np.testing.assert_array_equal((pb > 0.5)[clear], (ps > 0.5)[clear])
    fb, fs = objective(Xtr, Y, S, cb, bb, C=C), objective(Xtr, Y, S, cs, bs, C=C)
    scale = 1 + np.abs(fs)
    assert (fb <= fs + 1e-9 * scale).all()  # at least as good as the reference optimum
    assert (np.abs(fb - fs) <= 1e-6 * scale).all()


@pytest.mark.parametrize("d", [30, 300, 600])  # 600: the blocked Hessian product
def test_optimality_conditions_and_both_spaces(d):
    Xtr, _, Y, S = make_problem(N=120, d=d, K=12, seed=3)
    C = 0.5
    results = {space: fit_logistic_batched(Xtr, Y, S, C=C, space=space) for space in ("dual", "primal")}
    for coef, intercept in results.values():
        p = predict_proba(Xtr, coef, intercept)
        r = S * (p - Y)
        grad_w = coef + C * r @ Xtr
        grad_b = C * r.sum(1)
        assert np.abs(grad_w).max() < 1e-6
        assert np.abs(grad_b).max() < 1e-6
    np.testing.assert_allclose(results["dual"][0], results["primal"][0], atol=1e-7)
    np.testing.assert_allclose(results["dual"][1], results["primal"][1], atol=1e-7)


def test_excluded_rows_have_no_influence():
    Xtr, Xte, Y, S = make_problem(N=100, d=200, K=8, seed=4)
    coef, intercept = fit_logistic_batched(Xtr, Y, S, C=1.0)
    X2, Y2 = Xtr.copy(), Y.copy()
    excluded_everywhere = (S == 0).all(axis=0)
    # make some rows excluded for all concepts, then scramble them
    S2 = S.copy()
    S2[:, 50:60] = 0
    base = fit_logistic_batched(Xtr, Y, S2, C=1.0)
    X2[50:60] = 1e3 * np.random.default_rng(0).normal(size=(10, Xtr.shape[1]))
    Y2[:, 50:60] = 1 - Y2[:, 50:60]
    moved = fit_logistic_batched(X2, Y2, S2, C=1.0)
    np.testing.assert_allclose(moved[0], base[0], atol=1e-9)
    np.testing.assert_allclose(moved[1], base[1], atol=1e-9)
    # and excluding those rows did change the fit (the check above can fail)
    assert not excluded_everywhere[50:60].all()
    assert np.abs(base[0] - coef).max() > 1e-3


def test_concept_batches_are_independent():
    Xtr, _, Y, S = make_problem(N=90, d=120, K=10, seed=5)
    together = fit_logistic_batched(Xtr, Y, S, C=2.0)
    alone = fit_logistic_batched(Xtr, Y[3:4], S[3:4], C=2.0)
    np.testing.assert_allclose(together[0][3], alone[0][0], atol=1e-8)
    np.testing.assert_allclose(together[1][3], alone[1][0], atol=1e-8)


def test_concept_without_both_classes_is_rejected():
    Xtr, _, Y, S = make_problem(N=50, d=20, K=3, seed=6)
    S = S.copy()
    S[1, Y[1] == 0] = 0
    with pytest.raises(ValueError, match="lack a positive or a negative"):
        fit_logistic_batched(Xtr, Y, S, C=1.0)


def test_ill_conditioned_systems_still_reach_the_optimum():
    """With C = 1e6 and nearly duplicated columns the Newton systems have condition
    numbers far beyond float32's reach: the solver must notice (failed factor or
    no descent) and factor in float64, ending at the same optimum in both spaces."""
    g = np.random.default_rng(7)
    base = g.normal(size=(80, 10))
    X = np.hstack([base, base + 1e-6 * g.normal(size=base.shape)]) * 30.0
    Y = (g.random((4, 80)) < 0.4).astype(float)
    Y[:, 0], Y[:, 1] = 1.0, 0.0
    S = class_weights(Y, np.ones_like(Y, dtype=bool), "balanced")
    C = 1e6
    f = {}
    for space in ("dual", "primal"):
        coef, intercept = fit_logistic_batched(X, Y, S, C=C, space=space)
        r = S * (predict_proba(X, coef, intercept) - Y)
        # the gradient relative to the size of its terms (the dual's float64
        # round-off at this conditioning is ~5e-7)
        scale = np.abs(coef).max() + C * np.abs(r).sum(1, keepdims=True) * np.abs(X).max()
        assert (np.abs(coef + C * r @ X) / scale).max() < 1e-6
        assert (np.abs(C * r.sum(1, keepdims=True)) / scale).max() < 1e-6
        f[space] = objective(X, Y, S, coef, intercept, C=C)
    np.testing.assert_allclose(f["dual"], f["primal"], rtol=1e-10)


def raw_mu_sigma(seed=0, N=400, latent=100, active=15, K=12):
    """A raw VAE embedding [mu, sigma] at 10% data: most latent units collapsed
    (mu ~ 0, sigma ~ 1, near-constant), 20-60 rows per concept (the dual)."""
    g = np.random.default_rng(seed)
    mu = np.hstack([g.normal(size=(N, active)), 0.01 * g.normal(size=(N, latent - active))])
    sigma = np.hstack([0.1 + 0.02 * g.random((N, active)), 0.99 + 0.002 * g.random((N, latent - active))])
    Y, inc = np.zeros((K, N)), np.zeros((K, N), bool)
    for k in range(K):
        score = mu[:, :active] @ g.normal(size=active) + 2.0 * g.normal(size=N)
        Y[k] = score > np.quantile(score, 0.8)
        n = int(g.integers(20, 60))
        pos = g.choice(np.flatnonzero(Y[k] == 1), size=n // 3, replace=False)
        inc[k, pos] = True
        inc[k, g.choice(np.flatnonzero(Y[k] == 0), size=n - n // 3, replace=False)] = True
    return np.hstack([mu, sigma]), Y, class_weights(Y, inc, "balanced")


def test_large_c_on_near_constant_columns_reaches_the_optimum_in_the_dual():
    """At C = 1e5 the dual's Schur complement for the intercept cancels to
    nothing when near-constant columns (raw sigmas) nearly span the intercept:
    the first step found no decrease and concepts were left at w = 0, a
    constant classifier. The stable form must end where the primal ends."""
    X, Y, S = raw_mu_sigma()
    C = 1e5
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # every concept converges
        dual = fit_logistic_batched(X, Y, S, C=C, space="dual")
    primal = fit_logistic_batched(X, Y, S, C=C, space="primal")
    assert (np.abs(dual[0]).max(axis=1) > 0).all()
    f_dual, f_primal = objective(X, Y, S, *dual, C=C), objective(X, Y, S, *primal, C=C)
    np.testing.assert_allclose(f_dual, f_primal, rtol=1e-9)


def test_unconverged_fits_are_reported():
    Xtr, _, Y, S = make_problem(N=60, d=40, K=3, seed=8)
    with pytest.warns(RuntimeWarning, match="did not converge in 1 Newton steps"):
        fit_logistic_batched(Xtr, Y, S, C=1.0, max_iter=1)


@pytest.mark.parametrize("space", ["dual", "primal"])
def test_chebyshev_steps_reach_the_same_optimum(monkeypatch, space):
    """Third-order (Chebyshev) steps must end where plain Newton steps end, in
    fewer steps."""
    import udm.models.solvers.logistic as logistic

    Xtr, _, Y, S = make_problem(N=150, d=60 if space == "primal" else 300, K=10, seed=9)
    chebyshev = fit_logistic_batched(Xtr, Y, S, C=1.0, space=space, tol=1e-10)
    monkeypatch.setattr(logistic, "_THIRD_ORDER", False)
    newton = fit_logistic_batched(Xtr, Y, S, C=1.0, space=space, tol=1e-10)
    np.testing.assert_allclose(chebyshev[0], newton[0], atol=1e-7)
    np.testing.assert_allclose(chebyshev[1], newton[1], atol=1e-7)
    p = predict_proba(Xtr, *chebyshev)
    assert np.abs(chebyshev[0] + S * (p - Y) @ Xtr).max() < 1e-6

    def steps_needed():
        for k in range(1, 30):
            with warnings.catch_warnings():
                warnings.simplefilter("error", RuntimeWarning)
                try:
                    fit_logistic_batched(Xtr, Y, S, C=1.0, space=space, max_iter=k)
                    return k
                except RuntimeWarning:
                    pass

    plain = steps_needed()
    monkeypatch.setattr(logistic, "_THIRD_ORDER", True)
    third_order = steps_needed()
    assert plain is not None and third_order is not None and third_order < plain


def test_line_search_never_settles_on_a_zero_step():
    """Where f along the step is far from quadratic the 1-D Newton minimizer
    can clamp at t = 0, which passes Armijo trivially; that left concepts stuck
    until max_iter on large data.  A descent direction must get a step t > 0."""
    from udm.models.solvers import newton

    ray = dict(
        q0=0.0, q1=0.0, q2=0.01, m=np.zeros(2), dm=np.array([-1.0, 1.0]), y=np.array([1.0, 0.0]), s=np.ones(2), C=1.0
    )
    f0 = newton.ray_value(0.0, **ray)
    slope = 1.0  # -f'(0): the margins move towards the labels
    t = newton.line_search(0.0, f0, slope, **ray)  # as if the minimizer had clamped at 0
    assert t > 0
    assert newton.ray_value(t, **ray) <= f0 - 1e-4 * t


def test_gram_blocks_from_the_rows_equal_those_from_G(monkeypatch):
    """The dual's Gram blocks come from G = X X^T up to MAX_GRAM_ENTRIES, from
    the concept's rows beyond it: both must give the same fit."""
    from udm.models.solvers import logistic

    Xtr, _, Y, S = make_problem(N=120, d=300, K=6, seed=11)
    with_gram = fit_logistic_batched(Xtr, Y, S, C=1.0, space="dual")
    monkeypatch.setattr(logistic, "MAX_GRAM_ENTRIES", 0)
    from_rows = fit_logistic_batched(Xtr, Y, S, C=1.0, space="dual")
    np.testing.assert_allclose(from_rows[0], with_gram[0], atol=1e-7)
    np.testing.assert_allclose(from_rows[1], with_gram[1], atol=1e-7)


def test_the_one_time_compile_is_announced_only_without_a_cached_build(tmp_path, caplog):
    """A cold cache (a fresh checkout: here an empty NUMBA_CACHE_DIR) logs that the
    solver compiles, once; a process that has it logs nothing."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    from udm.models.solvers import logistic

    scripts = Path(__file__).resolve().parents[1] / "workflow" / "scripts"
    code = f"""
import logging, sys
sys.path.insert(0, {str(scripts)!r})
logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
from udm.models.solvers import logistic
print(logistic.announce_compile())
"""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    cold = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert cold.stdout.strip() == "True"
    assert "compiling the classifier solver (numba), once per machine" in cold.stderr
    assert str(tmp_path) in cold.stderr  # where the build is cached

    Xtr, _, Y, S = make_problem(N=30, d=5, K=2)
    fit_logistic_batched(Xtr, Y, S, C=1.0)  # compiled (or loaded from the cache) by now
    with caplog.at_level("INFO", logger="udm.models.solvers.logistic"):
        assert logistic.announce_compile() is False
    assert not caplog.records
