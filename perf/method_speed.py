"""Seconds per fold job of the methods beyond the paper (svm, mlp) beside the
paper's batched LR, on one fold's realistic workload (perf/logistic_speed.py's:
instance-structured features, ~240 kept training images of 54 instances at
100% data, concepts of a few classes each), through the methods interface
(`udm.models.methods.interface.fit_predict`, as the classifier job calls it), one thread.

A "fold job" here is one (setting, fold) of a classifier job: every concept of
the fold fitted on one input and scored on the test images. Prints the CPU,
seconds per fold job and per concept; asserts nothing.

    python perf/method_speed.py [--concepts 80] [--dims 703 1983] [--fractions 1.0 0.1]
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

from threadpoolctl import threadpool_limits

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "workflow" / "scripts"))
sys.path.insert(0, str(HERE))

from logistic_speed import workload  # noqa: E402

from udm.core.config import defaults  # noqa: E402
from udm.models.methods import interface as mth  # noqa: E402
from udm.models.training.checks import check_params  # noqa: E402


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def fold_job(method, X, Y, S, n_test: int, seed: int) -> float:
    pos, neg = (Y > 0) & (S > 0), (Y == 0) & (S > 0)
    rows = [("en", "pvdm", f"c{k}") for k in range(len(Y))]
    # CPU seconds of this (one-threaded) process: what the fold job costs on an
    # unloaded core, whatever else shares the machine
    start = time.process_time()
    mth.fit_predict(method, X, X[:n_test], pos, neg, rows=rows, fold=0, seed=seed, classifier=CLASSIFIER)
    return time.process_time() - start


CLASSIFIER = check_params(defaults("classifier"))
# config/config.yaml's low_resource: kernel, cnn and kernel+cnn columns, its fractions,
# and 2 negative strategies x 4 folds of each (the same cost)
LOW_RESOURCE_DIMS = [703, 1983, 2686]
LOW_RESOURCE_FRACTIONS = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 1.0]
LOW_RESOURCE_REPLICAS = 2 * 4


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--concepts", type=int, default=80)
    parser.add_argument("--dims", type=int, nargs="+", default=[703, 1983])
    parser.add_argument("--fractions", type=float, nargs="+", default=[1.0, 0.1])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--methods", nargs="+", default=["lr", "svm", "mlp"])
    parser.add_argument("--low-resource", action="store_true", help="the default config's low_resource grid")
    args = parser.parse_args()
    if args.low_resource:
        args.dims, args.fractions = LOW_RESOURCE_DIMS, LOW_RESOURCE_FRACTIONS
    config = defaults("methods")
    methods = {**mth.resolve(config, args.methods)}
    print(f"CPU: {cpu_name()}; one thread; {args.concepts} concepts per fold job")
    print("method | features | fraction | training rows | CPU s per fold job (best of repeats) | ms per concept")
    total = dict.fromkeys(methods, 0.0)
    with threadpool_limits(1):
        X, Y, S = workload(50, 4, seed=0, n_instances=18)
        for method in methods.values():  # warm-up: imports, the solver's load
            fold_job(method, X, Y, S, 10, seed=1)
        for d in args.dims:
            for fraction in args.fractions:
                n_instances = max(18, round(54 * fraction))  # at least one instance per class
                X, Y, S = workload(d, args.concepts, seed=d, n_instances=n_instances)
                for name, method in methods.items():
                    best = min(fold_job(method, X, Y, S, 60, seed=1) for _ in range(args.repeats))
                    total[name] += best
                    print(
                        f"{name} | {d} | {fraction:g} | {len(X)} | {best:.2f} | {1000 * best / args.concepts:.1f}",
                        flush=True,
                    )
    if args.low_resource:
        jobs = LOW_RESOURCE_REPLICAS * len(args.dims) * len(args.fractions)
        for name, seconds in total.items():
            print(f"low_resource, {name}: {LOW_RESOURCE_REPLICAS * seconds:.0f} s of one core ({jobs} fold jobs)")


if __name__ == "__main__":
    main()
