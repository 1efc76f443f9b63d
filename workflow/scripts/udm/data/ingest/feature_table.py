"""External feature tables (CSV or Parquet): one row per image, grouped columns.

The id column holds image ids; `instance_regex` maps each to its instance.  Every
other column must match exactly one group regex; columns are renamed
``<group>__<i>`` (i = 0.. within the group, in the table's column order) and the
groups are laid out in the config's order.  Values must be finite numbers (after
the cast to float32); the first bad cell is reported with its line / row and column.
Two columns with one name, a table with a header but no rows, and a table whose
every feature column is constant (no visual information) are errors too.
"""

from __future__ import annotations

import csv
import os
import re
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from udm.core.errors import InputError
from udm.data.ingest.ids import captured, check_item_id
from udm.data.ingest.textio import read_text

GROUP_NAME = re.compile(r"^[a-z][a-z0-9]*(_[a-z0-9]+)*$")
NAN_WORDS = {"", "nan", "-nan", "na", "n/a", "null", "none"}


def read_feature_table(
    path: str | os.PathLike,
    id_column: str,
    groups: Mapping[str, str],
    instance_regex: re.Pattern,
    fmt: str | None = None,
) -> tuple[pd.DataFrame, dict[str, int]]:
    """Validated table (image_id, instance_id, ``<group>__<i>`` float32 columns)
    and the group sizes {group: n_columns} in config order."""
    path = Path(path)
    fmt = fmt or ("parquet" if path.suffix.lower() in (".parquet", ".pq") else "csv")
    raw = _read_raw(path, fmt, id_column)
    place = _placer(fmt)  # data row index -> "line N" (CSV) or "row N" (Parquet)
    if id_column not in raw.columns:
        raise InputError(
            path,
            f"id column {id_column!r} named in config is not in the table (columns start {list(raw.columns[:5])})",
            place(None),
        )
    if raw.empty:
        raise InputError(path, "the feature table has a header but no data rows (no images)", place(None))
    assignment = assign_groups([c for c in raw.columns if c != id_column], groups, path, place(None))
    ids = raw[id_column].astype("str").str.strip()
    _check_ids(ids, path, place, instance_regex)
    instance = [captured(instance_regex, i, "instance") for i in ids]
    for row, inst in enumerate(instance):
        if inst is None:
            raise InputError(
                path,
                f"cannot get an instance id from image id {ids.iloc[row]!r} with instance_regex "
                f"{instance_regex.pattern!r}",
                place(row),
            )
        check_item_id(inst, path, place(row), "instance id")
    columns: dict[str, np.ndarray] = {
        "image_id": ids.to_numpy(dtype=object),
        "instance_id": np.array(instance, dtype=object),
    }
    sizes: dict[str, int] = {}
    for group, source_columns in assignment.items():
        sizes[group] = len(source_columns)
        for i, col in enumerate(source_columns):
            columns[f"{group}__{i}"] = _numeric_column(raw[col], col, path, place)
    check_not_constant(columns, path, len(ids))
    out = pd.DataFrame(columns)
    out["image_id"] = out["image_id"].astype("str")
    out["instance_id"] = out["instance_id"].astype("str")
    return out, sizes


def check_not_constant(columns: Mapping[str, np.ndarray], path: Path, n_rows: int) -> None:
    """An error when every feature column holds one value for all rows: such a
    table (a placeholder export, a broken extractor) gives every image the same
    features, so every classifier the same answer."""
    features = [v for k, v in columns.items() if k not in ("image_id", "instance_id")]
    if n_rows > 1 and features and all(np.all(v == v[0]) for v in features):
        raise InputError(
            path,
            f"every one of the {len(features)} feature columns has a single value over all {n_rows} rows: "
            "the table carries no visual information (check how it was exported)",
        )


def _duplicate_header(names: list[str], path: Path, where: object) -> None:
    """Two columns with one name (pandas would rename the second 'name.1')."""
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise InputError(path, f"duplicate column names in the header: {dupes}; every column needs its own name", where)


def _csv_header(path: Path) -> list[str]:
    """The names in a CSV's first line (LF, CRLF or CR line ends)."""
    with open(path, "rb") as fh:
        head = fh.read(1 << 20)
        while not re.search(rb"[\r\n]", head):
            more = fh.read(1 << 20)
            if not more:
                break
            head += more
    first = re.split(rb"\r\n|\r|\n", head, maxsplit=1)[0]
    return next(csv.reader([first.decode("utf-8-sig", errors="replace")]), [])


def assign_groups(columns: list[str], groups: Mapping[str, str], path: Path, where: object) -> dict[str, list[str]]:
    """group -> its columns (table order); a column in no group or in two is an error."""
    if not groups:
        raise InputError(None, "features.groups: give at least one group, e.g. {object: '^feature_\\d+$'}")
    compiled = {}
    for name, pattern in groups.items():
        if not GROUP_NAME.match(str(name)):
            raise InputError(
                None, f"features.groups: group name {name!r} must be lowercase letters/digits with single '_'"
            )
        try:
            compiled[name] = re.compile(pattern)
        except re.error as exc:
            raise InputError(None, f"features.groups.{name}: invalid regex {pattern!r}: {exc}") from None
    out: dict[str, list[str]] = {name: [] for name in compiled}
    for col in columns:
        hits = [name for name, rx in compiled.items() if rx.search(col)]
        if len(hits) != 1:
            problem = "matches no feature group" if not hits else f"matches several feature groups {hits}"
            raise InputError(
                path,
                f"column {col!r} {problem}; every non-id column must match exactly one of {dict(groups)}",
                where,
            )
        out[hits[0]].append(col)
    empty = [name for name, cols in out.items() if not cols]
    if empty:
        raise InputError(path, f"feature group {empty[0]!r} matches no column of the table", where)
    return out


def _read_raw(path: Path, fmt: str, id_column: str) -> pd.DataFrame:
    """The table as read; CSV cells that are not plain numbers stay strings
    (no NA guessing) so the checks can name them."""
    if not path.is_file():
        raise InputError(path, "feature table file does not exist")
    if fmt == "parquet":
        try:
            import pyarrow.parquet as pq

            _duplicate_header([str(n) for n in pq.read_schema(path).names], path, "columns")
            df = pd.read_parquet(path)
        except InputError:
            raise
        except Exception as exc:  # pyarrow raises several types for bad files
            raise InputError(path, f"cannot read Parquet file: {exc}") from None
        df.columns = [str(c) for c in df.columns]
        return df
    if fmt != "csv":
        raise InputError(None, f"features.format must be csv or parquet, got {fmt!r}")
    _duplicate_header([c.strip() for c in _csv_header(path)], path, 1)
    try:
        return pd.read_csv(path, dtype={id_column: str}, na_filter=False, skip_blank_lines=False, encoding="utf-8")
    except UnicodeDecodeError:
        read_text(path)  # raises with the line number
        raise
    except (pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise InputError(path, f"cannot parse CSV: {exc}") from None


def _placer(fmt: str):
    if fmt == "csv":
        return lambda row: 1 if row is None else row + 2  # line 1 is the header
    return lambda row: "columns" if row is None else f"row {row + 1}"


def _check_ids(ids: pd.Series, path: Path, place, instance_regex: re.Pattern) -> None:
    for row, ident in enumerate(ids):
        check_item_id(ident, path, place(row), "image id")
    dup = ids[ids.duplicated(keep=False)]
    if len(dup):
        first = dup.iloc[0]
        rows = [place(int(r)) for r in np.flatnonzero((ids == first).to_numpy())]
        unit = "lines" if isinstance(rows[0], int) else "rows"
        listed = ", ".join(str(r).removeprefix("row ") for r in rows)
        raise InputError(
            path,
            f"image id {first!r} appears more than once ({unit} {listed}); {dup.nunique()} id(s) are duplicated",
            rows[0],
        )


def _numeric_column(values: pd.Series, col: str, path: Path, place) -> np.ndarray:
    """float32 values of one column; the first non-finite / non-numeric cell is an error."""
    if pd.api.types.is_bool_dtype(values) or not (
        pd.api.types.is_numeric_dtype(values) or pd.api.types.is_string_dtype(values) or values.dtype == object
    ):
        raise InputError(path, f"column {col!r} has non-numeric type {values.dtype}", place(None))
    if pd.api.types.is_numeric_dtype(values):  # the fast path: the reader parsed every cell
        as_float = values.to_numpy(dtype=np.float64, na_value=np.nan)
    else:
        values = values.astype("str").str.strip()
        as_float = pd.to_numeric(values, errors="coerce").to_numpy(dtype=np.float64, na_value=np.nan)
    with np.errstate(over="ignore"):
        out = as_float.astype(np.float32)
    bad = np.flatnonzero(~np.isfinite(out))
    if len(bad):
        row = int(bad[0])
        raw = values.iloc[row]
        text = "" if raw is None else str(raw).strip()
        if np.isinf(as_float[row]):
            problem = f"infinite value {text!r}"
        elif np.isfinite(as_float[row]):
            problem = f"value {text} is out of float32 range"
        elif text.lower() in NAN_WORDS or (isinstance(raw, float) and np.isnan(raw)):
            problem = "missing value (NaN or empty)"
        else:
            problem = f"non-numeric value {text!r}"
        raise InputError(path, f"column {col!r}: {problem} ({len(bad)} bad cell(s) in this column)", place(row))
    return out
