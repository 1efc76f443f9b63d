"""Concept categories (colour / shape / object) and per-instance ground truth.

Two sources, per language: a table ``token,category``, or an annotation file with
one line per instance ``<class>/<instance>,<words>``, as the 72-object set
publishes it (two or more words, not always in one order):

- the last word is the shape (``block``, ``ellipsoid``, ``long-cone``);
- the class name of the id is the object word, wherever it stands
  (``carrot/carrot_1,carrot orange long-cone``);
- every other word is a colour (``tomato/tomato_4,yellow red tomato ellipsoid``:
  two colours), and when no other word is left the object word is also the colour
  (``orange/orange_1,orange ellipsoid``);
- a line whose words do not contain its class name is read as
  ``<colour>... <object> <shape>`` and logged as a warning;
- a bare id (``apple_1,apple red ellipsoid``) takes the class the dataset
  already knows for the instance (image folder, class_regex or a description
  id's ``<class>/``); a bare id of an instance with no known class is an error
  naming file and line (its words could not be told apart).

An annotation gives the ground truth and, from its words, the categories.  A word
annotated in several categories (e.g. "orange" as colour and as object) takes the
category it has for most instances; ties go to the first of colour, shape, object
(the order of `udm.core.vocab.CATEGORIES`).  Such words are returned as conflicts
so they can be logged.  Words are kept as written here; the classifier stage
tokenizes them like the descriptions, so ``long-cone`` gives ``long`` and ``cone``
its category.  Tokens not in any source get no category (reported as such
downstream, never guessed).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Mapping

import pandas as pd

from udm.core.errors import InputError
from udm.core.vocab import CATEGORIES
from udm.data.ingest.descriptions import split_item
from udm.data.ingest.ids import InstanceIndex
from udm.data.ingest.textio import read_lines, read_table_rows

log = logging.getLogger(__name__)

ALIASES = {"color": "colour"}
GT_COLUMNS = ["instance_id", "language", "colour", "object", "shape"]
CATEGORY_COLUMNS = ["language", "token", "category"]


def read_category_table(
    path: str | os.PathLike,
    language: str,
    delimiter: str | None = None,
    token_column: str = "token",
    category_column: str = "category",
) -> pd.DataFrame:
    """(language, token, category) from a CSV/TSV table; tokens lower-cased."""
    _, rows = read_table_rows(path, [token_column, category_column], delimiter)
    seen: dict[str, tuple[str, int]] = {}
    for line, row in rows:
        token = row[token_column].strip().lower()
        if not token or any(ch.isspace() for ch in token):
            raise InputError(path, f"token {row[token_column]!r} is empty or has whitespace", line)
        raw = row[category_column].strip().lower()
        category = ALIASES.get(raw, raw)
        if category not in CATEGORIES:
            raise InputError(
                path,
                f"category {row[category_column]!r} of token {token!r} is not one of {list(CATEGORIES)}",
                line,
            )
        if token in seen and seen[token][0] != category:
            raise InputError(
                path,
                f"token {token!r} is {category!r} here but {seen[token][0]!r} on line {seen[token][1]}",
                line,
            )
        seen.setdefault(token, (category, line))
    return pd.DataFrame([(language, t, c) for t, (c, _) in sorted(seen.items())], columns=CATEGORY_COLUMNS).astype(
        "str"
    )


def read_annotation(
    path: str | os.PathLike, language: str, index: InstanceIndex, known_classes: Mapping[str, str] | None = None
) -> pd.DataFrame:
    """Ground truth rows (GT_COLUMNS plus item_class, line) from an annotation file.
    `known_classes` (instance -> class) gives the class of a bare id's line."""
    known_classes = known_classes or {}
    rows, first_line = [], {}
    for line, content in read_lines(path):
        if not content.strip():
            continue
        head, comma, words = content.partition(",")
        if not comma:
            raise InputError(path, "no comma: expected '<class>/<instance>,<words>'", line)
        cls, item = split_item(head, path, line, require_class=False)
        instance = index.resolve(item)
        if instance is None:
            raise InputError(path, f"id {item!r} names no known instance", line)
        name = cls or known_classes.get(instance)
        if name is None:
            raise InputError(
                path,
                f"id {item!r} has no '<class>/' prefix and no class is known for instance {instance!r} "
                "(image folder, class_regex or description ids), so its object word cannot be found; "
                f"write '<class>/{item}'",
                line,
            )
        colours, obj, shape = annotation_words(words, name, path, line)
        parts = (" ".join(colours), obj, shape)
        if instance in first_line:
            problem = f"instance {instance!r} is annotated twice (first on line {first_line[instance]})"
            raise InputError(path, problem, line)
        first_line[instance] = line
        rows.append((instance, language, *parts, cls, line))
    df = pd.DataFrame(rows, columns=GT_COLUMNS + ["item_class", "line"])
    return df.astype({c: "str" for c in GT_COLUMNS})


def annotation_words(words: str, class_name: str, path, line: int) -> tuple[list[str], str, str]:
    """(colours, object, shape) of one annotation line's words (module docstring)."""
    parts = words.lower().split()
    if len(parts) < 2:
        raise InputError(
            path, f"expected at least two words '<colour>... <object> <shape>' after the comma, got {len(parts)}", line
        )
    *rest, shape = parts
    name = class_name.lower()
    if name in rest:
        obj = name
        colours = [w for w in rest if w != name]
    else:
        log.warning(
            "%s:%d: the words %r do not name the class %r; read as '<colour>... <object> <shape>'",
            path, line, words.strip(), class_name,
        )  # fmt: skip
        *colours, obj = rest
    return (colours or [obj]), obj, shape


def categories_from_ground_truth(ground_truth: pd.DataFrame) -> tuple[pd.DataFrame, dict[str, list[str]]]:
    """Categories implied by the annotation words, and per language the words
    annotated in more than one category."""
    long = ground_truth.melt(
        id_vars=["language", "instance_id"], value_vars=list(CATEGORIES), var_name="category", value_name="token"
    )
    # an instance may have several colours ("yellow red")
    long = long.assign(token=long["token"].str.split()).explode("token").dropna(subset=["token"])
    counts = long.groupby(["language", "token", "category"]).size().rename("n").reset_index()
    counts["rank"] = counts["category"].map({c: i for i, c in enumerate(CATEGORIES)})
    counts = counts.sort_values(["language", "token", "n", "rank"], ascending=[True, True, False, True])
    multi = counts.groupby(["language", "token"])["category"].transform("size") > 1
    conflicts: dict[str, list[str]] = {}
    for (lang, token), _ in counts[multi].groupby(["language", "token"]):
        conflicts.setdefault(str(lang), []).append(str(token))
    best = counts.drop_duplicates(["language", "token"], keep="first")
    out = best[CATEGORY_COLUMNS].reset_index(drop=True).astype("str")
    return out, conflicts


def merge_categories(tables: list[pd.DataFrame]) -> pd.DataFrame:
    """One table from several languages' sources; empty (typed) when none."""
    if not tables:
        return pd.DataFrame({c: pd.Series(dtype="str") for c in CATEGORY_COLUMNS})
    return pd.concat(tables, ignore_index=True)[CATEGORY_COLUMNS]


def load_categories(
    entry: Mapping,
    path: os.PathLike,
    language: str,
    index: InstanceIndex,
    known_classes: Mapping[str, str] | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame | None, dict[str, list[str]]]:
    """(categories, ground truth or None, conflicts) for one language's config entry;
    `known_classes` as `read_annotation`."""
    fmt = entry.get("format", "table")
    if fmt == "table":
        table = read_category_table(
            path,
            language,
            entry.get("delimiter"),
            entry.get("token_column", "token"),
            entry.get("category_column", "category"),
        )
        return table, None, {}
    if fmt == "annotation":
        gt = read_annotation(path, language, index, known_classes)
        cats, conflicts = categories_from_ground_truth(gt)
        return cats, gt, conflicts
    raise InputError(None, f"categories.{language}: unknown format {fmt!r} (table or annotation)")
