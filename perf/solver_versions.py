"""Two versions of the classifier solver on the same workloads, on this machine, in
one run: seconds of each and whether their answers are bit-identical.

    python perf/solver_versions.py --baseline main            # a git revision of this repository
    python perf/solver_versions.py --baseline-dir /tmp/old    # a copy holding workflow/scripts/udm
    python perf/solver_versions.py --baseline main --repeat 7 --concepts 100 --cg-concepts 128

The workloads (made once, by this checkout, and given to both) are one fold's
input views as perf/logistic_speed.py shapes them (about 240 rows: the dual
path for 350-1983 columns, the primal for 24-200) and one Newton-CG case shaped
as perf/large_primal.py's, smaller.  Each version runs in its own processes
(`--repeat` rounds, the two alternating, so that a busy machine slows both
alike) on one BLAS thread, under the numeric pins the workflow's jobs run with
(`numerics.portable`; `--unpinned`: each library's own code path); a round times every workload `--inner` times, in CPU
seconds, after a warm-up fit that loads (or compiles) the solver.  Per workload
and version the fastest fit counts.  Prints the CPU, the table and the total
ratio; exits 1 if any answer (coefficients and intercepts) differs in a bit.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CHILD = "UDM_SOLVER_VERSIONS_CHILD"

# the solver's API, where each version keeps it
API_MODULES = ("udm.models.solvers.logistic", "udm.models.logistic")


def child(workloads: Path, inner: int) -> None:
    """Time every workload `inner` times (the fastest counts) with the `udm` on sys.path; print JSON."""
    import importlib

    import numpy as np
    from threadpoolctl import threadpool_limits

    for name in API_MODULES:
        try:
            api = importlib.import_module(name)
            break
        except ModuleNotFoundError:
            continue
    else:
        sys.exit(f"no solver API ({', '.join(API_MODULES)}) under {sys.path[0]}")
    data = np.load(workloads)
    names = json.loads(str(data["names"]))
    out = {"module": api.__file__, "seconds": {}, "digest": {}}
    with threadpool_limits(1):
        api.fit_logistic_batched(
            data[f"{names[0]}/X"][:, :5], data[f"{names[0]}/Y"][:2], data[f"{names[0]}/S"][:2], C=1.0
        )
        for name in names:
            X, Y, S = (data[f"{name}/{part}"] for part in "XYS")
            options = {"newton_cg": True} if name.startswith("newton-cg") else {}
            out["seconds"][name] = float("inf")
            for _ in range(inner):
                start = time.process_time()
                coef, intercept = api.fit_logistic_batched(X, Y, S, C=1.0, **options)
                out["seconds"][name] = min(out["seconds"][name], time.process_time() - start)
            out["digest"][name] = hashlib.sha256(coef.tobytes() + intercept.tobytes()).hexdigest()[:16]
    print(json.dumps(out))


def make_workloads(path: Path, concepts: int, cg_concepts: int, cg_rows: int, cg_columns: int) -> list[str]:
    import numpy as np

    sys.path[:0] = [str(REPO / "perf"), str(REPO / "workflow" / "scripts")]
    import large_primal
    import logistic_speed

    arrays, names = {}, []
    for i, (view, d) in enumerate(logistic_speed.VIEWS.items()):
        names.append(f"{view} ({d})")
        arrays.update(zip((f"{names[-1]}/{p}" for p in "XYS"), logistic_speed.workload(d, concepts, seed=i)))
    names.append(f"newton-cg ({cg_rows} x {cg_columns})")
    arrays.update(zip((f"{names[-1]}/{p}" for p in "XYS"), large_primal.workload(cg_rows, cg_columns, cg_concepts)))
    np.savez(path, names=json.dumps(names), **arrays)
    return names


def run_version(scripts: Path, workloads: Path, pins: dict[str, str], inner: int) -> dict:
    env = {
        **os.environ,
        **pins,
        CHILD: "1",
        "PYTHONPATH": str(scripts),
        "OMP_NUM_THREADS": "1",
        "OPENBLAS_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
    }
    result = subprocess.run(
        [sys.executable, __file__, "--workloads", str(workloads), "--inner", str(inner)],
        capture_output=True,
        text=True,
        env=env,
    )
    if result.returncode != 0:
        sys.exit(f"the solver under {scripts} failed:\n{result.stderr[-3000:]}")
    return json.loads(result.stdout.strip().splitlines()[-1])


def baseline_scripts(args, tmp: Path) -> Path:
    if args.baseline_dir:
        return Path(args.baseline_dir).resolve() / "workflow" / "scripts"
    archive = subprocess.run(
        ["git", "-C", str(REPO), "archive", args.baseline, "workflow/scripts"], capture_output=True, check=True
    )
    subprocess.run(["tar", "-x", "-C", str(tmp)], input=archive.stdout, check=True)
    return tmp / "workflow" / "scripts"


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--baseline", default="main", help="a git revision of this repository (default: main)")
    which.add_argument("--baseline-dir", help="a directory holding the baseline's workflow/scripts")
    parser.add_argument("--repeat", type=int, default=5, help="rounds per version (alternating)")
    parser.add_argument("--inner", type=int, default=3, help="fits of each workload per round")
    parser.add_argument("--concepts", type=int, default=100, help="concepts per fold view")
    parser.add_argument("--cg-concepts", type=int, default=64)
    parser.add_argument("--cg-rows", type=int, default=1500)
    parser.add_argument("--cg-columns", type=int, default=300)
    parser.add_argument("--unpinned", action="store_true", help="leave every library on its own code path")
    parser.add_argument("--workloads", type=Path, help=argparse.SUPPRESS)  # the child's input
    args = parser.parse_args(argv)
    if os.environ.get(CHILD):
        child(args.workloads, args.inner)
        return 0

    sys.path.insert(0, str(REPO / "workflow" / "scripts"))
    from udm.core.platform import cpu_info, portable_env

    pins = {} if args.unpinned else portable_env(cpu_info())

    with tempfile.TemporaryDirectory(prefix="udm-solver-versions-") as tmp:
        tmp = Path(tmp)
        versions = {"baseline": baseline_scripts(args, tmp), "this": REPO / "workflow" / "scripts"}
        workloads = tmp / "workloads.npz"
        names = make_workloads(workloads, args.concepts, args.cg_concepts, args.cg_rows, args.cg_columns)
        best = {v: dict.fromkeys(names, float("inf")) for v in versions}
        digests: dict[str, dict] = {}
        for _ in range(args.repeat):
            for version, scripts in versions.items():
                out = run_version(scripts, workloads, pins, args.inner)
                digests[version] = out["digest"]
                for name, seconds in out["seconds"].items():
                    best[version][name] = min(best[version][name], seconds)
    cpu = cpu_info()
    label = args.baseline_dir or args.baseline
    print(f"# {cpu['model']} ({', '.join(cpu['vector_extensions'])}), {os.cpu_count()} cores; one BLAS thread")
    print(
        f"# baseline: {label}; this: {REPO}; fastest of {args.repeat} alternating rounds x {args.inner} fits, "
        "CPU seconds; " + ("unpinned" if args.unpinned else "numerics.portable's pins")
    )
    print(f"{'workload':<28} {'baseline s':>10} {'this s':>8} {'this/base':>9}  identical")
    same = True
    for name in names:
        b, t = best["baseline"][name], best["this"][name]
        equal = digests["baseline"][name] == digests["this"][name]
        same &= equal
        print(f"{name:<28} {b:>10.3f} {t:>8.3f} {t / b:>9.3f}  {'yes' if equal else 'NO'}")
    total_b, total_t = sum(best["baseline"].values()), sum(best["this"].values())
    print(f"{'total':<28} {total_b:>10.3f} {total_t:>8.3f} {total_t / total_b:>9.3f}  {'yes' if same else 'NO'}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
