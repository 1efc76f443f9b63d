"""Artifact files: the permissions the user's umask gives, and a full disk
reported as such, naming the file (the partial file removed)."""

from __future__ import annotations

import errno
import os
import stat
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from udm.core import artifacts
from udm.core.artifacts import write_table
from udm.core.errors import DiskFullError
from udm.stages import tokenize_descriptions

REPO = Path(__file__).resolve().parents[1]


def descriptions() -> pd.DataFrame:
    return pd.DataFrame(
        {
            "description_id": ["en-a_1-0000", "en-a_1-0001"],
            "instance_id": ["a_1", "a_1"],
            "language": ["en", "en"],
            "annotator": pd.Series([None, None], dtype="str"),
            "text": ["a red cube", "the red block"],
        }
    )


@pytest.fixture
def umask():
    """Set the process umask for a test, restored afterwards."""
    old = os.umask(0o077)
    os.umask(old)
    yield lambda mask: os.umask(mask)
    os.umask(old)


@pytest.mark.parametrize("mask, mode", [(0o022, 0o644), (0o027, 0o640), (0o077, 0o600)])
def test_stage_outputs_honour_the_umask(tmp_path, umask, mask, mode):
    """mkstemp creates files 0600 whatever the umask; artifacts must get what
    `open` would give (0644 under the usual umask 022)."""
    umask(mask)
    source = tmp_path / "descriptions.parquet"
    write_table(descriptions(), source, "descriptions")
    outputs = {"tokens": tmp_path / "out" / "tokens.parquet", "mentions": tmp_path / "out" / "mentions.parquet"}
    tokenize_descriptions.main(
        inputs={"descriptions": str(source)},
        outputs={k: str(v) for k, v in outputs.items()},
        params={"tokenize": {"stem": False, "extra_keep_words": []}},
        wildcards={"lang": "en"},
    )
    for path in [source, *outputs.values()]:
        assert stat.S_IMODE(path.stat().st_mode) == mode, (path, oct(path.stat().st_mode))


def test_text_and_figure_writers_honour_the_umask(tmp_path, umask):
    umask(0o022)
    artifacts.write_text_atomic("x\n", tmp_path / "a.md")
    artifacts.write_bytes_atomic(b"x", tmp_path / "a.png")
    for name in ("a.md", "a.png"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644


def test_a_full_disk_names_the_file_and_leaves_nothing(tmp_path, monkeypatch):
    def full(table, where, **kwargs):
        Path(where).write_bytes(b"PAR1 partial")
        # what pyarrow raises when the device is full
        raise OSError(errno.ENOSPC, "Error writing bytes to file. Detail: [errno 28] No space left on device")

    monkeypatch.setattr(artifacts.pq, "write_table", full)
    target = tmp_path / "dataset" / "descriptions.parquet"
    with pytest.raises(DiskFullError) as info:
        write_table(descriptions(), target, "descriptions")
    assert str(info.value).startswith(f"{target}: No space left on device")
    assert info.value.errno == errno.ENOSPC
    assert list(target.parent.iterdir()) == []  # neither the file nor the temporary


def test_other_write_errors_are_not_called_a_full_disk(tmp_path, monkeypatch):
    def broken(table, where, **kwargs):
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(artifacts.pq, "write_table", broken)
    with pytest.raises(OSError) as info:
        write_table(descriptions(), tmp_path / "x.parquet", "descriptions")
    assert not isinstance(info.value, DiskFullError)


def test_a_rule_that_fills_the_disk_stops_with_one_clear_line(tmp_path):
    """Through the rule glue (udm.core.rulelog.run): one line naming the file, no traceback."""
    code = f"""
import errno, sys, types
sys.path.insert(0, {str(REPO / "workflow" / "scripts")!r})
from udm.core import rulelog
from udm.core.errors import DiskFullError
smk = types.SimpleNamespace(log=[{str(tmp_path / "job.log")!r}], rule="make_tables")
def main():
    raise DiskFullError("results/d/tables/t.csv")
rulelog.run(smk, main)
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 1
    assert "ERROR (rule make_tables): results/d/tables/t.csv: No space left on device" in result.stderr
    assert "Traceback" not in result.stderr
    assert "No space left on device" in (tmp_path / "job.log").read_text()


def _random_keyed_frame(rng, n: int) -> pd.DataFrame:
    """Few distinct values per key (many ties), nulls in the nullable keys."""
    import numpy as np

    latent = pd.array(rng.choice([12, 50, 100], n), dtype="Int16")
    latent[rng.random(n) < 0.3] = pd.NA
    score = rng.choice([0.5, 1.0, np.nan], n)
    return pd.DataFrame(
        {
            "word": pd.Series(rng.choice(["blue", "box", "é", "Zed", ""], n), dtype="str"),
            "latent": latent,
            "score": score,
            "flag": rng.random(n) < 0.5,
            "name": np.array(rng.choice(["a", "b", "c"], n), dtype=object),
            "value": rng.random(n),
        }
    )


@pytest.mark.parametrize("seed", range(30))
def test_key_order_check_agrees_with_sorting(seed):
    import numpy as np

    from udm.core.artifacts import in_key_order

    rng = np.random.default_rng(seed)
    df = _random_keyed_frame(rng, int(rng.integers(0, 40)))
    keys = list(rng.permutation(["word", "latent", "score", "flag", "name"])[: int(rng.integers(1, 6))])
    ordered = df.sort_values(keys, kind="mergesort", na_position="first").reset_index(drop=True)
    assert in_key_order(ordered, keys)
    # unsorted exactly when sorting would move a row
    moved = not df.reset_index(drop=True).equals(ordered)
    assert in_key_order(df, keys) is not moved


def test_order_table_of_a_sorted_frame_is_that_frame():
    import numpy as np

    df = _random_keyed_frame(np.random.default_rng(1), 500).rename(
        columns={"word": "language", "name": "token", "value": "category"}
    )
    df["category"] = df["category"].astype(str)
    ordered = artifacts.order_table(df, "concept_categories")
    assert ordered.equals(artifacts.order_table(ordered, "concept_categories"))
    assert ordered.equals(
        df[ordered.columns].sort_values(["language", "token"], kind="mergesort").reset_index(drop=True)
    )


@pytest.mark.parametrize("seed", range(5))
def test_an_arrow_table_is_written_like_its_frame(tmp_path, seed):
    """write_table takes a frame or its Arrow table (unsorted or sorted) and
    writes the same artifact; the key check runs on the Arrow columns."""
    import numpy as np
    import pyarrow as pa

    df = _random_keyed_frame(np.random.default_rng(seed), 300).rename(
        columns={"word": "language", "name": "token", "value": "category"}
    )
    df["category"] = df["category"].astype(str)
    write_table(df, tmp_path / "frame.parquet", "concept_categories")
    write_table(pa.Table.from_pandas(df, preserve_index=False), tmp_path / "arrow.parquet", "concept_categories")
    from_frame = artifacts.read_table(tmp_path / "frame.parquet", "concept_categories")
    assert from_frame.equals(artifacts.read_table(tmp_path / "arrow.parquet", "concept_categories"))
    assert from_frame.equals(artifacts.order_table(df, "concept_categories"))


def test_floats_are_written_without_a_dictionary(tmp_path):
    """Floats rarely repeat: a dictionary only costs time. Other columns keep one."""
    import numpy as np
    import pyarrow.parquet as pq

    rng = np.random.default_rng(0)
    n = 200
    df = pd.DataFrame(
        {
            "features": pd.Series(["kernel"] * n, dtype="str"),
            "fraction": rng.random(n),
            "fold": pd.Series(np.arange(n) % 4, dtype="int16"),
            "input": pd.Series(["features"] * n, dtype="str"),
            "latent_dim": pd.array([None] * n, dtype="Int16"),
            "vae_seed": pd.array([None] * n, dtype="Int16"),
            "columns": [["a", "b"]] * n,
            "mean": [rng.random(2) for _ in range(n)],
            "scale": [rng.random(2) for _ in range(n)],
        }
    ).sort_values(["fraction", "fold"], ignore_index=True)
    write_table(df, tmp_path / "s.parquet", "standardization")
    meta = pq.ParquetFile(tmp_path / "s.parquet").metadata.row_group(0)
    encodings = {meta.column(i).path_in_schema: meta.column(i).encodings for i in range(meta.num_columns)}
    assert "RLE_DICTIONARY" in encodings["input"]
    assert "RLE_DICTIONARY" in encodings["columns.list.element"]
    assert "RLE_DICTIONARY" not in encodings["fraction"]
    assert "RLE_DICTIONARY" not in encodings["mean.list.element"]
    back = artifacts.read_table(tmp_path / "s.parquet", "standardization")
    assert back[["features", "fraction", "fold", "input"]].equals(df[["features", "fraction", "fold", "input"]])
    assert all(np.array_equal(a, b) for a, b in zip(back["mean"], df["mean"]))


def test_reading_some_rows_is_selecting_them_after_reading_all(tmp_path):
    """`rows` filters before converting: equal values, None for null, and
    floats that YAML and Parquet spell differently (0.1 + 0.2 against 0.3)."""
    import numpy as np

    from udm.evaluation.scores import select

    rng = np.random.default_rng(3)
    n = 400
    latent = pd.array(rng.choice([12, 50], n), dtype="Int16")
    latent[rng.random(n) < 0.4] = pd.NA
    df = pd.DataFrame(
        {
            "fold": pd.Series(rng.integers(0, 3, n), dtype="int16"),
            "latent_dim": latent,
            "vae_seed": pd.array(rng.choice([0, 1], n), dtype="Int16"),
            "image_id": pd.Series([f"i{i:03d}" for i in range(n)], dtype="str"),
            "train": rng.choice([0.1 + 0.2, 0.7], n),
        }
    )
    write_table(df, tmp_path / "e.parquet", "embeddings")
    everything = artifacts.read_table(tmp_path / "e.parquet", "embeddings")
    for rows in ({"latent_dim": 50, "train": 0.3}, {"latent_dim": None, "fold": 1}, {"fold": 9}):
        some = artifacts.read_table(tmp_path / "e.parquet", "embeddings", rows=rows)
        expected = select(everything, **rows).reset_index(drop=True)
        assert len(some) == len(expected)
        assert some["image_id"].tolist() == expected["image_id"].tolist()


def _concept_categories(categories: list[object]) -> pd.DataFrame:
    n = len(categories)
    return pd.DataFrame(
        {
            "language": pd.Series(["en"] * n, dtype="str"),
            "token": pd.Series([f"w{i}" for i in range(n)], dtype="str"),
            "category": categories,
        }
    )


def test_read_arrow_checks_the_columns_and_reads_dictionaries(tmp_path):
    import pyarrow as pa

    write_table(_concept_categories(["color", "shape", "color"]), tmp_path / "c.parquet", "concept_categories")
    table = artifacts.read_arrow(tmp_path / "c.parquet", "concept_categories", dictionaries=["category"])
    assert pa.types.is_dictionary(table.schema.field("category").type)
    assert table.column("category").to_pylist() == ["color", "shape", "color"]
    assert not pa.types.is_dictionary(table.schema.field("token").type)
    with pytest.raises(artifacts.ArtifactError, match=r"c\.parquet: not a valid 'images' artifact, missing columns"):
        artifacts.read_arrow(tmp_path / "c.parquet", "images")


def test_files_of_one_artifact_are_read_as_one_table_if_their_types_agree(tmp_path):
    write_table(_concept_categories(["color", "shape"]), tmp_path / "a.parquet", "concept_categories")
    write_table(_concept_categories(["object"]), tmp_path / "b.parquet", "concept_categories")
    write_table(_concept_categories([1.5]), tmp_path / "c.parquet", "concept_categories")
    paths = [tmp_path / name for name in ("a.parquet", "b.parquet", "c.parquet")]
    both = artifacts.read_arrow_files(paths[:2], "concept_categories")
    assert both.column("category").to_pylist() == ["color", "shape", "object"]
    with pytest.raises(
        artifacts.ArtifactError, match=r"c\.parquet: 'concept_categories' column types differ .*category double"
    ):
        artifacts.read_arrow_files(paths, "concept_categories")


def test_every_rule_output_maps_to_its_rule():
    """`producing_rule` (named in the error for a broken artifact) agrees with
    the rules' output paths, so a new rule or a moved output cannot go stale."""
    import re
    from pathlib import Path

    rules_dir = Path(__file__).resolve().parents[1] / "workflow" / "rules"
    checked = 0
    for smk in sorted(rules_dir.glob("*.smk")):
        for block in re.split(r"^rule ", smk.read_text(), flags=re.M)[1:]:
            name = block.split(":", 1)[0].strip()
            output = re.search(r"^    output:\n(.*?)^    \w+:", block, flags=re.M | re.S)
            if output is None:
                continue
            # f-strings too: a stage's outputs with its fold directory (common.smk FOLD_DIR)
            for path in re.findall(r'f?"(results/\{\{?dataset\}\}?/[^"]+)"', output.group(1)):
                path = path.replace("{FOLD_DIR}", "").replace("{{", "{").replace("}}", "}")
                if Path(path).suffix not in (".parquet", ".pt", ""):  # tables, figures: never read back
                    continue
                filled = re.sub(r"\{[a-z]+\}", "x", path.replace("{dataset}", "d"))
                assert artifacts.producing_rule(filled) == name, (smk.name, path)
                checked += 1
    assert checked > 20


def test_a_truncated_artifact_names_the_file_and_the_rule_to_rerun(tmp_path):
    path = tmp_path / "results" / "d" / "tokens" / "en.parquet"
    path.parent.mkdir(parents=True)
    path.write_bytes(b"PAR1 truncated")
    for read in (lambda: artifacts.read_table(path, "tokens"), lambda: artifacts.read_metadata(path)):
        with pytest.raises(
            artifacts.ArtifactError, match=r"en\.parquet: cannot be read as Parquet.*--forcerun tokenize"
        ):
            read()
