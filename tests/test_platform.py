"""The platform record (udm.core.platform, udm.report.platform) and the
numerics.portable switch's parse-time part."""

from __future__ import annotations

import copy

from udm.core.platform import PORTABLE_ENV, cpu_info, numeric_settings, portable_problem, same_platform
from udm.report.platform import platform_markdown

CPUINFO = """processor\t: 0
vendor_id\t: AuthenticAMD
cpu family\t: 25
model\t\t: 1
model name\t: AMD EPYC 7B13
flags\t\t: fpu sse2 ssse3 sse4_1 sse4_2 avx f16c fma avx2 bmi2

processor\t: 1
model name\t: ignored second block
"""


def record(**changes):
    base = {
        "cpu": {"model": "AMD EPYC 7B13", "vendor": "AuthenticAMD", "vector_extensions": ["avx", "fma", "avx2"]},
        "libraries": {"torch": "2.13.0+cpu", "numpy": "2.4.6"},
        "numerics": {"portable": True, "pinned": True, "environment": dict(PORTABLE_ENV)},
        "code_paths": {
            "torch_cpu_capability": "AVX2",
            "mkl": {"build": "oneMKL 2024.2", "code_path": "Intel(R) Architecture processors"},
            "onednn": {"build": "oneDNN v3.12.0", "code_path": "Intel AVX2"},
            "openblas": [{"library": "libscipy_openblas.so", "version": "0.3.30", "kernels": "Haswell"}],
            "numba": {"version": "0.68.1", "target_cpu": "haswell", "target_features": ""},
        },
        "threads": {"run_cores": 2},
    }
    rec = copy.deepcopy(base)
    for path, value in changes.items():
        *parents, leaf = path.split("__")
        node = rec
        for p in parents:
            node = node[p]
        node[leaf] = value
    return rec


def test_cpu_info_reads_the_first_processor(tmp_path):
    path = tmp_path / "cpuinfo"
    path.write_text(CPUINFO)
    info = cpu_info(path)
    assert info["model"] == "AMD EPYC 7B13 (family 25, model 1)"
    assert info["vendor"] == "AuthenticAMD"
    assert info["vector_extensions"] == ["sse2", "ssse3", "sse4_1", "sse4_2", "avx", "f16c", "fma", "avx2"]
    assert cpu_info(tmp_path / "missing")["vector_extensions"] == []


def test_portable_needs_avx2_and_fma():
    assert portable_problem({"model": "x", "vector_extensions": ["avx", "fma", "avx2", "avx512f"]}) is None
    message = portable_problem({"model": "Old CPU", "vector_extensions": ["sse4_2", "avx"]})
    assert "avx2, fma" in message and "run unpinned" in message


def test_numeric_settings_record_only_what_is_set():
    env = {"MKL_CBWR": "AVX2", "HOME": "/root", "OMP_NUM_THREADS": "1"}
    assert numeric_settings(True, env) == {
        "portable": True,
        "pinned": False,  # only one of the pins is set
        "environment": {"MKL_CBWR": "AVX2", "OMP_NUM_THREADS": "1"},
    }
    assert numeric_settings(True, {**env, **PORTABLE_ENV})["pinned"]


def test_same_platform_compares_code_paths_not_model_names():
    assert same_platform(record(), record(cpu__model="AMD EPYC 9654"))
    assert same_platform(record(), record(threads__run_cores=8))  # thread counts change no result
    assert not same_platform(record(), record(cpu__vector_extensions=["avx", "fma", "avx2", "avx512f"]))
    assert not same_platform(record(), record(code_paths__torch_cpu_capability="AVX512"))
    assert not same_platform(record(), record(libraries__torch="2.14.0+cpu"))
    assert not same_platform(record(), record(numerics__portable=False))


def test_markdown_names_cpu_paths_and_settings():
    text = platform_markdown(record())
    for expected in (
        "AMD EPYC 7B13",
        "avx2",
        "Intel AVX2",
        "Haswell",
        "haswell",
        "torch 2.13.0+cpu",
        "MKL_CBWR='AVX2'",
    ):
        assert expected in text
