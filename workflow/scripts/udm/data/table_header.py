"""The column names of a user's CSV or Parquet table, read without pandas (the
workflow checks a `predict` feature table this way at DAG parse time)."""

from __future__ import annotations

import csv
from pathlib import Path

from udm.core.errors import InputError


def table_header(path: str | Path, fmt: str | None = None) -> list[str]:
    """The column names of a CSV or Parquet table (nothing else is read)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "feature table file does not exist")
    fmt = fmt or ("parquet" if path.suffix.lower() in (".parquet", ".pq") else "csv")
    if fmt == "parquet":
        import pyarrow.parquet as pq

        try:
            return [str(n) for n in pq.read_schema(path).names if not str(n).startswith("__index_level_")]
        except Exception as exc:  # pyarrow raises several types for bad files
            raise InputError(path, f"cannot read Parquet file: {exc}") from None
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            return [c.strip() for c in next(csv.reader(fh), [])]
    except (UnicodeDecodeError, csv.Error) as exc:
        raise InputError(path, f"cannot read the CSV header: {exc}", 1) from None


def table_fits(columns: list[str], feature_set: str, train_columns: list[str] | None) -> str | None:
    """Why a new feature table's columns (id column left out) cannot feed the
    final models of `feature_set`, or None when they can as far as names tell:
    an external set needs the training table's columns in order
    (`train_columns`), a kernel / cnn set its groups' ``<group>__<i>`` columns.
    The exact column list of a kernel / cnn set is known only once trained;
    the predict job checks it."""
    from udm.core.vocab import FEATURE_GROUPS, feature_set_bases

    bases = feature_set_bases(feature_set)
    if "external" in bases:
        if bases != ["external"]:
            return f"feature set '{feature_set}' mixes an external table with others"
        if list(columns) != list(train_columns or []):
            missing = [c for c in train_columns or [] if c not in set(columns)]
            extra = [c for c in columns if c not in set(train_columns or [])]
            detail = (
                f"column {missing[0]!r} is missing" if missing else f"column {extra[0]!r} is extra" if extra else ""
            )
            return f"its columns are not those of the training feature table ({detail or 'another order'})"
        return None
    groups = [g for b in bases for g in FEATURE_GROUPS[b]]
    for c in columns:
        group, sep, index = c.partition("__")
        if not sep or group not in groups or not index.isdigit():
            return f"column {c!r} is not a '{feature_set}' feature column (<group>__<i>, groups {', '.join(groups)})"
    lacking = [g for g in groups if not any(c.startswith(f"{g}__") for c in columns)]
    if lacking:
        return f"it has no column of group '{lacking[0]}' of the '{feature_set}' features"
    return None


def check_predict_table(config: dict, spec: dict, sets: list[str]) -> None:
    """At DAG parse time: a `predict.features` table that the chosen final
    models (`spec["feature_set"]`) cannot read fails before they are trained,
    naming the file and the model feature sets that could (`sets`: the dataset's).
    A table not there yet is left to Snakemake's missing-input error."""
    if not spec.get("features"):
        return
    table = spec["features"]
    path = Path(table["path"])
    if not path.is_file():
        return
    header = table_header(path, table.get("format"))
    if table["id_column"] not in header:
        raise InputError(path, f"id column {table['id_column']!r} named in predict.features is not in the table", 1)
    columns = [c for c in header if c != table["id_column"]]
    train = config["datasets"][spec["dataset"]].get("features") or {}
    train_columns = None
    if train and Path(train["path"]).is_file():
        train_columns = [c for c in table_header(train["path"], train.get("format")) if c != train["id_column"]]
    why = table_fits(columns, spec["feature_set"], train_columns)
    if why:
        fit = [s for s in sets if table_fits(columns, s, train_columns) is None]
        hint = f"set predict.feature_set to one of {fit}" if fit else f"none of the model feature sets {sets} can"
        raise InputError(
            path, f"predict.features: the '{spec['feature_set']}' final models cannot read this table: {why}; {hint}"
        )
