"""Rule compile_solver: compile the classifier solver (numba) at the start of a
run, while the dataset, feature and VAE jobs run, so the first classifier job
does not wait for it. The build is cached user-wide (udm.models.solvers.solver_cache):
only a machine's first run of this solver source compiles; later runs, fresh
clones included, load it in about a second."""

from __future__ import annotations

import logging
import time

import numpy as np

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    start = time.perf_counter()
    from udm.models.solvers.logistic import fit_logistic_batched, solver_is_compiled
    from udm.models.solvers.newton import fit_concepts

    cached = solver_is_compiled()
    if cached:
        log.info("loading the compiled classifier solver from %s", fit_concepts.stats.cache_path)
    # otherwise the first fit below announces the compile (udm.models.solvers.logistic)

    # one call with a dual-sized and a primal-sized concept compiles every path
    g = np.random.default_rng(0)
    X = g.normal(size=(12, 5))
    Y = np.array([[1, 0] * 6, [1, 1, 0] * 4], dtype=np.float64)
    S = np.ones_like(Y)
    S[0, 4:] = 0.0  # 4 rows < 5 features: the dual
    fit_logistic_batched(X, Y, S, C=1.0)
    import numba

    seconds = time.perf_counter() - start
    how = "loaded from the cache" if cached else "compiled"
    log.info("classifier solver %s in %.1f s", how, seconds)
    with open(outputs["marker"], "w", encoding="utf-8") as fh:
        fh.write(f"numba {numba.__version__}: solver {how} in {seconds:.1f} s ({fit_concepts.stats.cache_path})\n")
