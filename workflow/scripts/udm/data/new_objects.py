"""New objects to apply the final models to (config `predict`): a folder of
RGB-D images in any layout the dataset stage reads, or a feature table.

Images are found and checked with the dataset stage's own code
(`udm.data.ingest.images`: a missing depth file, an unreadable PNG, an 8-bit
or wrongly sized depth map are errors naming the file). A feature table must
have exactly the training features' columns, in their order: the first
missing, extra or misplaced column is named.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import pandas as pd

from udm.core.errors import InputError
from udm.data.ingest.feature_table import read_feature_table
from udm.data.ingest.ids import compile_id_regex
from udm.data.ingest.images import assign_views, discover_images, verify_depth_headers, verify_readable
from udm.data.table_header import table_header  # noqa: F401 (re-exported)

# without {instance} in the pattern or an instance_regex, every image is its own object
WHOLE_ID = r"^(?P<instance>.+)$"


def instance_regex(spec: Mapping) -> re.Pattern:
    return compile_id_regex(spec.get("instance_regex") or WHOLE_ID, "instance", "predict.instance_regex")


def read_new_images(spec: Mapping, base_dir: str | Path = ".") -> pd.DataFrame:
    """The ``images`` table of `spec["images"]` (root, rgb_pattern,
    depth_pattern, verify), with ``image_class`` where the pattern has
    ``{class}``; every file checked as the dataset stage checks it."""
    images = find_new_images(spec, base_dir)
    check_new_images(images, spec)
    return assign_views(images)


def find_new_images(spec: Mapping, base_dir: str | Path = ".") -> pd.DataFrame:
    """The new image files and their depth files, found but not decoded."""
    img = spec["images"]
    return discover_images(
        Path(base_dir) / img["root"], img["rgb_pattern"], img.get("depth_pattern"), instance_regex(spec)
    )


def check_new_images(images: pd.DataFrame, spec: Mapping) -> None:
    """Every file of `images` checked as the dataset stage checks it (`verify`)."""
    img = spec["images"]
    if img.get("verify", "decode") == "decode":
        verify_readable(images, bool(img.get("allow_blank_depth", False)))
    else:
        verify_depth_headers(images)


def require_depth(images: pd.DataFrame, trained_with_depth: bool, feature_set: str) -> None:
    """Kernel features read depth: models trained on RGB-D views need new
    views with depth too (else every depth-based feature would be 0)."""
    if "kernel" not in feature_set.split("+") or not trained_with_depth:
        return
    if images["depth_path"].isna().any():
        first = images.loc[images["depth_path"].isna(), "rgb_path"].iloc[0]
        raise InputError(
            first,
            f"no depth image: feature set '{feature_set}' was trained on RGB-D views, so every new image needs "
            "its depth file (set predict.images.depth_pattern)",
        )


def check_columns(
    columns: Sequence[str], expected: Sequence[str], path: str | Path, reference: str, ordered: bool = True
) -> None:
    """`columns` must be `expected`; else an error naming the first missing
    column, else the first extra one, else the first out of place. The order
    matters for `ordered` (a table read by its groups' regexes: a column's
    place gives its feature number), else only within a group (``<group>__<i>``
    names: the i must come in order)."""
    have, want = list(columns), list(expected)
    missing = [c for c in want if c not in set(have)]
    if missing:
        raise InputError(
            path, f"column {missing[0]!r} of {reference} is missing ({len(missing)} missing in all)", "columns"
        )
    extra = [c for c in have if c not in set(want)]
    if extra:
        raise InputError(path, f"column {extra[0]!r} is not a column of {reference} ({len(extra)} extra)", "columns")
    if ordered:
        runs = {"": (have, want)}
    else:  # each group's columns, in table order
        group = {c: c.split("__")[0] for c in want}
        runs = {g: ([c for c in have if group[c] == g], [c for c in want if group[c] == g]) for g in group.values()}
    for g, (h, w) in runs.items():
        for i, (a, b) in enumerate(zip(h, w)):
            if a != b:
                where = f"column {i + 1}" if ordered else f"column {i + 1} of group '{g}'"
                raise InputError(
                    path, f"column {a!r} is {where}, where {reference} has {b!r}: keep its column order", "columns"
                )


def read_new_feature_table(
    spec: Mapping,
    groups: Mapping[str, str],
    expected_columns: Sequence[str],
    reference: str,
    base_dir: str | Path = ".",
    ordered: bool = True,
) -> tuple[pd.DataFrame, dict[str, int]]:
    """The new feature table of `spec["features"]` (path, id_column, format),
    checked against the training table's columns `expected_columns` (without
    its id column; `ordered`: see `check_columns`) and read like the dataset
    stage reads one: feature columns grouped by the regexes `groups` and
    renamed ``<group>__<i>``."""
    table = spec["features"]
    path = Path(base_dir) / table["path"]
    header = table_header(path, table.get("format"))
    if table["id_column"] not in header:
        raise InputError(path, f"id column {table['id_column']!r} named in predict.features is not in the table", 1)
    check_columns([c for c in header if c != table["id_column"]], expected_columns, path, reference, ordered)
    return read_feature_table(path, table["id_column"], groups, instance_regex(spec), table.get("format"))
