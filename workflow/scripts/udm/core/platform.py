"""The numeric platform of a run: what decides the last bits of its results.

torch (MKL, oneDNN and its own vectorized kernels), OpenBLAS (numpy, scipy: the
classifier solver's LAPACK/BLAS, gensim's PV-DM) and numba each pick a code path
by the CPU they run on, so the same code and seeds give results that differ in
the last bits from one CPU to another, and the VAE amplifies such bits into
different embeddings.  `numerics.portable` pins every one of them to the AVX2
path (`PORTABLE_ENV`), which every x86-64 CPU of the last decade has.

`platform_record` gathers what a results comparison needs to know (CPU, code
paths taken, library versions, numeric settings); it imports torch, so only a
job calls it.  The rest of this module is light: the DAG's parse calls it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from importlib import metadata
from pathlib import Path

# numerics.portable: every library on its AVX2 code path (x86-64-v3: AVX2 + FMA)
PORTABLE_ENV = {
    # MKL's conditional numerical reproducibility, AVX2 branch (sgemm etc. under torch)
    "MKL_CBWR": "AVX2",
    # oneDNN's ISA ceiling (torch's convolutions, the CNN)
    "ONEDNN_MAX_CPU_ISA": "AVX2",
    # torch's own vectorized kernels (elementwise, reductions, Adam's fused step)
    "ATEN_CPU_CAPABILITY": "avx2",
    # OpenBLAS's kernels (numpy's and scipy's copies): the solver's BLAS/LAPACK, PV-DM
    "OPENBLAS_CORETYPE": "Haswell",
    # numba's target: the CPU name alone; "" keeps numba from adding the host's features
    "NUMBA_CPU_NAME": "haswell",
    "NUMBA_CPU_FEATURES": "",
}
# what the portable path needs of the CPU (/proc/cpuinfo flag names)
PORTABLE_NEEDS = ("avx", "avx2", "fma")
# numpy and OpenCV dispatch their own SIMD loops (numpy: SVML for power, arctan2
# and more; OpenCV: blur, resize) to AVX-512 where the CPU has it; their pins take
# names of what to switch off, so they are set on AVX-512 CPUs only (elsewhere
# OpenCV warns of each unknown name).  The synthetic renderer is dispatch-sensitive:
# OpenCV's SSE4 path flips one pixel in 17 of 81 views against its AVX2 path.
AVX512_DISPATCH_ENV = {
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",
    "OPENCV_CPU_DISABLE": "AVX512F,AVX512-COMMON,AVX512-SKX,AVX512-CNL,AVX512-CLX,AVX512-ICL,AVX_VNNI",
}

# variables that change a run's numbers (or its code paths); recorded when set
NUMERIC_ENV = (
    *PORTABLE_ENV,
    *AVX512_DISPATCH_ENV,
    "MKL_ENABLE_INSTRUCTIONS",
    "MKL_DEBUG_CPU_TYPE",
    "DNNL_MAX_CPU_ISA",
    "OMP_NUM_THREADS",
    "MKL_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "PYTHONHASHSEED",
)
# /proc/cpuinfo flags worth naming: the vector extensions the libraries dispatch on
VECTOR_FLAGS = (
    "sse2",
    "ssse3",
    "sse4_1",
    "sse4_2",
    "avx",
    "f16c",
    "fma",
    "avx2",
    "avx512f",
    "avx512dq",
    "avx512bw",
    "avx512vl",
    "avx512_vnni",
    "avx512_bf16",
    "amx_tile",
)
LIBRARIES = ("torch", "numpy", "scipy", "numba", "llvmlite", "gensim", "scikit-learn", "opencv-python-headless")


def cpu_info(cpuinfo: str | Path = "/proc/cpuinfo") -> dict:
    """CPU model, vendor and vector extensions (empty where /proc/cpuinfo is missing)."""
    try:
        text = Path(cpuinfo).read_text(encoding="utf-8", errors="replace")
    except OSError:
        return {"model": "unknown", "vendor": "unknown", "vector_extensions": []}
    fields: dict[str, str] = {}
    for line in text.splitlines():
        if not line.strip():
            break  # the first processor's block is enough
        key, _, value = line.partition(":")
        fields[key.strip()] = value.strip()
    flags = set(fields.get("flags", "").split())
    model = fields.get("model name", "unknown")
    if "cpu family" in fields:
        model += f" (family {fields['cpu family']}, model {fields.get('model', '?')})"
    return {
        "model": model,
        "vendor": fields.get("vendor_id", "unknown"),
        "vector_extensions": [f for f in VECTOR_FLAGS if f in flags],
    }


def portable_problem(cpu: dict) -> str | None:
    """Why this CPU cannot take the portable path (None when it can)."""
    if not cpu["vector_extensions"]:
        return None  # flags unknown (not Linux): let the libraries decide
    missing = [f for f in PORTABLE_NEEDS if f not in cpu["vector_extensions"]]
    if missing:
        return (
            f"config numerics.portable: true pins the AVX2 code path, but this CPU ({cpu['model']}) lacks "
            f"{', '.join(missing)}: its jobs run unpinned, and its tables match other machines' within "
            "seed noise only (docs/reproducibility.md); set numerics.portable: false to silence this"
        )
    return None


def portable_env(cpu: dict) -> dict[str, str]:
    """The variables `numerics.portable` sets on this CPU: every library on its
    AVX2 path, and on an AVX-512 CPU numpy's and OpenCV's dispatch held there too."""
    if "avx512f" in cpu.get("vector_extensions", []):
        return {**PORTABLE_ENV, **AVX512_DISPATCH_ENV}
    return dict(PORTABLE_ENV)


def numeric_settings(portable: bool, environ=os.environ) -> dict:
    """The run's numeric settings: the switch, whether its pins are in force (not
    on a CPU without the pinned path), and every numeric variable set."""
    return {
        "portable": bool(portable),
        "pinned": all(environ.get(k) == v for k, v in portable_env(cpu_info()).items()),
        "environment": {k: environ[k] for k in NUMERIC_ENV if k in environ},
    }


def library_versions() -> dict:
    versions = {"python": sys.version.split()[0]}
    for name in LIBRARIES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def parse_identity(portable: bool) -> dict:
    """What the DAG knows of the platform without importing torch: a change of
    it reruns the record (Snakemake's params trigger)."""
    return {"cpu": cpu_info(), "libraries": library_versions(), "numerics": numeric_settings(portable)}


# run in a child process: MKL and oneDNN print the code path they dispatch to
# when their verbose mode is on, which is read when they load
_VERBOSE_PROBE = """
import torch
a = torch.ones(64, 64)
(a @ a).sum()
torch.nn.functional.conv2d(torch.ones(1, 32, 56, 56), torch.ones(32, 32, 3, 3))  # big enough for oneDNN
"""


def _verbose_lines() -> list[str]:
    env = {**os.environ, "MKL_VERBOSE": "1", "ONEDNN_VERBOSE": "1"}
    try:
        done = subprocess.run(
            [sys.executable, "-c", _VERBOSE_PROBE], env=env, capture_output=True, text=True, timeout=120, check=False
        )
    except (OSError, subprocess.TimeoutExpired):
        return []
    return (done.stdout + done.stderr).splitlines()


def _mkl_path(lines: list[str]) -> str | None:
    # "MKL_VERBOSE oneMKL 2024.2 Product build 20240605 for Intel(R) 64 architecture Intel(R)
    #  Advanced Vector Extensions 2 (Intel(R) AVX2) enabled processors, Lnx 2.00GHz lp64 gnu_thread"
    for line in lines:
        if line.startswith("MKL_VERBOSE") and "architecture" in line:
            tail = line.split("architecture", 1)[1]
            return tail.split(", Lnx")[0].strip() or None
    return None


def _onednn_path(lines: list[str]) -> str | None:
    # "onednn_verbose,v1,info,cpu,isa:Intel AVX2 with Intel DL Boost"
    for line in lines:
        if "verbose" in line and ",isa:" in line:
            return line.split(",isa:", 1)[1].strip()
    return None


def code_paths() -> dict:
    """The code paths this process's libraries take (imports torch, numba)."""
    import numba
    import scipy.linalg  # noqa: F401  (loads scipy's OpenBLAS, which the solver and PV-DM use)
    import threadpoolctl
    import torch
    from numba.core import config as numba_config

    config_text = torch.__config__.show()
    mkl = next((line.strip(" -") for line in config_text.splitlines() if "Math Kernel Library" in line), None)
    onednn = next((line.strip(" -") for line in config_text.splitlines() if "MKL-DNN" in line), None)
    lines = _verbose_lines()
    import llvmlite.binding as llvm

    blas = sorted(
        (
            {
                "library": Path(info["filepath"]).name,
                "version": info.get("version"),
                "kernels": info.get("architecture"),
            }
            for info in threadpoolctl.threadpool_info()
            if info.get("user_api") == "blas"
        ),
        key=lambda b: b["library"],
    )
    return {
        "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "mkl": {"build": mkl, "code_path": _mkl_path(lines)},
        "onednn": {"build": onednn, "code_path": _onednn_path(lines)},
        "openblas": blas,
        "numba": {
            "version": numba.__version__,
            "target_cpu": numba_config.CPU_NAME or llvm.get_host_cpu_name(),
            "target_features": "host" if numba_config.CPU_FEATURES is None else numba_config.CPU_FEATURES,
        },
    }


def platform_record(portable: bool, threads: dict, fingerprints: dict | None = None) -> dict:
    """Everything about the platform that decides a result's last bits; with the
    numeric fingerprints of its stages (udm.numerics.fingerprint) where given."""
    record = {
        **parse_identity(portable),
        "code_paths": code_paths(),
        "threads": threads,
    }
    if fingerprints is not None:
        record["fingerprints"] = fingerprints
    return record


def same_platform(a: dict, b: dict) -> bool:
    """Would the two runs take the same code paths? (CPU features, code paths,
    library versions and numeric settings; not the CPU's model name: two models
    with the same paths compute the same bits; not the thread counts: every
    torch computation runs on one thread and the solver's results do not depend
    on its threads)."""

    def key(r):
        return json.dumps(
            {
                "vector_extensions": r.get("cpu", {}).get("vector_extensions"),
                "code_paths": r.get("code_paths"),
                "libraries": r.get("libraries"),
                "numerics": r.get("numerics"),
            },
            sort_keys=True,
        )

    return key(a) == key(b)
