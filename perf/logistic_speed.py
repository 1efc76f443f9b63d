"""Speed of the batched logistic solver against the scikit-learn reference.

One fold's realistic workload: ~100 concepts, N ~ 240 kept training images of 54
training instances (2-6 views each), and the input views the driver solves:
category-free LR on classical (703) or CNN (1983) features, a predefined group,
and UDM embeddings [mu, sigma] of latent sizes 12 / 50 / 100 (24 / 100 / 200).
Both solvers run in the same process on the same data and threads; the script
prints timings, the speed ratio and the largest probability difference, and
asserts nothing.

    python perf/logistic_speed.py [--concepts 100] [--threads 1]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "workflow" / "scripts"))

from udm.models.solvers.logistic import class_weights, fit_logistic_batched, fit_logistic_sklearn, predict_proba  # noqa: E402
from udm.models.standardize import Standardizer  # noqa: E402

VIEWS = {"lr classical": 703, "lr cnn": 1983, "predefined object": 350, "udm-12": 24, "udm-50": 100, "udm-100": 200}


def workload(d: int, n_concepts: int, seed: int, n_instances: int = 54, n_classes: int = 18):
    """Instance-structured, correlated features (views of an instance are alike),
    concepts = a few classes with 8% label noise, negatives = a random share of
    the non-positive instances; balanced weights."""
    g = np.random.default_rng(seed)
    views = g.integers(2, 7, n_instances)
    cls = np.arange(n_instances) % n_classes
    inst = np.repeat(np.arange(n_instances), views)
    rank = 12
    instance_factors = g.normal(size=(n_classes, rank))[cls] * 2 + g.normal(size=(n_instances, rank))
    Z = instance_factors[inst] + 0.5 * g.normal(size=(len(inst), rank))
    X = Z @ g.normal(size=(rank, d)) + 0.7 * g.normal(size=(len(inst), d))
    X = Standardizer().fit_transform(X).astype(np.float64)
    Y = np.zeros((n_concepts, len(inst)))
    S = np.zeros_like(Y)
    for k in range(n_concepts):
        positive = np.isin(cls, g.choice(n_classes, g.integers(1, 5), replace=False))
        positive ^= g.random(n_instances) < 0.08
        positive[0], positive[1] = True, False
        negative = ~positive & (g.random(n_instances) < g.uniform(0.3, 1.0))
        negative[1] = True
        Y[k] = positive[inst]
        S[k] = class_weights(Y[k][None], (positive | negative)[inst][None], "balanced")[0]
    return X, Y, S


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--concepts", type=int, default=100)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--C", type=float, default=1.0)
    args = parser.parse_args()
    total_b = total_s = 0.0
    print(
        f"{'view':<18} {'d':>5} {'N':>4} {'rows/concept':>12} {'batched s':>10} {'sklearn s':>10} {'ratio':>7} {'max |dp|':>9}"
    )
    with threadpool_limits(args.threads):
        fit_logistic_batched(*workload(10, 4, 0), C=1.0)  # warm-up: loads (or compiles) the solver
        for i, (name, d) in enumerate(VIEWS.items()):
            X, Y, S = workload(d, args.concepts, seed=i)
            t0 = time.perf_counter()
            cb, bb = fit_logistic_batched(X, Y, S, C=args.C)
            t1 = time.perf_counter()
            cs, bs = fit_logistic_sklearn(X, Y, S, C=args.C)
            t2 = time.perf_counter()
            dp = np.abs(predict_proba(X, cb, bb) - predict_proba(X, cs, bs)).max()
            total_b += t1 - t0
            total_s += t2 - t1
            print(
                f"{name:<18} {d:>5} {X.shape[0]:>4} {(S > 0).sum(1).mean():>12.0f} {t1 - t0:>10.3f} "
                f"{t2 - t1:>10.3f} {(t2 - t1) / (t1 - t0):>7.1f} {dp:>9.1e}",
                flush=True,
            )
    print(f"{'total':<18} {'':>5} {'':>4} {'':>12} {total_b:>10.3f} {total_s:>10.3f} {total_s / total_b:>7.1f}")


if __name__ == "__main__":
    main()
