"""Rule compile_solver: compile the classifier solver (numba, cached next to
its source) once, at the start of a run, while the dataset, feature and VAE
jobs run, so the first classifier job does not wait for it."""

from __future__ import annotations

import logging
import time

import numpy as np

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    start = time.perf_counter()
    log.info("compiling the classifier solver (about 20 s, once per checkout; cached in __pycache__)")
    from udm.models.logistic import fit_logistic_batched

    # one call with a dual-sized and a primal-sized concept compiles every path
    g = np.random.default_rng(0)
    X = g.normal(size=(12, 5))
    Y = np.array([[1, 0] * 6, [1, 1, 0] * 4], dtype=np.float64)
    S = np.ones_like(Y)
    S[0, 4:] = 0.0  # 4 rows < 5 features: the dual
    fit_logistic_batched(X, Y, S, C=1.0)
    import numba

    seconds = time.perf_counter() - start
    log.info("classifier solver ready in %.1f s", seconds)
    with open(outputs["marker"], "w", encoding="utf-8") as fh:
        fh.write(f"numba {numba.__version__}: solver compiled or loaded from cache in {seconds:.1f} s\n")
