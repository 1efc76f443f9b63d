"""Description files: `gls` lines and `table` (CSV/TSV) files, one file per language.

Both formats give (line, class or None, item id, text).  The item id names an
instance or one image of it; `resolve_descriptions` maps it to the instance and
numbers the descriptions.  Empty texts are skipped and counted, not errors: real
crowd-sourced files have a few, and the count is returned for the log.
Duplicate lines (the same text for the same instance) are kept, as a second
annotator may well write "red apple" too, and counted for the log.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Mapping
from pathlib import Path

import pandas as pd

from udm.core.errors import InputError
from udm.data.ingest.ids import InstanceIndex, check_class_name, check_item_id
from udm.data.ingest.textio import read_lines, read_table_rows

log = logging.getLogger(__name__)

RAW_COLUMNS = ["line", "item_class", "item", "text"]


def split_item(item: str, path: object, line: int, require_class: bool) -> tuple[str | None, str]:
    """``<class>/<id>`` -> (class, id); a bare ``<id>`` -> (None, id) unless a class is required."""
    item = item.strip()
    if "/" in item:
        cls, _, ident = item.partition("/")
        check_class_name(cls, path, line)
    elif require_class:
        raise InputError(path, f"id {item!r} is not of the form <class>/<instance_id>", line)
    else:
        cls, ident = None, item
    check_item_id(ident, path, line)
    return cls, ident


def read_gls(path: str | os.PathLike) -> tuple[pd.DataFrame, dict[str, int]]:
    """``<class>/<instance_id>,<text>`` per line, split at the first comma only."""
    rows, blank, empty = [], 0, 0
    for line, content in read_lines(path):
        if not content.strip():
            blank += 1
            continue
        head, comma, text = content.partition(",")
        if not comma:
            raise InputError(path, "no comma: expected '<class>/<instance_id>,<description text>'", line)
        cls, ident = split_item(head, path, line, require_class=True)
        text = text.strip()
        if not text:
            empty += 1
            continue
        rows.append((line, cls, ident, text))
    return _clean_nul(_raw_frame(rows), path, {"blank_lines": blank, "skipped_empty": empty})


def read_description_table(
    path: str | os.PathLike,
    id_column: str,
    text_column: str,
    delimiter: str | None = None,
) -> tuple[pd.DataFrame, dict[str, int]]:
    """A CSV/TSV with a header; ids are ``<class>/<id>`` or a bare ``<id>``."""
    _, table = read_table_rows(path, [id_column, text_column], delimiter)
    rows, empty = [], 0
    for line, row in table:
        cls, ident = split_item(row[id_column], path, line, require_class=False)
        text = row[text_column].strip()
        if not text:
            empty += 1
            continue
        rows.append((line, cls, ident, text))
    return _clean_nul(_raw_frame(rows), path, {"blank_lines": 0, "skipped_empty": empty})


def load_descriptions(entry: Mapping, path: Path) -> tuple[pd.DataFrame, dict[str, int]]:
    """Read one language's file as its config entry says (`format`: gls or table)."""
    fmt = entry.get("format", "gls")
    if fmt == "gls":
        return read_gls(path)
    if fmt == "table":
        return read_description_table(
            path,
            entry.get("id_column", "id"),
            entry.get("text_column", "text"),
            entry.get("delimiter"),
        )
    raise InputError(None, f"descriptions: unknown format {fmt!r} for {path} (gls or table)")


def resolve_descriptions(
    raw: pd.DataFrame,
    language: str,
    path: str | os.PathLike,
    index: InstanceIndex,
) -> pd.DataFrame:
    """Map item ids to instances and number the descriptions.

    description_id = ``<language>-<instance_id>-<k:04d>``, k = 0.. in file order
    within the instance: unique across languages and stable when other instances'
    lines change.  Keeps `line` and `item_class` for the class checks downstream.
    """
    instance = [index.resolve(i) for i in raw["item"]]
    unknown = [(ln, it) for ln, it, inst in zip(raw["line"], raw["item"], instance) if inst is None]
    if unknown:
        line, item = unknown[0]
        examples = ", ".join(sorted({it for _, it in unknown})[:5])
        raise InputError(
            path,
            f"id {item!r} names no known instance or image ({len(unknown)} line(s) in this "
            f"file name unknown ids, e.g. {examples}); the instance list comes from the "
            "images / feature table",
            line,
        )
    out = raw.assign(instance_id=instance)
    k = out.groupby("instance_id", sort=False).cumcount()
    out["description_id"] = [f"{language}-{i}-{n:04d}" for i, n in zip(out["instance_id"], k)]
    out["language"] = language
    out["annotator"] = pd.Series([None] * len(out), dtype="str", index=out.index)
    return out[["description_id", "instance_id", "language", "annotator", "text", "item_class", "line"]]


def count_duplicates(resolved: pd.DataFrame) -> int:
    """Descriptions that repeat an earlier one's text for the same instance
    (compared after trimming, case-sensitive), in a `resolve_descriptions` frame."""
    return int(resolved.duplicated(["instance_id", "text"]).sum())


def _clean_nul(raw: pd.DataFrame, path, counts: dict[str, int]) -> tuple[pd.DataFrame, dict[str, int]]:
    """A NUL byte inside a text (a binary paste, a broken export) is read as a
    space, logged with its lines and counted (`nul_bytes` in the summary): left
    in, it would silently split a word in two at tokenizing."""
    has_nul = raw["text"].str.contains("\x00", regex=False)
    n = int(has_nul.sum())
    if n:
        lines = raw.loc[has_nul, "line"].tolist()
        shown = ", ".join(str(x) for x in lines[:10]) + (", ..." if n > 10 else "")
        log.warning("%s: %d description(s) hold a NUL byte, read as a space: line(s) %s", path, n, shown)
        raw = raw.assign(text=raw["text"].str.replace("\x00", " ", regex=False).str.strip())
    return raw, {**counts, "nul_bytes": n}


def _raw_frame(rows: list[tuple]) -> pd.DataFrame:
    df = pd.DataFrame(rows, columns=RAW_COLUMNS)
    df["line"] = df["line"].astype("int64")
    for col in ("item_class", "item", "text"):
        df[col] = df[col].astype("str")
    return df
