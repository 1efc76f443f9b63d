"""The fold jobs' tables of one feature set joined into the tables one job of
every fold writes: the same rows in the same order, with the same column
types and laid out in the same Arrow chunks (the Parquet writer's pages can
follow a table's chunks), so the files come out identical."""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

from udm.core.artifacts import SCHEMAS, frame_of
from udm.models.training.layout import PREDICTION_KEYS, runs_of


def merge_fold_predictions(tables: Sequence[pa.Table]) -> pa.Table:
    """The ``predictions`` of the fold jobs (each in the artifact's order, in
    fold order) as `concat_predictions` gives them for every fold at once: a
    chunk per (language, features, negatives, fraction), in key order, each
    holding its folds one after another (fold is the next key)."""
    setting = PREDICTION_KEYS[: PREDICTION_KEYS.index("fraction") + 1]
    runs: dict[tuple, list[pa.Table]] = {}
    for table in tables:
        for key, part in runs_of(table, setting):
            runs.setdefault(key, []).append(part)
    if not runs:
        return pa.concat_tables(tables)
    return pa.concat_tables([pa.concat_tables(runs[key]).combine_chunks() for key in sorted(runs)])


def merge_by_fraction(tables: Sequence[pa.Table], artifact: str, fractions: Sequence[float]) -> pd.DataFrame:
    """A fold-split artifact that the job builds as a frame, the concatenation
    of its training fractions' frames (`fractions` in the job's order), each
    sorted by the artifact's keys: that frame, rebuilt from the fold jobs'
    tables (``classifier_summary``, ``classifiers``, ``standardization``).
    `write_table` then sorts it or not, as it did the one job's; a sort goes
    through pandas, so the frame has the job's nullable integer columns."""
    table = pa.concat_tables(tables, promote_options="default")
    # nulls first, as pandas sorts them (na_position="first")
    keys = [(k, "ascending", "at_start") for k in SCHEMAS[artifact][1]]
    parts = [table.filter(pc.equal(table["fraction"], fraction)).sort_by(keys) for fraction in fractions]
    frame = frame_of(pa.concat_tables(parts))
    # the job's frame holds a text column as pandas' str dtype (written as
    # large_string) or as objects (written as string), depending on how it was
    # built; to_pandas gives str for both, so keep the fold files' own type
    for field in table.schema:
        if pa.types.is_string(field.type):
            frame[field.name] = frame[field.name].astype(object).where(frame[field.name].notna(), None)
    return frame
