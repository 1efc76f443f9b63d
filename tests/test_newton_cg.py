"""Newton-CG (udm.models.solvers.newton_cg) against the direct Newton path and
scikit-learn, and the rule that sends problems to it."""

import warnings

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from udm.models.solvers import logistic
from udm.models.solvers.logistic import (
    CG_MIN_COLUMNS,
    CG_MIN_CONCEPTS,
    class_weights,
    fit_logistic_batched,
    fit_logistic_sklearn,
    newton_paths,
    objective,
    predict_proba,
)

D = CG_MIN_COLUMNS + 4  # above the rule's threshold: the problems the CG path is for


@pytest.fixture(autouse=True)
def one_thread():
    with threadpool_limits(1):
        yield


def correlated_features(g, N, d, rank=8, noise=0.8):
    X = g.normal(size=(N, rank)) @ g.normal(size=(rank, d)) + noise * g.normal(size=(N, d))
    return (X - X.mean(0)) / X.std(0)


def make_problem(N=900, d=D, K=6, seed=0, mode="balanced", X=None):
    """Concepts on random ~60-80% subsets of the rows (n > d), 5-30% positives
    from a noisy linear rule."""
    g = np.random.default_rng(seed)
    X = correlated_features(g, N, d) if X is None else X
    W = g.normal(size=(K, d)) / np.sqrt(d)
    shift = g.uniform(-3.0, -1.0, size=(K, 1))
    Y = (g.random((K, N)) < 1 / (1 + np.exp(-(3 * W @ X.T + shift)))).astype(float)
    Y[:, 0], Y[:, 1] = 1.0, 0.0
    included = g.random((K, N)) < g.uniform(0.6, 0.8, size=(K, 1))
    included[:, :2] = True
    return X, Y, class_weights(Y, included, mode)


def both_paths(X, Y, S, C=1.0, **kw):
    cg = fit_logistic_batched(X, Y, S, C=C, newton_cg=True, **kw)
    direct = fit_logistic_batched(X, Y, S, C=C, newton_cg=False, **kw)
    return cg, direct


def assert_same_optimum(X, Y, S, cg, reference, C=1.0, f_rtol=1e-8, p_atol=1e-5):
    f_cg, f_ref = objective(X, Y, S, *cg, C=C), objective(X, Y, S, *reference, C=C)
    assert (np.abs(f_cg - f_ref) <= f_rtol * np.abs(f_ref)).all(), np.max(np.abs(f_cg - f_ref) / np.abs(f_ref))
    assert np.abs(predict_proba(X, *cg) - predict_proba(X, *reference)).max() <= p_atol


def gradient_norm(X, Y, S, coef, intercept, C=1.0):
    r = S * (predict_proba(X, coef, intercept) - Y)
    return max(np.abs(coef + C * r @ X).max(), np.abs(C * r.sum(1)).max())


@pytest.mark.parametrize("mode", ["balanced", None])
def test_cg_reaches_the_direct_and_sklearn_optimum(mode):
    X, Y, S = make_problem(mode=mode, seed=1 if mode else 2)
    cg, direct = both_paths(X, Y, S)
    assert_same_optimum(X, Y, S, cg, direct)
    assert gradient_norm(X, Y, S, *cg) < 1e-4
    reference = fit_logistic_sklearn(X[:, :], Y[:3], S[:3], C=1.0, tol=1e-10, max_iter=5000)
    f_cg, f_sk = objective(X, Y[:3], S[:3], cg[0][:3], cg[1][:3], C=1.0), objective(X, Y[:3], S[:3], *reference, C=1.0)
    assert (f_cg <= f_sk + 1e-9 * np.abs(f_sk)).all()  # at least as good as scikit-learn's optimum
    assert (np.abs(f_cg - f_sk) <= 1e-8 * np.abs(f_sk)).all()
    assert np.abs(predict_proba(X, cg[0][:3], cg[1][:3]) - predict_proba(X, *reference)).max() < 1e-5


def test_concepts_on_disjoint_rows():
    """Each concept sees its own third of the rows: the shared preconditioner
    averages very different weights."""
    X, Y, S = make_problem(N=1200, K=3, seed=3)
    S = S.copy()
    for k in range(3):
        S[k, np.arange(1200) % 3 != k] = 0.0
        S[k, k], S[k, 3 + k] = S[k, k] or 1.0, S[k, 3 + k] or 1.0
        Y[k, k], Y[k, 3 + k] = 1.0, 0.0
    cg, direct = both_paths(X, Y, S)
    assert_same_optimum(X, Y, S, cg, direct)


def test_ill_conditioned_features():
    """Nearly collinear columns and a large C: condition numbers far beyond
    float32's, which the CG's float32 products must survive."""
    g = np.random.default_rng(4)
    base = g.normal(size=(900, D // 2))
    X = np.hstack([base, base + 1e-4 * g.normal(size=base.shape)]) * 3.0
    X, Y, S = make_problem(X=X, d=X.shape[1], K=4, seed=4)
    C = 100.0
    cg, direct = both_paths(X, Y, S, C=C)
    assert_same_optimum(X, Y, S, cg, direct, C=C)


def test_a_concept_that_converges_early_does_not_depend_on_the_batch():
    """Concept 0's tiny weights make its optimum nearly w = 0: it converges in
    a few steps while the others go on; its answer must not depend on the batch
    (beyond the solver's tolerance: the batch shares the preconditioner), nor
    theirs on it."""
    X, Y, S = make_problem(K=5, seed=5)
    S[0] *= 1e-4
    with pytest.warns(RuntimeWarning, match=r"4 of 5 .* \(concepts \[1, 2, 3, 4\]\)"):
        fit_logistic_batched(X, Y, S, C=1.0, max_iter=3, newton_cg=True)
    together = fit_logistic_batched(X, Y, S, C=1.0, newton_cg=True)
    alone = fit_logistic_batched(X, Y[:1], S[:1], C=1.0, newton_cg=True)
    assert_same_optimum(X, Y[:1], S[:1], (together[0][:1], together[1][:1]), alone)
    direct = fit_logistic_batched(X, Y, S, C=1.0, newton_cg=False)
    assert_same_optimum(X, Y, S, together, direct)


def test_unconverged_cg_fits_are_reported():
    X, Y, S = make_problem(K=3, seed=6)
    with pytest.warns(RuntimeWarning, match="did not converge in 2 Newton steps"):
        fit_logistic_batched(X, Y, S, C=1.0, max_iter=2, newton_cg=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        fit_logistic_batched(X, Y, S, C=1.0, newton_cg=True)


def test_the_rule_keeps_small_and_dual_problems_on_the_direct_path():
    many = 2 * CG_MIN_CONCEPTS
    # the default pipeline's shapes: primal embeddings (<= 201 columns), external features (51), and
    # high-dimensional features (703, 1280, 1983 columns) with fewer rows than columns (dual)
    for d, n in [(24, 240), (100, 2000), (201, 4000), (51, 4000), (703, 700), (1280, 900), (1983, 1983)]:
        dual, cg = newton_paths(np.full(many, n), d, 2 * n)
        assert not cg.any(), (d, n)
        assert dual.all() == (n <= d)
    dual, cg = newton_paths(np.full(many, 1950), 703, 3865)
    assert cg.all() and not dual.any()
    # too few concepts to share the products, or too few of X's rows per concept
    assert not newton_paths(np.full(CG_MIN_CONCEPTS - 1, 1950), 703, 3865)[1].any()
    assert not newton_paths(np.full(many, 800), 703, 3865 * 2)[1].any()
    # explicit choices; the dual stays dual
    assert not newton_paths(np.full(many, 1950), 703, 3865, newton_cg=False)[1].any()
    assert newton_paths(np.array([500, 50]), 100, 600, newton_cg=True)[1].tolist() == [True, False]


def test_small_problems_never_reach_the_cg_solver(monkeypatch):
    """The default path of a problem below the rule is the direct solver, bit
    for bit; a recording wrapper shows that the CG solver is not called."""
    calls = []
    real = logistic.truncated_newton.fit_concepts

    def recording(*args):
        calls.append(args[1].shape)
        return real(*args)

    monkeypatch.setattr(logistic.truncated_newton, "fit_concepts", recording)
    X, Y, S = make_problem(N=400, d=120, K=CG_MIN_CONCEPTS + 2, seed=7)
    auto = fit_logistic_batched(X, Y, S, C=1.0)
    direct = fit_logistic_batched(X, Y, S, C=1.0, newton_cg=False)
    assert calls == []
    np.testing.assert_array_equal(auto[0], direct[0])
    np.testing.assert_array_equal(auto[1], direct[1])
    fit_logistic_batched(X, Y, S, C=1.0, newton_cg=True)
    assert calls == [Y.shape]  # the wrapper does see calls


def test_mixed_calls_split_by_path():
    """Concepts of one call on different paths (some dual, some CG) get the
    same answers as when each path solves them alone."""
    X, Y, S = make_problem(N=700, K=4, seed=8)
    S = S.copy()
    S[0, 200:] = 0.0  # 200 rows < d: the dual
    S[0, :2] = 1.0
    mixed = fit_logistic_batched(X, Y, S, C=1.0, newton_cg=True)
    assert newton_paths((S > 0).sum(1), X.shape[1], X.shape[0], newton_cg=True)[1].tolist() == [False, True, True, True]
    dual_alone = fit_logistic_batched(X, Y[:1], S[:1], C=1.0)
    np.testing.assert_array_equal(mixed[0][0], dual_alone[0][0])
    cg_alone = fit_logistic_batched(X, Y[1:], S[1:], C=1.0, newton_cg=True)
    np.testing.assert_array_equal(mixed[0][1:], cg_alone[0])
