"""Schemas of the pipeline's Parquet artifacts, and deterministic read/write.

Every artifact's columns are written down once here.  `write_table` fixes the
column order, sorts the rows, drops the index and writes atomically (a temporary
file renamed into place), so a crashed job never leaves a half-written file that
looks finished.  `read_table` checks the columns on the way in.  Every writer
goes through `atomic_write`: files get the permissions the user's umask gives
(as `open` would), and a full disk is reported as such, naming the file.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from udm.core.errors import NOT_WRITABLE, DiskFullError, NotWritableError

# artifact name -> (columns in order, sort keys)
SCHEMAS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "instances": (("instance_id", "class"), ("instance_id",)),
    "images": (
        ("image_id", "instance_id", "view", "rgb_path", "depth_path"),
        ("image_id",),
    ),
    "descriptions": (
        ("description_id", "instance_id", "language", "annotator", "text"),
        ("language", "description_id"),
    ),
    "folds": (("instance_id", "class", "fold"), ("instance_id",)),
    "ground_truth": (
        ("instance_id", "language", "colour", "object", "shape"),
        ("language", "instance_id"),
    ),
    "concept_categories": (("language", "token", "category"), ("language", "token")),
    # external feature table, validated: image_id, instance_id, then float columns
    "feature_table": (("image_id", "instance_id"), ("image_id",)),
    "tokens": (("description_id", "instance_id", "tokens"), ("description_id",)),
    "mentions": (("instance_id", "token", "n_descriptions"), ("instance_id", "token")),
    # per (fold, concept, instance): role in the fold's training / test side
    "labels": (
        ("fold", "concept", "instance_id", "split", "label", "n_mentions"),
        ("fold", "concept", "instance_id"),
    ),
    "negatives": (
        ("fold", "strategy", "concept", "instance_id", "similarity", "selected"),
        ("fold", "strategy", "concept", "instance_id"),
    ),
    "paragraph_vectors": (("fold", "instance_id", "vector"), ("fold", "instance_id")),
    "embeddings": (
        ("fold", "latent_dim", "vae_seed", "image_id", "train"),
        ("fold", "latent_dim", "vae_seed", "image_id"),
    ),
    "vae_loss": (
        ("fold", "latent_dim", "vae_seed", "epoch", "loss"),
        ("fold", "latent_dim", "vae_seed", "epoch"),
    ),
    "predictions": (
        (
            "language",
            "features",
            "negatives",
            "fraction",
            "fold",
            "concept",
            "method",
            "latent_dim",
            "vae_seed",
            "image_id",
            "probability",
        ),
        (
            "language",
            "features",
            "negatives",
            "fraction",
            "fold",
            "concept",
            "method",
            "latent_dim",
            "vae_seed",
            "image_id",
        ),
    ),
    "classifier_summary": (
        (
            "language",
            "features",
            "negatives",
            "fraction",
            "fold",
            "concept",
            "category",
            "n_train_pos",
            "n_train_neg",
            "n_pos_instances",
            "n_train_mentions",
            "predefined_available",
            "trained",
        ),
        ("language", "negatives", "fold", "concept"),
    ),
    "trials": (
        (
            "language",
            "features",
            "negatives",
            "fraction",
            "latent_dim",
            "vae_seed",
            "fold",
            "concept",
            "category",
            "method",
            "trial",
            "n_pos",
            "n_neg",
            "tp",
            "fp",
            "fn",
            "tn",
            "precision",
            "recall",
            "f1",
        ),
        (
            "language",
            "features",
            "negatives",
            "fraction",
            "method",
            "latent_dim",
            "vae_seed",
            "fold",
            "concept",
            "trial",
        ),
    ),
    "skipped": (("language", "fold", "concept", "reason"), ("language", "fold", "concept")),
    "scores": (
        (
            "language",
            "features",
            "negatives",
            "fraction",
            "latent_dim",
            "vae_seed",
            "fold",
            "concept",
            "category",
            "method",
            "n_trials",
            "n_train_pos",
            "n_train_neg",
            "tp",
            "fp",
            "fn",
            "precision",
            "recall",
            "f1",
        ),
        (
            "language",
            "features",
            "negatives",
            "fraction",
            "method",
            "latent_dim",
            "vae_seed",
            "fold",
            "concept",
        ),
    ),
    # saved word classifiers (udm.models.training.saved): one row per fitted classifier;
    # final models (all instances, no held-out fold) have fold -1
    "classifiers": (
        (
            "language",
            "features",
            "negatives",
            "fraction",
            "fold",
            "concept",
            "method",
            "latent_dim",
            "vae_seed",
            "category",
            "group",
            "columns",
            "vae_subset",
            "n_train_pos",
            "n_train_neg",
            "intercept",
            "coef",
        ),
        ("language", "features", "negatives", "fraction", "fold", "concept", "method", "latent_dim", "vae_seed"),
    ),
    # the input standardization of those classifiers: one row per fold and input view
    "standardization": (
        ("features", "fraction", "fold", "input", "latent_dim", "vae_seed", "columns", "mean", "scale"),
        ("features", "fraction", "fold", "input", "latent_dim", "vae_seed"),
    ),
    # the final models' calibration (udm.models.calibration): one map per final
    # classifier, fit on the cross-validation's out-of-fold probabilities, and
    # the concept's base rate among the training instances
    "calibration": (
        (
            "language",
            "features",
            "method",
            "latent_dim",
            "concept",
            "kind",
            "source",
            "n_oof",
            "n_oof_pos",
            "a",
            "b",
            "x",
            "y",
            "fraction",
            "n_pos_instances",
            "n_instances",
            "base_rate",
        ),
        ("language", "features", "method", "latent_dim", "concept"),
    ),
    # the calibration on held-out folds: scores per method, reliability curves
    "calibration_scores": (
        (
            "language",
            "features",
            "method",
            "latent_dim",
            "fraction",
            "n_concepts",
            "share_pooled",
            "n_predictions",
            "ece_raw",
            "ece_calibrated",
            "brier_raw",
            "brier_calibrated",
        ),
        ("language", "features", "method", "latent_dim"),
    ),
    "calibration_bins": (
        ("language", "features", "method", "latent_dim", "probabilities", "bin", "weight", "confidence", "frequency"),
        ("language", "features", "method", "latent_dim", "probabilities", "bin"),
    ),
    # predict: every new image's probability for every concept of the final models
    # (predict_words adds what its ranks order by: calibrated, base_rate, score,
    # rank_by, common, left_out; udm.models.deploy.word_ranking)
    "word_probabilities": (
        (
            "language",
            "features",
            "method",
            "latent_dim",
            "image_id",
            "instance_id",
            "concept",
            "category",
            "probability",
            "rank",
            "image_rank",
        ),
        ("language", "features", "method", "latent_dim", "image_id", "rank"),
    ),
}


class ArtifactError(ValueError):
    """An artifact on disk does not have the columns its schema promises, or
    cannot be read at all."""


# which rule writes the files under results/<dataset>[/variants/<v>]/<here>: a
# pattern matched at the start of <here>, the first match wins (models/final/labels
# before models/final/<fs>); a test checks it against the rules' outputs
PRODUCERS: tuple[tuple[str, str], ...] = (
    ("dataset/", "prepare_dataset"),
    ("tokens/", "tokenize_descriptions"),
    ("labels/", "select_negatives"),
    ("negatives/", "select_negatives"),
    ("features/shards/", "extract_features"),
    ("features/", "merge_features"),
    # a fold job's files and the joined ones (`scale_out.fold_jobs`) alike: the
    # stage's rule reruns both
    ("embeddings/", "pretrain_vae"),
    ("models/vae/", "pretrain_vae"),
    ("models/final/labels/", "select_final_negatives"),
    ("models/final/negatives/", "select_final_negatives"),
    ("models/final/cv/", "select_calibration_negatives"),
    (r"models/final/[^/]+/cv_predictions", "cross_validate_final_models"),
    (r"models/final/[^/]+/calibration", "calibrate_final_models"),
    ("models/final/", "train_final_models"),
    ("predictions/", "train_classifiers"),
    ("classifiers/", "train_classifiers"),
    ("metrics/", "evaluate_predictions"),
    ("predict/shards/", "extract_new_features"),
    ("predict/", "predict_words"),
)
_RESULT_PATH = re.compile(r"(?:^|/)results/[A-Za-z0-9_]+(?:/variants/[A-Za-z0-9_.+-]+)?/(?P<rest>.+)$")


def producing_rule(path: str | os.PathLike) -> str | None:
    """The rule that writes an artifact path, or None for a file it does not know."""
    m = _RESULT_PATH.search(Path(path).as_posix())
    if m is None:
        return None
    return next((rule for pattern, rule in PRODUCERS if re.match(pattern, m["rest"])), None)


def unreadable(path: str | os.PathLike, exc: BaseException, kind: str = "Parquet") -> ArtifactError:
    """The error for an artifact Parquet cannot read (truncated, overwritten):
    it names the file and the rule to rerun, as Snakemake's timestamps may well
    say the file is up to date."""
    rule = producing_rule(path)
    rerun = (
        f"rerun the rule that wrote it: snakemake --forcerun {rule} (with your usual target and options)"
        if rule
        else "delete it and rerun the workflow"
    )
    return ArtifactError(f"{path}: cannot be read as {kind}, the file is truncated or corrupt ({exc}); {rerun}")


def _parquet(read, path: str | os.PathLike, **kwargs):
    """`read(path, **kwargs)`, a broken file raised as `unreadable`."""
    try:
        return read(path, **kwargs)
    except (pa.ArrowInvalid, OSError) as exc:
        if isinstance(exc, FileNotFoundError):
            raise
        raise unreadable(path, exc) from None


def order_table(df: pd.DataFrame, artifact: str) -> pd.DataFrame:
    """Fixed column order (schema columns first, extra columns after, in the
    order given) and rows sorted by the schema's keys."""
    out = _schema_columns(df, artifact)
    if not in_key_order(out, SCHEMAS[artifact][1]):
        out = _sorted(out, artifact)
    return out.reset_index(drop=True)


def _schema_columns(df: pd.DataFrame | pa.Table, artifact: str) -> pd.DataFrame | pa.Table:
    columns = SCHEMAS[artifact][0]
    names = df.column_names if isinstance(df, pa.Table) else list(df.columns)
    missing = [c for c in columns if c not in names]
    if missing:
        raise ArtifactError(f"{artifact}: missing columns {missing}")
    order = list(columns) + [c for c in names if c not in columns]
    return df.select(order) if isinstance(df, pa.Table) else df[order]


def _sorted(df: pd.DataFrame, artifact: str) -> pd.DataFrame:
    return df.sort_values(list(SCHEMAS[artifact][1]), kind="mergesort", na_position="first")


def in_key_order(df: pd.DataFrame | pa.Table, keys: Sequence[str]) -> bool:
    """Whether the rows are sorted by `keys` (nulls first) already, so that a
    stable sort would move none.  One pass over adjacent rows, key by key, in
    Arrow bitmaps: much cheaper than sorting the multi-million-row tables that
    are built in order.  A pandas frame is converted column by column."""
    n = df.num_rows if isinstance(df, pa.Table) else len(df)
    if n < 2:
        return True
    tied = None  # row i equals row i + 1 on the keys so far; None: all do
    for key in keys:
        try:
            column = df.column(key) if isinstance(df, pa.Table) else pa.Array.from_pandas(df[key])
            greater, equal = _adjacent_order(column, n)
        except (pa.ArrowNotImplementedError, pa.ArrowInvalid, pa.ArrowTypeError, TypeError):
            return False  # a type Arrow does not order like pandas (categories): sort
        if pc.any(greater if tied is None else pc.and_(tied, greater)).as_py():
            return False
        tied = equal if tied is None else pc.and_(tied, equal)
        if not pc.any(tied).as_py():
            break
    return True


def _adjacent_order(column: pa.Array | pa.ChunkedArray, n: int) -> tuple[pa.ChunkedArray, pa.ChunkedArray]:
    """(row i > row i + 1, row i == row i + 1) for i < n - 1 as Arrow booleans,
    nulls first and equal to each other."""
    if pa.types.is_dictionary(column.type):
        raise pa.ArrowNotImplementedError("categories sort by their order, not their values")
    before, after = column.slice(0, n - 1), column.slice(1)
    greater = pc.greater(before, after)
    if column.null_count:
        greater = pc.or_(pc.fill_null(greater, False), pc.and_(pc.invert(pc.is_null(before)), pc.is_null(after)))
    return greater, _adjacent_equal(column, n)


def _adjacent_equal(column: pa.Array | pa.ChunkedArray, n: int) -> pa.ChunkedArray:
    """row i == row i + 1 for i < n - 1, nulls equal to each other."""
    before, after = column.slice(0, n - 1), column.slice(1)
    equal = pc.equal(before, after)
    if column.null_count == 0:
        return equal
    return pc.or_(pc.fill_null(equal, False), pc.and_(pc.is_null(before), pc.is_null(after)))


def run_starts(df: pd.DataFrame | pa.Table, columns: Sequence[str]) -> np.ndarray:
    """Whether each row starts a run of rows that are equal on `columns` (nulls
    equal to each other): row 0, and every row that differs from the one before.
    Arrow compares the strings without converting them."""
    n = df.num_rows if isinstance(df, pa.Table) else len(df)
    starts = np.ones(n, dtype=bool)
    if n < 2:
        return starts
    tied = None
    for c in columns:
        column = df.column(c) if isinstance(df, pa.Table) else pa.Array.from_pandas(df[c])
        equal = _adjacent_equal(column, n)
        tied = equal if tied is None else pc.and_(tied, equal)
    if tied is not None:
        starts[1:] = ~tied.to_numpy(zero_copy_only=False)
    return starts


def write_table(
    df: pd.DataFrame | pa.Table,
    path: str | os.PathLike,
    artifact: str,
    metadata: Mapping[str, object] | None = None,
) -> None:
    """Write `df` (a frame, or an Arrow table converted from one) as the named
    artifact: ordered, sorted, atomic, deterministic.

    `metadata` (JSON-serialisable) is stored in the Parquet schema under the key
    ``udm`` and read back by `read_metadata`.
    """
    # the order is checked on the Arrow table that is written: one conversion
    if isinstance(df, pa.Table):
        table = _schema_columns(df, artifact)
    else:
        table = pa.Table.from_pandas(_schema_columns(df, artifact), preserve_index=False)
    if not in_key_order(table, SCHEMAS[artifact][1]):
        table = pa.Table.from_pandas(_sorted(table.to_pandas(), artifact), preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta.pop(b"pandas", None)  # pandas metadata embeds library versions
    meta[b"udm"] = json.dumps({"artifact": artifact, **(metadata or {})}, sort_keys=True).encode()
    table = table.replace_schema_metadata(meta)
    write_parquet_atomic(table, path)


def write_parquet_atomic(table: pa.Table, path: str | os.PathLike) -> None:
    with atomic_write(path) as tmp:
        pq.write_table(table, tmp, compression="zstd", use_dictionary=dictionary_columns(table))


def dictionary_columns(table: pa.Table) -> list[str]:
    """The Parquet column paths worth dictionary-encoding: all but floating point
    ones, whose values rarely repeat (a probability column takes 3x longer to
    write with a dictionary, and the file is larger).  A list column's values
    are the path ``<name>.list.element``."""
    paths = []
    for field in table.schema:
        path, type_ = field.name, field.type
        while pa.types.is_list(type_) or pa.types.is_large_list(type_):
            path, type_ = f"{path}.list.element", type_.value_type
        if not pa.types.is_floating(type_):
            paths.append(path)
    return paths


def current_umask() -> int:
    """The process's umask (os.umask can only be read by setting it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary sibling of `path` to write to; on success it is renamed
    onto `path` with mode 0666 & ~umask (mkstemp creates 0600), on any error it is
    removed.  ENOSPC becomes `DiskFullError` naming `path`."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        if exc.errno in NOT_WRITABLE:
            raise NotWritableError(path, exc.strerror or str(exc)) from None
        raise
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~current_umask())
        os.replace(tmp, path)
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError) and not isinstance(exc, DiskFullError) and exc.errno == errno.ENOSPC:
            raise DiskFullError(path) from exc
        if isinstance(exc, OSError) and not isinstance(exc, NotWritableError) and exc.errno in NOT_WRITABLE:
            raise NotWritableError(path, exc.strerror or str(exc)) from None
        raise


def read_table(
    path: str | os.PathLike,
    artifact: str,
    columns: Sequence[str] | None = None,
    rows: Mapping[str, object] | None = None,
) -> pd.DataFrame:
    """Read an artifact and check that its schema columns are present.

    `rows` keeps only the rows whose column equals the value (None: is null;
    floats within 1e-6, so that 0.1 from YAML finds 0.1 from Parquet), before
    anything is converted: reading a slice of millions of rows costs the slice."""
    table = _parquet(
        pq.read_table, path, columns=list(columns) if columns else None, filters=_row_filter(rows) if rows else None
    )
    _check_artifact_columns(table, path, artifact, columns)
    return frame_of(table)


def read_arrow(path: str | os.PathLike, artifact: str, dictionaries: Sequence[str] = ()) -> pa.Table:
    """An artifact as the Arrow table Parquet gives, its columns checked.
    `dictionaries` are read dictionary-encoded (each row group's distinct values
    once: an id column of millions of rows then costs its few thousand ids)."""
    table = _parquet(pq.read_table, path, read_dictionary=list(dictionaries) or None)
    _check_artifact_columns(table, path, artifact, None)
    return table


def read_arrow_files(paths: Sequence[str | os.PathLike], artifact: str, dictionaries: Sequence[str] = ()) -> pa.Table:
    """Several files of one artifact as one Arrow table (`read_arrow` of each,
    in order, its schema's columns only). Their column types must agree: the
    first file whose types differ from the first one's is named."""
    columns = list(SCHEMAS[artifact][0])
    tables = [read_arrow(path, artifact, dictionaries).select(columns) for path in paths]
    if not tables:
        raise ValueError(f"no '{artifact}' files to read")
    first = tables[0].schema
    for path, table in zip(paths[1:], tables[1:]):
        differ = [c for c in columns if table.schema.field(c).type != first.field(c).type]
        if differ:
            detail = ", ".join(f"{c} {table.schema.field(c).type} against {first.field(c).type}" for c in differ)
            raise ArtifactError(f"{path}: '{artifact}' column types differ from those of {paths[0]} ({detail})")
    return pa.concat_tables(tables)


def _check_artifact_columns(table: pa.Table, path, artifact: str, columns: Sequence[str] | None) -> None:
    expected = SCHEMAS[artifact][0] if columns is None else columns
    missing = [c for c in expected if c not in table.column_names]
    if missing:
        raise ArtifactError(f"{path}: not a valid '{artifact}' artifact, missing columns {missing}")


def frame_of(table: pa.Table) -> pd.DataFrame:
    """`table.to_pandas()`, with integer columns that hold nulls as nullable
    integers: without pandas metadata they would come back as float (e.g.
    latent_dim, null for the baselines)."""
    df = table.to_pandas()
    for field in table.schema:
        if pa.types.is_integer(field.type) and table.column(field.name).null_count:
            df[field.name] = df[field.name].astype(f"Int{field.type.bit_width}")
    return df


def _row_filter(rows: Mapping[str, object]) -> pc.Expression:
    conditions = []
    for column, value in rows.items():
        field = pc.field(column)
        if value is None:
            conditions.append(field.is_null())
        elif isinstance(value, float):
            conditions.append(pc.abs(pc.subtract(field, value)) < 1e-6)
        else:
            conditions.append(field == value)
    condition = conditions[0]
    for other in conditions[1:]:
        condition = condition & other
    return condition


def read_metadata(path: str | os.PathLike) -> dict:
    meta = _parquet(pq.read_schema, path).metadata or {}
    raw = meta.get(b"udm")
    return json.loads(raw) if raw else {}


def write_bytes_atomic(data: bytes, path: str | os.PathLike) -> None:
    with atomic_write(path) as tmp:
        tmp.write_bytes(data)


def write_text_atomic(text: str, path: str | os.PathLike) -> None:
    with atomic_write(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def as_paths(value) -> list[str]:
    """A rule's input entry (one path or a list of them) as a list of strings."""
    if value is None:
        return []
    if isinstance(value, (str, Path)):
        return [str(value)]
    return [str(v) for v in value]


def embedding_file(directory: str | os.PathLike, pct: str, latent: int, suffix: str = "") -> Path:
    """Where the pretraining job puts one embedding (suffix "_loss": its loss curve)."""
    return Path(directory) / pct / f"latent{latent}{suffix}.parquet"


def read_feature_tables(paths: Sequence[str | os.PathLike]) -> list[tuple[pd.DataFrame, dict[str, int]]]:
    """Per-base-set feature tables (artifact ``feature_table``) with the feature
    groups from their metadata, ready for `udm.features.combine.combine_feature_tables`."""
    from udm.core.errors import InputError

    tables = []
    for path in paths:
        groups = read_metadata(path).get("groups")
        if not isinstance(groups, dict) or not groups:
            raise InputError(path, "no feature 'groups' in the Parquet metadata (not written as a feature table?)")
        tables.append((read_table(path, "feature_table"), {str(g): int(n) for g, n in groups.items()}))
    return tables
