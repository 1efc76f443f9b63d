"""A dataset's predictions as integer codes, computed on the Arrow table that
Parquet gives: the evaluation joins millions of rows on these, and converting
those rows' strings to Python objects would cost more than the evaluation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import pyarrow as pa

from udm.core.artifacts import frame_of, run_starts
from udm.core.errors import InputError


@dataclass(frozen=True)
class CodedPredictions:
    gid: np.ndarray  # each row's classifier: a dense code over the group keys
    first_row: np.ndarray  # each classifier's first row
    groups: pd.DataFrame  # each classifier's group keys, in code order
    img: np.ndarray  # each row's image: its position in image_ids
    image_ids: np.ndarray  # the distinct image ids, sorted
    probability: np.ndarray


def code_predictions(predictions: pd.DataFrame | pa.Table, group_keys: list[str]) -> CodedPredictions:
    """Codes of a predictions frame or table (its columns already checked)."""
    table = (
        predictions if isinstance(predictions, pa.Table) else pa.Table.from_pandas(predictions, preserve_index=False)
    )
    gid, first_row, groups, starts = group_codes(table, group_keys)
    img, image_ids = image_codes(table.column("image_id"))
    _check_unique_images(gid, img, image_ids, starts)
    probability = table.column("probability").to_numpy()
    return CodedPredictions(gid, first_row, groups, img, image_ids, probability)


def group_codes(table: pa.Table, columns: list[str]) -> tuple[np.ndarray, np.ndarray, pd.DataFrame, np.ndarray | None]:
    """A dense int64 code per distinct combination of `columns` (NA is a value),
    each code's first row and its keys (one row per code, in code order), and
    the run starts if every group is one run (else None).

    Predictions come sorted by their keys, so each classifier's rows are one run:
    then only the first row of each run is coded (a few thousand rows instead of
    millions), with the same codes, as codes only depend on the order in which
    combinations first appear."""
    starts = run_starts(table, columns)
    run_first = np.flatnonzero(starts)
    firsts = frame_of(_take_sorted(table.select(columns), run_first))
    if not firsts.duplicated().any():  # no group in two runs
        run_code = all_group_codes(firsts, columns)
        order = np.argsort(run_code)  # each code's run: the codes are a permutation of the runs
        groups = firsts.iloc[order].reset_index(drop=True)
        return run_code[np.cumsum(starts) - 1], run_first[order].astype(np.int64), groups, starts
    frame = frame_of(table.select(columns))
    code = all_group_codes(frame, columns)
    first_row = np.unique(code, return_index=True)[1]
    return code, first_row, frame.iloc[first_row].reset_index(drop=True), None


def _take_sorted(table: pa.Table, positions: np.ndarray) -> pa.Table:
    """`table.take(positions)` for ascending positions, one record batch at a
    time: `take` on a many-chunk table first joins each column's chunks into one
    (for a string column, a copy of all its strings)."""
    batches, start = [], 0
    for batch in table.to_batches():
        lo, hi = np.searchsorted(positions, [start, start + batch.num_rows])
        if hi > lo:
            batches.append(batch.take(pa.array(positions[lo:hi] - start)))
        start += batch.num_rows
    return pa.Table.from_batches(batches, schema=table.schema)


def all_group_codes(df: pd.DataFrame, columns: list[str]) -> np.ndarray:
    """`group_codes` by coding every row."""
    code = np.zeros(len(df), dtype=np.int64)
    for column in columns:
        codes, uniques = pd.factorize(df[column], use_na_sentinel=False)
        code = code * (len(uniques) + 1) + codes
        if code.size and code.max() > 2**40:  # keep the mixed radix far from overflow
            code = dense_rank(code)
    return dense_rank(code)


def dense_rank(values: np.ndarray) -> np.ndarray:
    """Each value's position among the sorted distinct values: what
    `np.unique(values, return_inverse=True)[1]` gives, by hashing the values
    and sorting only the distinct ones (millions of rows, a few thousand groups)."""
    return pd.factorize(values, sort=True)[0].astype(np.int64)


def image_codes(column: pa.ChunkedArray) -> tuple[np.ndarray, np.ndarray]:
    """Each row's position in the sorted distinct image ids, and those ids.

    Chunk by chunk through dictionaries (as read with `read_dictionary`, or
    encoded here): only a chunk's distinct ids become Python strings."""
    if column.null_count:
        row = int(np.flatnonzero(column.is_null().to_numpy(zero_copy_only=False))[0])
        raise InputError("predictions", "image_id is missing", where=f"row {row}")
    chunks = [c if pa.types.is_dictionary(c.type) else c.dictionary_encode() for c in column.chunks]
    dictionaries = [c.dictionary.to_numpy(zero_copy_only=False) for c in chunks]
    image_ids = np.unique(np.concatenate(dictionaries)) if chunks else np.array([], dtype=object)
    index = pd.Index(image_ids)
    parts = [index.get_indexer(d)[c.indices.to_numpy()] for c, d in zip(chunks, dictionaries)]
    img = np.concatenate(parts).astype(np.int64) if parts else np.zeros(0, dtype=np.int64)
    return img, image_ids


def _check_unique_images(gid: np.ndarray, img: np.ndarray, image_ids: np.ndarray, starts: np.ndarray | None) -> None:
    """One probability per classifier and image."""
    if starts is not None and len(img) > 1:
        # sorted predictions: within each run the ids increase, so none repeats
        within = ~starts[1:]
        if (img[1:][within] > img[:-1][within]).all():
            return
    pair = gid * (len(image_ids) + 1) + img
    ordered = np.sort(pair)
    if not (ordered[1:] == ordered[:-1]).any():  # a sort is faster than hashing millions of keys
        return
    i = int(np.flatnonzero(pd.Index(pair).duplicated())[0])
    raise InputError(
        "predictions",
        f"second probability for image {image_ids[img[i]]!r} from the same classifier",
        where=f"row {i}",
    )
