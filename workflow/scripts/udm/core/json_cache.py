"""A JSON cache file written atomically, with the standard library only: the
caches read when the workflow is parsed (file digests, code digests) must not
import the numerical stack that `udm.core.artifacts.atomic_write` brings."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path


def save_json(path: Path, payload: object, prefix: str) -> bool:
    """Write `payload` to `path` through a temporary file in its folder (parallel
    parses may race; either wins). False where the folder is read-only: the cache
    is then rebuilt next time."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=prefix)
        with os.fdopen(fd, "w") as fh:
            json.dump(payload, fh)
        os.replace(tmp, path)
        return True
    except OSError:
        return False
