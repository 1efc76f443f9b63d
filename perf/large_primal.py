"""Large primal problems: the direct Newton path against the Newton-CG path.

A workload shaped like one fold of the 16x-scaled synthetic data's classical
features: N = 3865 rows, d = 703 correlated standardized columns, K = 260
concepts each on a random ~half of the rows, 5-15% positives, balanced class
weights.  Both paths run on the same data and one BLAS thread (as the jobs do);
the direct path on a spread subset of the concepts (its cost per concept does
not depend on how many there are), the CG path on all of them (it shares its
products across the concepts).  Prints seconds per concept, the ratio, the
largest probability difference and the objectives' largest relative
difference; asserts nothing.

    python perf/large_primal.py [--N 3865] [--d 703] [--concepts 260] [--direct 40] [--repeat 3]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "workflow" / "scripts"))

from udm.models.solvers.logistic import class_weights, fit_logistic_batched, objective, predict_proba  # noqa: E402


def workload(N: int, d: int, n_concepts: int, row_share: float = 0.5, seed: int = 0):
    """Correlated features (a rank-20 factor part plus noise), standardized;
    each concept: a random ~row_share of the rows, labels from a sparse linear
    rule with 5-15% positives, balanced weights."""
    g = np.random.default_rng(seed)
    X = g.normal(size=(N, 20)) @ g.normal(size=(20, d)) + 1.5 * g.normal(size=(N, d))
    X = (X - X.mean(0)) / X.std(0)
    included = g.random((n_concepts, N)) < row_share * g.uniform(0.8, 1.2, size=(n_concepts, 1))
    rule = g.normal(size=(n_concepts, d)) * (g.random((n_concepts, d)) < 0.05)
    score = rule @ X.T + 0.5 * g.normal(size=(n_concepts, N))
    positive_share = g.uniform(0.05, 0.15, size=(n_concepts, 1))
    Y = (np.argsort(np.argsort(-score, axis=1), axis=1) < positive_share * N).astype(np.float64)
    return X, Y, class_weights(Y, included, "balanced")


def timed(fit, repeat: int) -> tuple[float, tuple[np.ndarray, np.ndarray]]:
    """Least CPU seconds of `repeat` runs, and the last result."""
    best = np.inf
    for _ in range(repeat):
        start = time.process_time()
        result = fit()
        best = min(best, time.process_time() - start)
    return best, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--N", type=int, default=3865)
    parser.add_argument("--d", type=int, default=703)
    parser.add_argument("--concepts", type=int, default=260)
    parser.add_argument("--row-share", type=float, default=0.5, help="of the N rows, per concept (mean)")
    parser.add_argument("--direct", type=int, default=40, help="concepts timed on the direct path")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--C", type=float, default=1.0)
    args = parser.parse_args()
    X, Y, S = workload(args.N, args.d, args.concepts, args.row_share)
    some = np.linspace(0, args.concepts - 1, min(args.direct, args.concepts)).astype(int)
    with threadpool_limits(1):
        fit_logistic_batched(X[:, :5], Y[:2], S[:2], C=1.0)  # loads (or compiles) the solver
        direct_s, direct = timed(
            lambda: fit_logistic_batched(X, Y[some], S[some], C=args.C, newton_cg=False), args.repeat
        )
        cg_s, cg = timed(lambda: fit_logistic_batched(X, Y, S, C=args.C, newton_cg=True), args.repeat)
    dp = np.abs(predict_proba(X, *direct) - predict_proba(X, cg[0][some], cg[1][some])).max()
    f_direct = objective(X, Y[some], S[some], *direct, C=args.C)
    f_cg = objective(X, Y[some], S[some], cg[0][some], cg[1][some], C=args.C)
    rows, positive = (S > 0).sum(1).mean(), (Y * (S > 0)).sum() / (S > 0).sum()
    print(f"N {args.N}, d {args.d}, {args.concepts} concepts of {rows:.0f} rows, {100 * positive:.1f}% positive")
    print(f"direct Newton: {1e3 * direct_s / len(some):7.1f} ms/concept ({len(some)} concepts, {direct_s:.1f} s)")
    print(f"Newton-CG:     {1e3 * cg_s / args.concepts:7.1f} ms/concept ({args.concepts} concepts, {cg_s:.1f} s)")
    print(f"ratio {direct_s / len(some) / (cg_s / args.concepts):.2f}; max |dp| {dp:.1e}; "
          f"max relative objective difference {np.max(np.abs(f_cg - f_direct) / np.abs(f_direct)):.1e}")  # fmt: skip


if __name__ == "__main__":
    main()
