"""Code known by content: a rule's jobs carry a digest of the library modules
its script imports (udm.core.code_digest), so editing one reruns exactly the
stages that import it; comments and formatting do not count."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from dry_runs import planned_rules

from udm.core.code_digest import Library

REPO = Path(__file__).resolve().parents[1]
SCRIPTS = REPO / "workflow" / "scripts"
TINY_CONFIG = REPO / ".test" / "config" / "config.yaml"


def package(root: Path, files: dict[str, str]) -> Library:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return Library(root, cache_path=root / "cache.json")


def test_closure_follows_imports_at_any_depth_and_ignores_comments(tmp_path):
    lib = package(
        tmp_path,
        {
            "udm/__init__.py": "",
            "udm/a.py": "from udm.b import f\n",
            "udm/b.py": "def f():\n    from udm import c  # lazy\n    return c.X\n",
            "udm/c.py": "X = 1\n",
            "udm/d.py": "Y = 2\n",
            "script.py": "from udm import a\n",
        },
    )
    closure = [p.relative_to(tmp_path).as_posix() for p in lib.closure(tmp_path / "script.py")]
    assert closure == ["udm/__init__.py", "udm/a.py", "udm/b.py", "udm/c.py"]
    before = lib.digest(tmp_path / "script.py")
    (tmp_path / "udm" / "c.py").write_text("# the constant\nX  =  1   # one\n")
    assert Library(tmp_path, cache_path=tmp_path / "cache.json").digest(tmp_path / "script.py") == before
    (tmp_path / "udm" / "c.py").write_text("X = 2\n")
    assert Library(tmp_path, cache_path=tmp_path / "cache.json").digest(tmp_path / "script.py") != before
    (tmp_path / "udm" / "d.py").write_text("Y = 3\n")  # imported by nothing the script runs
    after = Library(tmp_path, cache_path=None).digest(tmp_path / "script.py")
    assert after == Library(tmp_path, cache_path=tmp_path / "cache.json").digest(tmp_path / "script.py")


def test_the_stages_depend_on_the_modules_of_their_method():
    lib = Library(SCRIPTS, cache_path=None)

    def closure(script):
        return {p.relative_to(SCRIPTS).as_posix() for p in lib.closure(SCRIPTS / f"{script}.py")}

    assert "udm/models/embedding/vae.py" in closure("pretrain_vae")
    assert "udm/models/embedding/vae.py" not in closure("extract_features")
    assert "udm/text/tokenize.py" in closure("tokenize_descriptions")
    assert "udm/features/kernel.py" in closure("extract_features")


def snakemake(workdir: Path, snakefile: Path, *args: str) -> str:
    cmd = [sys.executable, "-m", "snakemake", *args, "--cores", "2", "--snakefile", str(snakefile)]
    cmd += ["--directory", str(workdir), "--configfile", str(TINY_CONFIG)]
    result = subprocess.run(cmd, capture_output=True, text=True, cwd=workdir)
    if result.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}")
    return result.stdout + result.stderr


def planned(text: str) -> set[str]:
    return planned_rules(text, {"tokens", "features"})


def edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, f"{old!r} not in {path}"
    path.write_text(text.replace(old, new, 1))


@pytest.fixture()
def workflow_copy(tmp_path):
    """A copy of the workflow (Snakefile, rules, library, config) that the test may
    edit, with the tiny config's dataset, tokens and features made."""
    repo = tmp_path / "repo"
    repo.mkdir()
    for name in ("Snakefile", "workflow", "config", "profiles"):
        src = REPO / name
        (shutil.copytree if src.is_dir() else shutil.copy2)(src, repo / name)
    for cache in repo.rglob("__pycache__"):
        shutil.rmtree(cache)
    work = tmp_path / "work"
    work.mkdir()
    snakefile = repo / "Snakefile"
    snakemake(work, snakefile, "tokens", "features")
    return repo, work, snakefile


def test_editing_a_module_reruns_exactly_the_stages_that_import_it(workflow_copy):
    repo, work, snakefile = workflow_copy
    lib = repo / "workflow" / "scripts" / "udm"

    def plan():
        return planned(snakemake(work, snakefile, "-n", "tokens", "features"))

    assert plan() == set()
    # a comment and a reformatted line: not a change
    edit(lib / "text" / "tokenize.py", '"""', '# a reworded comment\n"""')
    assert plan() == set()
    # the tokenizer's code: the tokens stage only (the dataset and features stages do not import it)
    edit(
        lib / "text" / "tokenize.py",
        "from __future__ import annotations\n",
        "from __future__ import annotations\n\n_EDITED = 1\n",
    )
    assert plan() == {"tokenize_descriptions"}
    snakemake(work, snakefile, "tokens", "features")
    # the kernel extractor: the features stage only (its shards and their merge)
    edit(
        lib / "features" / "kernel.py",
        "from __future__ import annotations\n",
        "from __future__ import annotations\n\n_EDITED = 1\n",
    )
    assert plan() == {"extract_features", "merge_features"}
