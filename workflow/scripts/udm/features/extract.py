"""One base feature set (`kernel` or `cnn`) of an images table: the one place
that maps a base name and its config options to its extractor, for the
dataset's images (rule extract_features) and new ones (predict)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import pandas as pd

IMAGE_BASES = ("kernel", "cnn")


def extract_base_features(
    images: pd.DataFrame,
    base: str,
    options: Mapping,
    *,
    threads: int = 1,
    base_dir: str | Path | None = None,
) -> tuple[pd.DataFrame, dict[str, int]]:
    """(feature table, group sizes) of base `base` with its config options
    (`features.<base>`); relative image paths resolve against `base_dir`."""
    if base == "kernel":
        from udm.features.kernel import extract_kernel_features

        return extract_kernel_features(images, params=dict(options), threads=threads, base_dir=base_dir)
    if base == "cnn":
        from udm.features.cnn import extract_cnn_features

        return extract_cnn_features(images, batch_size=options["batch_size"], threads=threads, base_dir=base_dir)
    raise ValueError(f"no extractor for feature base {base!r} (known: {', '.join(IMAGE_BASES)})")
