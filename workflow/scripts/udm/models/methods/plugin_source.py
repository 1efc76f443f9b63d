"""The source digest of a plug-in method: its own file and the user's modules
it imports, so that editing a helper module reruns the plug-in's jobs too.

Which modules count: every module the plug-in's code imports (read with `ast`,
at any depth of the file, so imports inside functions count), followed through
the modules found, that is the user's own code - a module of the plug-in's own
top-level package, or any module outside the standard library and
site-packages. Never `udm`: the library's modules are covered by the rules'
code digests (udm.core.code_digest). Nothing is imported to find them: a name
is resolved with `importlib.machinery.PathFinder` on sys.path (a module the
plug-in already loaded is taken from sys.modules), so a lazy `import torch`
costs no torch import at parse time. A module imported by a computed name
(`importlib.import_module(name)`) is not seen.

Computed once per DAG parse and once per job that resolves the method: a few
small files read and parsed (docs/methods.md gives the measured cost).
"""

from __future__ import annotations

import ast
import hashlib
import importlib.machinery
import site
import sys
import sysconfig
from functools import cache
from pathlib import Path
from types import ModuleType

from udm.core.code_digest import imported_names

LIBRARY = "udm"


def source_digest(module: ModuleType) -> str:
    """sha256 of the plug-in's file, or, when it imports modules of the user's
    own, of every such file's sha256 with its module name, in name order (the
    same wherever the working directory lies)."""
    path = getattr(module, "__file__", None)
    if not path:
        return "no-file"
    files = local_sources(module.__name__, Path(path))
    if len(files) == 1:  # the plug-in alone: the digest of its file, as it always was
        return file_sha256(files[module.__name__])
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(f"{name}\0{file_sha256(files[name])}\n".encode())
    return h.hexdigest()


def local_sources(name: str, path: Path) -> dict[str, Path]:
    """Module name -> file of the plug-in `name` (its file `path`), of the
    packages above it (their `__init__.py` runs on import too) and of every
    module of the user's that it imports, directly or through such modules."""
    top = name.partition(".")[0]
    found = {**dict(_module_files(name)), name: path}
    todo = list(found.items())
    while todo:
        current, file = todo.pop()
        if file.suffix != ".py":  # a compiled module: its bytes count, its imports are not read
            continue
        package = current if file.name == "__init__.py" else current.rpartition(".")[0]
        for imported in imported_names(ast.parse(file.read_bytes()), package):
            for dep, dep_file in _module_files(imported):
                if dep not in found and _is_users(dep, dep_file, top):
                    found[dep] = dep_file
                    todo.append((dep, dep_file))
    return found


def _module_files(name: str) -> list[tuple[str, Path]]:
    """(module, file) of `name` and of the packages above it, as far as they
    resolve (`a.b.c` where c is a function in a.b gives a and a.b)."""
    out = []
    search = None  # sys.path for a top-level name, then the package's own folders
    parts = name.split(".")
    for i in range(1, len(parts) + 1):
        spec = _spec(".".join(parts[:i]), tuple(search) if search is not None else None)
        if spec is None:
            break
        if spec.origin and spec.has_location:
            out.append((spec.name, Path(spec.origin)))
        if spec.submodule_search_locations is None:
            break
        search = list(spec.submodule_search_locations)
    return out


def _spec(name: str, search: tuple[str, ...] | None):
    loaded = sys.modules.get(name)
    if loaded is not None and getattr(loaded, "__spec__", None) is not None:
        return loaded.__spec__
    try:
        return importlib.machinery.PathFinder.find_spec(name, list(search) if search is not None else None)
    except (ImportError, ValueError):
        return None


def _is_users(name: str, path: Path, top: str) -> bool:
    """A module of the user's: not udm, and of the plug-in's own package or
    outside the standard library and the installed packages."""
    if name.partition(".")[0] == LIBRARY:
        return False
    if name.partition(".")[0] == top:
        return True
    resolved = path.resolve()
    if {"site-packages", "dist-packages"} & set(resolved.parts):  # an installed package anywhere
        return False
    return not any(resolved.is_relative_to(root) for root in _system_roots())


@cache
def _system_roots() -> tuple[Path, ...]:
    """The standard library's and the installed packages' folders."""
    paths = sysconfig.get_paths()
    roots = {paths[k] for k in ("stdlib", "platstdlib", "purelib", "platlib") if k in paths}
    roots.update(site.getsitepackages() if hasattr(site, "getsitepackages") else [])
    roots.add(site.getusersitepackages())
    return tuple(Path(r).resolve() for r in sorted(roots) if r)


def file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()
