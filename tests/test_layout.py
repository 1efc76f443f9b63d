"""The library's layout rules: imports go down the layers and never in a circle,
and parsing the workflow imports none of the heavy packages."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
LIB = REPO / "workflow" / "scripts" / "udm"
HEAVY = {"numpy", "pandas", "pyarrow", "scipy", "torch", "cv2", "sklearn", "gensim", "matplotlib", "numba"}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(LIB.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    """udm module -> the udm modules it imports (at any depth in the file)."""
    modules = {module_name(p): p for p in LIB.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        deps = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("udm"):
                for alias in node.names:
                    full = f"{node.module}.{alias.name}"
                    deps.add(full if full in modules else node.module)
            elif isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name.startswith("udm"))
        graph[name] = {d for d in deps if d in modules and d != name}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1 = on the stack, 2 = done
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for dep in sorted(graph[node]):
            if state.get(dep) == 1:
                return stack[stack.index(dep) :] + [dep]
            if dep not in state and (cycle := visit(dep)):
                return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_no_import_cycle():
    graph = import_graph()
    assert len(graph) > 40  # the walk found the library
    assert find_cycle(graph) is None, " -> ".join(find_cycle(graph))


def test_cycle_finder_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]


def test_imports_go_down_the_layers():
    """core imports nothing above it; domain packages never import the stages."""
    for name, deps in import_graph().items():
        package = name.split(".")[1] if "." in name else ""
        if package == "core":
            assert all(d.startswith("udm.core") for d in deps), (name, deps)
        if package != "stages":
            assert not any(d.startswith("udm.stages") for d in deps), (name, deps)


def test_the_solvers_are_a_leaf_package():
    """udm.models.solvers (the logistic API, the skeleton and its two Newton
    paths) imports nothing of udm outside itself, and what is outside reaches
    it through the API module or the compile stage's solver, not the paths."""
    graph = import_graph()
    solvers = {name for name in graph if name.startswith("udm.models.solvers")}
    assert {"udm.models.solvers.logistic", "udm.models.solvers.skeleton"} <= solvers
    for name in solvers:
        assert all(d.startswith("udm.models.solvers") for d in graph[name]), (name, graph[name])
    entry_points = {"udm.models.solvers.logistic", "udm.models.solvers.newton"}
    for name, deps in graph.items():
        if name not in solvers:
            assert deps & solvers <= entry_points, (name, deps & solvers)


# models/'s packages, lowest first; its root modules (solvers, standardize,
# calibration) are shared and stand below all of them
MODELS_LAYERS = ["embedding", "methods", "training", "deploy"]


def test_evaluation_never_imports_report():
    """The score arithmetic lives in evaluation; report renders it."""
    for name, deps in import_graph().items():
        if name.startswith("udm.evaluation"):
            assert not any(d.startswith("udm.report") for d in deps), (name, deps)


def test_models_packages_import_down():
    """embedding <- methods <- training <- deploy: a package imports none above
    it, and the shared root modules import no package."""
    for name, deps in import_graph().items():
        parts = name.split(".")
        if parts[:2] != ["udm", "models"] or len(parts) < 3:
            continue
        here = MODELS_LAYERS.index(parts[2]) if parts[2] in MODELS_LAYERS else -1
        for dep in deps:
            d = dep.split(".")
            if d[:2] == ["udm", "models"] and len(d) > 2 and d[2] in MODELS_LAYERS:
                if d[2] == parts[2]:
                    continue
                assert MODELS_LAYERS.index(d[2]) < here, (name, dep)


def test_no_module_imports_another_modules_private_names():
    """`from udm.x import _name` would tie a module to another's insides."""
    found = []
    for path in LIB.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("udm"):
                found += [(str(path.relative_to(LIB)), a.name) for a in node.names if a.name.startswith("_")]
    assert found == []


def test_the_layer_checks_see_the_models_packages():
    graph = import_graph()
    for package in MODELS_LAYERS:
        assert any(n.startswith(f"udm.models.{package}.") for n in graph), package
    assert "udm.models.training.driver" in graph["udm.models.deploy.final"]


def test_parsing_the_workflow_imports_nothing_heavy():
    """What common.smk imports at parse time (the plan and the name lists) pulls
    in no numerical or image package."""
    code = f"""
import sys, yaml
sys.path.insert(0, {str(LIB.parent)!r})
from udm.core.config import validated
config = validated(yaml.safe_load(open({str(REPO / "config" / "config.yaml")!r})))
before = set(sys.modules)
from udm.core.plan import Plan
from udm.data.synthetic.params import check_synthetic_datasets
check_synthetic_datasets(config['datasets'])
from udm.core.vocab import FIGURES, TABLE_KINDS, feature_set_bases
Plan(config)
print(sorted({{m.split(".")[0] for m in set(sys.modules) - before}} & set({sorted(HEAVY)!r})))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr
