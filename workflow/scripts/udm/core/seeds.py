"""Stable seeds derived from names, so every random choice is reproducible and
independent of the order in which jobs run (Python's `hash` is salted per process)."""

from __future__ import annotations

import hashlib

import numpy as np


def derive_seed(*parts: object) -> int:
    """A 63-bit seed from any sequence of printable parts, e.g.
    ``derive_seed(config_seed, "synthetic", "en", "red", fold, trial)``."""
    key = "\x1f".join(str(p) for p in parts).encode("utf-8")
    return int.from_bytes(hashlib.sha256(key).digest()[:8], "little") >> 1


def rng(*parts: object) -> np.random.Generator:
    return np.random.default_rng(derive_seed(*parts))
