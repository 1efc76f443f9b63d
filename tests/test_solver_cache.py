"""The user-wide, content-keyed numba cache (udm.models.solvers.solver_cache): a second
checkout of the same source loads the first one's build instead of compiling,
and an edited source compiles anew. A tiny jitted module stands in for the solver."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parents[1] / "workflow" / "scripts"

MODULE = """
import helper
from udm.models.solvers.solver_cache import cache_user_wide

cache_user_wide(__file__, depends_on=(helper.__file__,))
from numba import njit


@njit(cache=True)
def twice(x):
    return {factor} * helper.offset(x)
"""

# a file whose function the cached one calls and holds in its build (as the skeleton)
HELPER = """
from numba.extending import register_jitable


@register_jitable
def offset(x):
    return x + {offset}
"""

RUN = """
import json, sys
sys.path[:0] = [{scripts!r}, {checkout!r}]
import tiny
value = tiny.twice(2.0)
print(json.dumps({{"hits": sum(tiny.twice.stats.cache_hits.values()), "path": tiny.twice.stats.cache_path, "value": value}}))
"""


def run_in(checkout: Path, cache: Path, **env_extra) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(UDM_CACHE_DIR=str(cache), **env_extra)
    code = RUN.format(scripts=str(SCRIPTS), checkout=str(checkout))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def checkout(root: Path, factor: int = 2, offset: int = 0) -> Path:
    root.mkdir(parents=True)
    (root / "tiny.py").write_text(MODULE.format(factor=factor))
    (root / "helper.py").write_text(HELPER.format(offset=offset))
    return root


def test_a_second_checkout_loads_the_first_ones_build(tmp_path):
    cache = tmp_path / "cache"
    first = run_in(checkout(tmp_path / "clone1"), cache)
    second = run_in(checkout(tmp_path / "clone2"), cache)
    assert first["hits"] == 0 and second["hits"] == 1
    assert first["path"] == second["path"] and Path(first["path"]).is_relative_to(cache)
    assert not (tmp_path / "clone2" / "__pycache__").exists() or not list(
        (tmp_path / "clone2" / "__pycache__").glob("*.nbi")
    )


def test_an_edited_source_compiles_anew(tmp_path):
    cache = tmp_path / "cache"
    run_in(checkout(tmp_path / "clone1"), cache)
    edited = run_in(checkout(tmp_path / "clone2", factor=3), cache)
    assert edited["hits"] == 0


def test_an_edited_dependency_compiles_anew(tmp_path):
    """numba checks only the cached function's own file; an edit of a file whose
    function it calls must not load the old build (it would compute the old sum)."""
    cache = tmp_path / "cache"
    run_in(checkout(tmp_path / "clone1"), cache)
    edited = run_in(checkout(tmp_path / "clone2", offset=1), cache)
    assert edited["hits"] == 0 and edited["value"] == 6.0


def test_numba_cache_dir_still_takes_precedence(tmp_path):
    own = tmp_path / "numba_own"
    result = run_in(checkout(tmp_path / "clone1"), tmp_path / "cache", NUMBA_CACHE_DIR=str(own))
    assert Path(result["path"]).is_relative_to(own)
