"""The jobs' Arrow memory pool: jemalloc unless the user chose one."""

import os
import subprocess
import sys

import pyarrow as pa
import pytest

CALL = "from udm.core.arrow_memory import use_retaining_pool; print(use_retaining_pool())"


def pool_in_fresh_process(**env: str) -> str:
    environ = {k: v for k, v in os.environ.items() if k != "ARROW_DEFAULT_MEMORY_POOL"}
    environ["PYTHONPATH"] = "workflow/scripts"
    done = subprocess.run([sys.executable, "-c", CALL], env={**environ, **env}, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


@pytest.mark.skipif(not hasattr(pa, "jemalloc_memory_pool"), reason="pyarrow without jemalloc")
def test_jobs_use_jemalloc_by_default():
    assert pool_in_fresh_process() == "jemalloc"


def test_the_users_choice_of_pool_wins():
    assert pool_in_fresh_process(ARROW_DEFAULT_MEMORY_POOL="system") == "system"
