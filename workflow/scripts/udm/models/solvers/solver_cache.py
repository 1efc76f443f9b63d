"""Where numba caches the compiled classifier solver: a user-wide directory
keyed by the source's content, so a fresh clone (or a second working copy) on
the same machine loads the build instead of compiling it again.

numba's own default caches in `__pycache__` beside the source, which a fresh
clone does not have, and its user-wide locators key the cache by the source's
absolute directory, which differs between clones. Here the directory is
`<cache root>/<stem>-<sha256 of the source and the files it depends on>[:16]-<target CPU>` (the target is
`NUMBA_CPU_NAME`, which `numerics.portable` sets, else "host"); numba itself still checks, on
every load, the source's content hash, its own version and the CPU, and
recompiles when any of them differs. numba does not check the files a source
depends on (functions of another file that its compiled functions call and hold
in their build: `skeleton`), so those are named to `cache_user_wide` and enter
the key and the check. Cache root: `$UDM_CACHE_DIR`, else
`$XDG_CACHE_HOME/udm`, else `~/.cache/udm`; `NUMBA_CACHE_DIR`, when set,
takes precedence (numba's own rule). Where the cache root is not writable,
numba's in-tree cache is used as before (there, and under `NUMBA_CACHE_DIR`,
an edit of a dependency alone is not seen: clear that cache).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from numba.core.caching import CacheImpl, _CacheLocator, _SourceFileBackedLocatorMixin

# source files whose compiled functions are cached user-wide (resolved paths),
# each with the files its build depends on
_REGISTERED: dict[Path, tuple[Path, ...]] = {}


def cache_root() -> Path:
    if os.environ.get("UDM_CACHE_DIR"):
        return Path(os.environ["UDM_CACHE_DIR"])
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "udm"


def dependencies(source: str | os.PathLike) -> tuple[Path, ...]:
    return _REGISTERED.get(Path(source).resolve(), ())


def cache_dir(source: str | os.PathLike) -> Path:
    """The directory the compiled functions of `source` are cached in: keyed by
    its content and that of its dependencies (a source without any keeps the
    digest of its content alone)."""
    content = hashlib.sha256(Path(source).read_bytes())
    for dependency in dependencies(source):
        content.update(Path(dependency).read_bytes())
    return cache_root() / "numba" / f"{Path(source).stem}-{content.hexdigest()[:16]}-{target_cpu()}"


def target_cpu() -> str:
    """The CPU numba compiles for: a pinned one (numerics.portable) gets a
    cache of its own, so switching the setting does not overwrite the host's build."""
    return os.environ.get("NUMBA_CPU_NAME") or "host"


class ContentKeyedCacheLocator(_SourceFileBackedLocatorMixin, _CacheLocator):
    """numba cache locator for the registered sources (see the module docstring)."""

    def __init__(self, py_func, py_file):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = str(cache_dir(py_file))

    def get_cache_path(self) -> str:
        return self._cache_path

    def get_source_stamp(self):
        """numba's stamp of the source, with its dependencies' contents (numba
        checks it on every load)."""
        stamp = super().get_source_stamp()
        depends = dependencies(self._py_file)
        if not depends:
            return stamp
        return stamp, hashlib.sha256(b"".join(Path(d).read_bytes() for d in depends)).hexdigest()

    @classmethod
    def from_function(cls, py_func, py_file):
        if os.environ.get("NUMBA_CACHE_DIR") or not os.path.exists(py_file):
            return None
        if Path(py_file).resolve() not in _REGISTERED:
            return None
        locator = cls(py_func, py_file)
        try:
            locator.ensure_cache_path()
        except OSError:
            return None  # not writable: numba's next locator (in-tree)
        return locator


def cache_user_wide(source: str | os.PathLike, depends_on: tuple[str | os.PathLike, ...] = ()) -> None:
    """Cache the `cache=True` functions defined in `source` user-wide; call it
    at the top of that module, before its functions are decorated.
    `depends_on`: the other files whose functions its compiled ones call."""
    _REGISTERED[Path(source).resolve()] = tuple(Path(d).resolve() for d in depends_on)
    if ContentKeyedCacheLocator not in CacheImpl._locator_classes:
        CacheImpl._locator_classes.insert(0, ContentKeyedCacheLocator)
