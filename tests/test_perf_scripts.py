"""The measuring scripts in perf/ keep working: every script answers `--help`,
and each one whose smallest real case is cheap runs it here (the figures are
not checked: benchmarks measure, the suite does not time them). The cases that
need a workflow run or minutes are in the slow tier."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PERF = REPO / "perf"
SCRIPTS = sorted(p.name for p in PERF.glob("*.py"))
TINY_CONFIG = REPO / ".test" / "config" / "config.yaml"
ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def perf(script: str, *args: str, cwd: Path = REPO, timeout: float = 600) -> str:
    result = subprocess.run(
        [sys.executable, str(PERF / script), *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env={**os.environ, **ONE_THREAD},
        timeout=timeout,
    )
    assert result.returncode == 0, (
        f"perf/{script} {' '.join(args)} failed:\n{result.stdout[-2000:]}\n{result.stderr[-3000:]}"
    )
    return result.stdout


def test_every_perf_script_is_covered_here():
    """A new script in perf/ gets a real case below (or says why it has only --help)."""
    covered = set(CHEAP) | set(SLOW) | set(HELP_ONLY) | OWN_CASE
    assert set(SCRIPTS) <= covered, sorted(set(SCRIPTS) - covered)
    assert len(SCRIPTS) > 10  # the glob found perf/


@pytest.mark.parametrize("script", SCRIPTS)
def test_help(script):
    out = perf(script, "--help", timeout=120)
    assert out.lstrip().startswith("usage:"), out[:500]


# smallest real cases that take seconds: script -> its arguments ("{repo}" is
# this checkout, "{tmp}" a temporary directory)
CHEAP = {
    "cnn_speed.py": "--images 2 --batch-sizes 1 --repeat 1",
    "content_digests.py": "--images 6 --size 8",
    "logistic_speed.py": "--concepts 2",
    "large_primal.py": "--N 200 --d 20 --concepts 4 --direct 2 --repeat 1",
    "method_speed.py": "--concepts 2 --dims 20 --fractions 1.0 --repeats 1",
    "solver_versions.py": "--baseline-dir {repo} --repeat 1 --inner 1 --concepts 2 --cg-concepts 2 --cg-rows 200 --cg-columns 20",
    "vae_optimizer.py": "--epochs 1 --repeat 1",
    "vae_stacking.py": "--features 20 --rows 40 --models 2 --latent 4 --epochs 1 --batch-size 32 --threads 1 --repeats 1",
}
# cases over ~20 s: a workflow run, or many processes (None: a test of its own below)
SLOW = {
    "fingerprints.py": "--json",
    "portable_numerics.py": None,  # test_portable_numerics_smallest_case: its --settings holds spaces
    "uw300_shape.py": "{tmp}",
    "run.py": None,  # test_solver_comparison_on_a_tiny_run
    "pvdm_blas_kernels.py": None,  # test_pvdm_kernels_on_a_tiny_run
    "predict_ranking.py": None,  # test_predict_ranking_smallest_case
}
# need the default config's final models or two finished runs (many minutes): --help only
# (schedule.py: tests/test_schedule.py runs it on a recorded log and benchmark files)
HELP_ONLY = {"predict_speed.py", "predict_ranking.py", "platform_noise.py", "schedule.py"}
# cheap, but reading files a case must write first: a test of its own below
OWN_CASE = {"scaling.py"}


def arguments(line: str, tmp: Path) -> list[str]:
    return [a.replace("{repo}", str(REPO)).replace("{tmp}", str(tmp)) for a in line.split()]


@pytest.mark.parametrize("script", sorted(CHEAP))
def test_smallest_case(script, tmp_path):
    assert perf(script, *arguments(CHEAP[script], tmp_path)).strip()


@pytest.mark.slow
@pytest.mark.parametrize("script", sorted(s for s, args in SLOW.items() if args is not None))
def test_smallest_slow_case(script, tmp_path):
    assert perf(script, *arguments(SLOW[script], tmp_path), timeout=1800).strip()


@pytest.mark.slow
def test_portable_numerics_smallest_case():
    out = perf("portable_numerics.py", "--repeat", "1", "--epochs", "1", "--images", "2", "--settings", "host default")
    assert out.strip()


@pytest.mark.slow
def test_predict_ranking_smallest_case(tmp_path):
    """The documented measure of `predict` end to end on a small dataset
    (.test/config/predict_ranking.yaml): the final models, their calibration's
    cross-validation and `predict`, scored by what the new objects' descriptions said."""
    config = REPO / ".test" / "config" / "predict_ranking.yaml"
    out = perf(
        "predict_ranking.py", "--said-only", "--images", "72", "--features", "kernel", "--configfile", str(config),
        "--keep", str(tmp_path / "run"), timeout=900,
    )  # fmt: skip
    for row in ("lr log_odds", "udm log_odds", "frequency", "class oracle"):
        assert row in out, out
    said = (tmp_path / "run" / "said_ranking_kernel_777.csv").read_text()
    assert said.startswith("ranking,precision_at_5,ndcg_at_10"), said[:200]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:
    """The test config's inputs of the classifier jobs (not the jobs themselves)."""
    workdir = tmp_path_factory.mktemp("tiny")
    cmd = [
        sys.executable, "-m", "snakemake", "predictions", "--omit-from", "train_classifiers", "--cores", "2",
        "--snakefile", str(REPO / "Snakefile"), "--directory", str(workdir), "--configfile", str(TINY_CONFIG),
    ]  # fmt: skip
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
    assert result.returncode == 0, result.stderr[-3000:]
    return workdir


@pytest.mark.slow
def test_solver_comparison_on_a_tiny_run(tiny_run):
    """perf/run.py --solvers-only times the real fit: it raises where its patch
    of the solvers' entry points times nothing."""
    out = perf(
        "run.py", "--solvers-only", str(tiny_run), "--configfile", str(TINY_CONFIG), "--dataset", "tiny",
        "--solver-threads", "1", "--solver-repeats", "1", timeout=1800,
    )  # fmt: skip
    assert "batched Newton" in out and "scikit-learn" in out


@pytest.mark.slow
def test_pvdm_kernels_on_a_tiny_run(tiny_run):
    out = perf(
        "pvdm_blas_kernels.py", "--results", str(tiny_run / "results" / "tiny"), "--lang", "en", "--fraction", "1.0",
        timeout=1800,
    )  # fmt: skip
    assert out.strip()


def finished_run(d: Path, images: int, shards: dict[str, list[float]]) -> Path:
    """The files perf/scaling.py reads of a run: the dataset summary and one
    benchmark file per job (seconds given, max_rss 100 MB a job)."""
    (d / "results" / "big" / "dataset").mkdir(parents=True)
    (d / "results" / "big" / "dataset" / "summary.json").write_text(f'{{"n_images": {images}}}')
    bench = d / "logs" / "big" / "benchmarks"
    header = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
    for stage, seconds in shards.items():
        for i, s in enumerate(seconds):
            # shards of half the images each
            half = images // 2
            name = f"{i * half}-{(i + 1) * half}" if i + 1 < len(seconds) else f"{i * half}-end"
            path = bench / (f"{stage}.tsv" if stage == "prepare_dataset" else f"{stage}/{name}.tsv")
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(header + f"{s}\t0:00:01\t100\t1\t1\t1\t0\t0\t90\t{s}\n")
    return d


def test_scaling_smallest_case(tmp_path):
    small = finished_run(tmp_path / "small", 10, {"prepare_dataset": [1.0], "extract_features/kernel": [2.0]})
    large = finished_run(tmp_path / "large", 100, {"prepare_dataset": [10.0], "extract_features/kernel": [9.0, 11.0]})
    figure = tmp_path / "scaling.png"
    out = perf("scaling.py", str(small), str(large), "--dataset", "big", "--figure", str(figure))
    assert "| extract_features (kernel) | 100 | 2 | 20.0 | 20.0 | 11.0 | 100 |" in out
    assert "extract_features (kernel): 10.0x the images, 10.00x the time" in out
    assert figure.stat().st_size > 0
