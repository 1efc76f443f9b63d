"""The library's import graph and a digest of the code each rule runs, so that
editing a module reruns exactly the jobs whose stage imports it (and, through
their outputs, what follows them).

Snakemake's code trigger sees a rule's script, a 6-line file that calls
`udm.stages.<rule>`; the method lives in the modules that stage imports. A
rule's jobs therefore carry `code_digest(<script>)` as a param: a digest of
every `udm` module the script imports, directly or through other modules, at
any depth of the file (lazy imports inside functions count too, so a stage
that imports the kernel or the CNN extractor by feature set depends on both).

What counts as a change: the module's syntax tree (`ast.dump`), not its bytes.
A comment-only or formatting-only edit (ruff format, a reworded comment)
reruns nothing; a changed docstring, constant or statement reruns the jobs.
Imports are found with `ast` only, nothing is imported, and each file's parse
is cached by its size, timestamps and inode (`CACHE`), so a DAG parse costs a
few milliseconds of `stat` calls once the cache is warm.
"""

from __future__ import annotations

import ast
import hashlib
import json
import os
from pathlib import Path

from udm.core.json_cache import save_json

# per-file parse results, user-wide (keyed by absolute path) as the numba cache:
# every working directory of the same checkout shares them
CACHE = Path(os.environ.get("XDG_CACHE_HOME") or "~/.cache").expanduser() / "udm" / "code_digests.json"
_CACHE_VERSION = 1
PACKAGE = "udm"


def imported_names(tree: ast.AST, package: str = "") -> set[str]:
    """The absolute names a module's syntax tree imports, at any depth (lazy
    imports in functions too): `import a.b` gives ``a.b``, `from a import b`
    ``a.b`` (a module or a name in ``a``: the caller resolves it), `from a
    import *` ``a``. Relative imports are made absolute against `package` (the
    module's package); one that reaches above the top-level package is left out,
    as Python refuses it."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".") if package else []
                if node.level - 1 >= len(parts):
                    continue
                base = ".".join([*parts[: len(parts) - (node.level - 1)], *([base] if base else [])])
            if base:
                names.update(base if a.name == "*" else f"{base}.{a.name}" for a in node.names)
    return names


def parse_module(source: str) -> tuple[list[str], str]:
    """(the `udm` names a module's source imports, as written; digest of its
    syntax tree). `from udm.a import b` gives ``udm.a.b`` (a module or a name
    in ``udm.a``: `Library.resolve` decides)."""
    tree = ast.parse(source)
    names = {n for n in imported_names(tree) if n == PACKAGE or n.startswith(PACKAGE + ".")}
    digest = hashlib.blake2b(ast.dump(tree).encode(), digest_size=16).hexdigest()
    return sorted(names), digest


class Library:
    """The `udm` package under `scripts_dir` (workflow/scripts): module files,
    their imports and digests."""

    def __init__(self, scripts_dir: str | os.PathLike, cache_path: str | os.PathLike | None = CACHE):
        self.root = Path(scripts_dir)
        self.cache_path = Path(cache_path) if cache_path else None
        self._parsed: dict[str, tuple[list[str], str]] = {}
        self._resolved: dict[str, list[Path]] = {}
        self._closures: dict[Path, list[Path]] = {}
        self._entries: dict[str, list] = {}
        self._changed = False
        if self.cache_path is not None:
            try:
                raw = json.loads(self.cache_path.read_text())
                if raw.get("version") == _CACHE_VERSION:
                    self._entries = raw["files"]
            except (OSError, ValueError, KeyError, TypeError, AttributeError):
                pass

    def module_file(self, name: str) -> Path | None:
        """The file of module `name` (``udm.a.b`` -> udm/a/b.py or udm/a/b/__init__.py)."""
        base = self.root.joinpath(*name.split("."))
        for path in (base.with_suffix(".py"), base / "__init__.py"):
            if path.is_file():
                return path
        return None

    def resolve(self, name: str) -> list[Path]:
        """The files an import of `name` runs: the module (or, for a name inside
        a module, that module) and the packages above it."""
        if name in self._resolved:
            return self._resolved[name]
        parts = name.split(".")
        files = []
        for i in range(1, len(parts) + 1):
            path = self.module_file(".".join(parts[:i]))
            if path is not None:
                files.append(path)
        self._resolved[name] = files
        return files

    def parse(self, path: Path) -> tuple[list[str], str]:
        key = str(Path(path).resolve())
        if key in self._parsed:
            return self._parsed[key]
        st = path.stat()
        stamp = [st.st_size, st.st_mtime_ns, st.st_ctime_ns, st.st_ino]
        entry = self._entries.get(key)
        if entry is not None and entry[:4] == stamp:
            result = (entry[4], entry[5])
        else:
            result = parse_module(path.read_text(encoding="utf-8"))
            self._entries[key] = [*stamp, *result]
            self._changed = True
        self._parsed[key] = result
        return result

    def closure(self, path: str | os.PathLike) -> list[Path]:
        """Every library file `path` (a rule script or a module) imports, at any
        depth, sorted; `path` itself is left out."""
        start = Path(path)
        if start in self._closures:
            return self._closures[start]
        seen: set[Path] = set()
        todo = [start]
        while todo:
            current = todo.pop()
            for name in self.parse(current)[0]:
                for dep in self.resolve(name):
                    if dep not in seen and dep != start:
                        seen.add(dep)
                        todo.append(dep)
        self._closures[start] = sorted(seen)
        return self._closures[start]

    def digest(self, path: str | os.PathLike) -> str:
        """One digest of the syntax trees of every library module `path` imports."""
        h = hashlib.blake2b(digest_size=16)
        for dep in self.closure(path):
            h.update(f"{dep.relative_to(self.root).as_posix()}\0{self.parse(dep)[1]}\n".encode())
        self.save()
        return h.hexdigest()

    def graph(self) -> dict[str, set[str]]:
        """Module name -> the library modules it imports (the layout test's graph)."""
        pkg = self.root / PACKAGE
        out = {}
        for path in sorted(pkg.rglob("*.py")):
            parts = list(path.relative_to(self.root).with_suffix("").parts)
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            deps = set()
            for imported in self.parse(path)[0]:
                resolved = self.resolve(imported)
                if resolved:
                    dep = list(resolved[-1].relative_to(self.root).with_suffix("").parts)
                    deps.add(".".join(dep[:-1] if dep[-1] == "__init__" else dep))
            out[name] = deps - {name}
        return out

    def save(self) -> None:
        """Write the parse cache back (atomically; a read-only directory just skips it)."""
        if not self._changed or self.cache_path is None:
            return
        if save_json(self.cache_path, {"version": _CACHE_VERSION, "files": self._entries}, ".udm_code."):
            self._changed = False
