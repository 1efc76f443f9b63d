"""Feature tables: building them, naming their columns, and joining feature sets.

A feature table has one row per image: ``image_id``, ``instance_id``, then float32
columns ``<group>__<i>`` (i counts from 0 within each group), rows sorted by
image_id.  Its group sizes ``{group: n}`` travel with it (in the Parquet metadata
under ``groups``).  A feature *set* such as ``kernel+cnn`` is the column-wise join
of several base tables on image_id.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

from udm.core.errors import InputError
from udm.core.vocab import BASE_FEATURE_SETS

SEPARATOR = "__"


def column_name(group: str, i: int) -> str:
    return f"{group}{SEPARATOR}{i}"


def group_columns(columns: Iterable[str], group: str) -> list[str]:
    """The columns of one group, in their index order (``shape__2`` before
    ``shape__10``)."""
    prefix = group + SEPARATOR
    cols = [c for c in columns if c.startswith(prefix) and c[len(prefix) :].isdigit()]
    return sorted(cols, key=lambda c: int(c[len(prefix) :]))


def feature_frame(
    image_ids: Sequence[str] | pd.Series,
    instance_ids: Sequence[str] | pd.Series,
    matrices: Mapping[str, np.ndarray],
) -> pd.DataFrame:
    """A feature table from per-group matrices (rows aligned with the ids).
    Non-finite values are a bug upstream and raise."""
    ids = pd.DataFrame(
        {"image_id": np.asarray(image_ids, dtype=object), "instance_id": np.asarray(instance_ids, dtype=object)}
    )
    ids = ids.astype("str")
    parts = [ids]
    for group, mat in matrices.items():
        mat = np.asarray(mat, dtype=np.float32)
        if mat.shape[0] != len(ids):
            raise ValueError(f"group {group!r}: {mat.shape[0]} rows for {len(ids)} images")
        bad = ~np.isfinite(mat)
        if bad.any():
            r, c = np.argwhere(bad)[0]
            raise ValueError(f"group {group!r}: non-finite value for image {ids['image_id'].iloc[r]!r}, column {c}")
        parts.append(pd.DataFrame(mat, columns=[column_name(group, i) for i in range(mat.shape[1])]))
    out = pd.concat(parts, axis=1)
    return out.sort_values("image_id", kind="mergesort").reset_index(drop=True)


def check_not_constant(table: pd.DataFrame, source: str) -> None:
    """An error when every feature column of a table holds one value over all its
    images (blank images, a broken extractor): every image would get the same
    features and every classifier the same answer, silently."""
    X = table[[c for c in table.columns if c not in ("image_id", "instance_id")]].to_numpy()
    if len(X) > 1 and X.shape[1] and (X == X[0]).all():
        raise InputError(
            source,
            f"every one of the {X.shape[1]} feature columns has a single value over all {len(X)} images: "
            "the features carry no visual information (are the images all alike, e.g. blank?)",
        )


def parse_feature_set(name: str) -> list[str]:
    """``"kernel+cnn"`` -> ``["kernel", "cnn"]``; each base name must be one of
    BASE_FEATURE_SETS and appear once."""
    parts = [p.strip() for p in str(name).split("+")]
    bad = [p for p in parts if p not in BASE_FEATURE_SETS]
    if not parts or bad:
        raise InputError(
            None, f"feature set {name!r}: unknown part(s) {bad}; use base sets {list(BASE_FEATURE_SETS)} joined by '+'"
        )
    if len(set(parts)) != len(parts):
        raise InputError(None, f"feature set {name!r} names a base set twice")
    return parts


def _ids_preview(ids: Iterable[str], k: int = 5) -> str:
    ids = sorted(ids)
    more = f", ... ({len(ids)} in all)" if len(ids) > k else ""
    return ", ".join(ids[:k]) + more


def combine_feature_tables(
    tables: Sequence[tuple[pd.DataFrame, Mapping[str, int]]],
    names: Sequence[str] | None = None,
) -> tuple[pd.DataFrame, dict[str, int]]:
    """Join feature tables column-wise on image_id.

    Every table must cover exactly the same images (else InputError listing some
    ids and the count) and the same instance of each image; group names must be
    unique across tables.  `names` (e.g. file paths) only label error messages.
    """
    if not tables:
        raise ValueError("combine_feature_tables needs at least one table")
    names = list(names) if names is not None else [f"table {i}" for i in range(len(tables))]
    groups: dict[str, int] = {}
    base, _ = tables[0]
    base = base.sort_values("image_id", kind="mergesort").reset_index(drop=True)
    if base["image_id"].duplicated().any():
        dup = base.loc[base["image_id"].duplicated(), "image_id"]
        raise InputError(names[0], f"duplicate image_id(s): {_ids_preview(set(dup))}")
    ref_ids = set(base["image_id"])
    merged = [base[["image_id", "instance_id"]]]
    for (df, sizes), name in zip(tables, names):
        for g, n in sizes.items():
            if g in groups:
                raise InputError(name, f"feature group {g!r} appears in more than one table")
            if len(group_columns(df.columns, g)) != n:
                raise InputError(
                    name, f"group {g!r} should have {n} columns, found {len(group_columns(df.columns, g))}"
                )
            groups[g] = int(n)
        ids = set(df["image_id"])
        if ids != ref_ids or len(df) != len(base):
            only_here, missing = ids - ref_ids, ref_ids - ids
            raise InputError(
                name,
                f"image sets differ from {names[0]}: {len(missing)} image(s) missing "
                f"[{_ids_preview(missing)}], {len(only_here)} extra [{_ids_preview(only_here)}]"
                + ("" if missing or only_here else f"; duplicate image_id rows ({len(df)} rows for {len(ids)} ids)"),
            )
        df = df.sort_values("image_id", kind="mergesort").reset_index(drop=True)
        wrong = df["instance_id"].astype(str).to_numpy() != base["instance_id"].astype(str).to_numpy()
        if wrong.any():
            raise InputError(
                name, f"instance_id differs from {names[0]} for image(s) {_ids_preview(df.loc[wrong, 'image_id'])}"
            )
        cols = [c for g in sizes for c in group_columns(df.columns, g)]
        merged.append(df[cols].astype(np.float32))
    return pd.concat(merged, axis=1), groups
