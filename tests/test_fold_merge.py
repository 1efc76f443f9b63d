"""The fold jobs' tables joined (udm.models.training.merge) are the files one
job of every fold writes, byte for byte: the driver run fold by fold, each
fold's tables written and read back as the stage does, then merged."""

from __future__ import annotations

import pandas as pd
import pytest
from test_classify import make_inputs, train_and_predict
from threadpoolctl import threadpool_limits

from udm.core.artifacts import read_arrow, write_table
from udm.models.training.layout import concat_predictions
from udm.models.training.merge import merge_by_fraction, merge_fold_predictions

# the stage's order of runs: p100 before p50 (the joined tables are then not in key order)
FRACTIONS = (1.0, 0.5)
ARTIFACTS = ("predictions", "classifier_summary", "classifiers", "standardization")


def as_objects(frame: pd.DataFrame) -> pd.DataFrame:
    """`frame` with its text columns held as Python objects, as a job builds
    them from rows for some data (written as Arrow string, not large_string)."""
    text = [c for c in frame.columns if pd.api.types.is_string_dtype(frame[c]) and frame[c].dtype != object]
    return frame.astype({c: object for c in text})


def write_job(args, folds, path, fractions, text_as_objects=False):
    """What a train_classifiers job writes for `folds`: the four tables."""
    parts = {a: [] for a in ARTIFACTS}
    for fraction in fractions:
        kept = {f: ids[:: int(1 / fraction)] for f, ids in args["train_image_ids"].items() if f in folds}
        pred, summary, models, scaling = train_and_predict(
            **{**args, "train_image_ids": kept, "fraction": fraction}, return_models=True
        )
        for artifact, table in zip(ARTIFACTS, (pred, summary, models, scaling)):
            parts[artifact].append(table)
    write_table(concat_predictions(parts["predictions"]), path / "predictions.parquet", "predictions")
    for artifact in ARTIFACTS[1:]:
        frame = pd.concat(parts[artifact], ignore_index=True)
        write_table(as_objects(frame) if text_as_objects else frame, path / f"{artifact}.parquet", artifact)


# one fraction: the tables are in key order, so they are written as built, and
# text columns built as objects stay Arrow string (the larger preset's case)
@pytest.mark.parametrize(
    ("fractions", "text_as_objects"), [(FRACTIONS, False), ((1.0,), True)], ids=["two fractions", "text as objects"]
)
def test_merged_fold_tables_are_the_one_job_s_files(tmp_path, fractions, text_as_objects):
    args = make_inputs()
    folds = sorted(args["train_image_ids"])
    with threadpool_limits(1):
        write_job(args, folds, (tmp_path / "one").resolve(), fractions, text_as_objects)
        for fold in folds:
            (tmp_path / f"fold{fold}").mkdir()
            write_job(args, [fold], tmp_path / f"fold{fold}", fractions, text_as_objects)
    merged = tmp_path / "merged"
    tables = [read_arrow(tmp_path / f"fold{f}" / "predictions.parquet", "predictions") for f in folds]
    write_table(merge_fold_predictions(tables), merged / "predictions.parquet", "predictions")
    for artifact in ARTIFACTS[1:]:
        tables = [read_arrow(tmp_path / f"fold{f}" / f"{artifact}.parquet", artifact) for f in folds]
        write_table(merge_by_fraction(tables, artifact, fractions), merged / f"{artifact}.parquet", artifact)
    for artifact in ARTIFACTS:
        one = (tmp_path / "one" / f"{artifact}.parquet").read_bytes()
        assert (merged / f"{artifact}.parquet").read_bytes() == one, artifact
