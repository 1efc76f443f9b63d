"""The catalogue of bad inputs: one row per case, what it builds, the verdict
(error / warning / accepted) and the words the message must hold.

Most rows call the library directly (milliseconds each); each family has one
representative run of the workflow on a small files dataset at the end (`E2E`).
Families the other test modules already cover in depth are listed in
`COVERED_ELSEWHERE` by test name (a test here checks those tests still exist).
A new input check adds a row to `CASES`.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import subprocess
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest
import yaml
from dry_runs import planned_rules, run_snakemake
from test_ingest import INSTANCES, feature_csv, gls_lines, uw_spec, uw_tree, write_bytes, write_gls

from udm.core.artifacts import ArtifactError, read_metadata, read_table
from udm.core.errors import InputError, NotWritableError
from udm.core.yaml_syntax import check_yaml_syntax
from udm.data.folds import assign_folds
from udm.data.ingest.assemble import ingest_dataset
from udm.data.ingest.textio import read_text
from udm.data.synthetic.params import check_synthetic_datasets
from udm.data.table_header import table_fits

REPO = Path(__file__).resolve().parents[1]
TINY_CONFIG = REPO / ".test" / "config" / "config.yaml"
TINY = yaml.safe_load(TINY_CONFIG.read_text())
DEFAULTS = yaml.safe_load((REPO / "config" / "config.yaml").read_text())


@dataclass(frozen=True)
class Case:
    name: str
    family: str
    build: Callable[[Path], Callable[[], object]]  # writes the input under a folder; returns the call to judge
    verdict: str  # "error", "warning" or "accepted"
    words: tuple[str, ...] = ()  # in the error / warning message (every one)


# ---- builders: each writes one bad input into `d` and returns the call that reads it


def _uw(d: Path, spec: dict | None = None, lines: list[str] | None = None) -> dict:
    uw_tree(d / "rgbd")
    write_gls(d / "en.txt", lines if lines is not None else gls_lines())
    return spec or uw_spec()


def ingest(d: Path, spec: dict) -> Callable[[], object]:
    return lambda: ingest_dataset(spec, ["en"], base_dir=d)


def utf16_description(d: Path, bom: bool = False):
    spec = _uw(d)
    text = "\n".join(gls_lines()) + "\n"
    write_bytes(d / "en.txt", ("\ufeff" if bom else "").encode("utf-16-le") + text.encode("utf-16-le"))
    return ingest(d, spec)


def utf16_be_description(d: Path):
    _uw(d)
    write_bytes(d / "en.txt", ("\n".join(gls_lines()) + "\n").encode("utf-16-be"))
    return lambda: read_text(d / "en.txt")


def latin1_description(d: Path):
    spec = _uw(d)
    write_bytes(d / "en.txt", ("\n".join(gls_lines()) + "\napple/apple_1,un caf\xe9 rouge\n").encode("latin-1"))
    return ingest(d, spec)


def utf8_bom_description(d: Path):
    spec = _uw(d)
    write_gls(d / "en.txt", gls_lines(), bom=True)
    return ingest(d, spec)


def nul_in_description(d: Path):
    lines = gls_lines()
    lines[1] = lines[1].replace("red", "re\x00d")
    spec = _uw(d, lines=lines)
    return ingest(d, spec)


def no_comma_line(d: Path):
    spec = _uw(d, lines=[*gls_lines(), "apple/apple_1 no comma"])
    return ingest(d, spec)


def unknown_id_line(d: Path):
    spec = _uw(d, lines=[*gls_lines(), "apple/apple_9,a red apple"])
    return ingest(d, spec)


def annotation(lines: list[str]):
    def build(d: Path):
        spec = _uw(d, uw_spec(categories={"en": {"path": "ann.txt", "format": "annotation"}}))
        write_gls(d / "ann.txt", lines)

        def call():
            gt = ingest_dataset(spec, ["en"], base_dir=d)["ground_truth"].set_index("instance_id")
            return gt.loc["apple_1", ["colour", "object", "shape"]].tolist()

        return call

    return build


def bare_annotation_without_class(d: Path):
    """Feature table only, bare description ids and class_regex absent: no class
    is known for `apple_1` when the annotation line is read."""
    feature_csv(d / "features.csv")
    text = "id,text\n" + "".join(f"{i},a red thing\n" for i in INSTANCES)
    write_bytes(d / "en.csv", text.encode())
    spec = {
        "source": "files",
        "descriptions": {"en": {"path": "en.csv", "format": "table"}},
        "features": {
            "path": "features.csv",
            "id_column": "image_name",
            "instance_regex": r"^(?P<instance>.+)_\d+_\d+$",
            "groups": {"object": r"^feature_\d+$"},
        },
        "categories": {"en": {"path": "ann.txt", "format": "annotation"}},
    }
    write_gls(d / "ann.txt", ["apple_1,apple red ellipsoid"])
    return ingest(d, spec)


def image_change(victim: str, image: np.ndarray, **images_keys):
    def build(d: Path):
        spec = _uw(d)
        spec["images"].update(images_keys)
        assert cv2.imwrite(str(d / "rgbd" / victim), image)
        return ingest(d, spec)

    return build


def truncated_png(d: Path):
    spec = _uw(d)
    path = d / "rgbd" / "apple" / "apple_1" / "apple_1_1_1_crop.png"
    path.write_bytes(path.read_bytes()[:30])
    return ingest(d, spec)


def synthetic_folds(n_folds: int):
    def build(d: Path):
        datasets = {"tiny": {"source": "synthetic", **TINY["datasets"]["tiny"]}}
        return lambda: check_synthetic_datasets(datasets, n_folds)

    return build


def file_folds(n_folds: int):
    def build(d: Path):
        spec = _uw(d)
        return lambda: assign_folds(ingest_dataset(spec, ["en"], base_dir=d)["instances"], n_folds, seed=0)

    return build


def truncated_artifact(read: str):
    def build(d: Path):
        path = d / "results" / "d" / "features" / "kernel.parquet"
        path.parent.mkdir(parents=True)
        path.write_bytes(b"PAR1\x00\x01 cut off here")
        if read == "metadata":
            return lambda: read_metadata(path)
        return lambda: read_table(path, "feature_table")

    return build


def predict_table(columns: list[str], feature_set: str, train: list[str] | None = None):
    def build(d: Path):
        def call():
            why = table_fits(columns, feature_set, train)
            if why:
                raise InputError(d / "new.csv", f"predict.features: {why}")

        return call

    return build


def no_testable_concept(d: Path):
    """3 classes x 4 instances, 2 folds: the words frequent enough to be concepts
    are used by every test instance of their fold or by none (the defect of a
    crash in the evaluation, after training)."""
    from udm.text.negatives import labels_and_negatives_by_fraction
    from udm.text.tokenize import keep_words_with, tokenize_descriptions

    instances = pd.DataFrame(
        {"instance_id": [f"{c}_{i}" for c in ("apple", "bowl", "lemon") for i in range(1, 5)]}
    ).assign(**{"class": lambda t: t["instance_id"].str.split("_").str[0]})
    folds = assign_folds(instances, 2, seed=0)
    fold_of = dict(zip(folds["instance_id"], folds["fold"]))
    rows, k = [], 0
    for inst, cls in zip(instances["instance_id"], instances["class"]):
        word = "shiny" if fold_of[inst] == 0 or (k := k + 1) <= 3 else "dull"
        rows += [(f"{inst}#{j}", inst, "en", "a", f"a {word} {cls}") for j in range(2)]
    descriptions = pd.DataFrame(rows, columns=["description_id", "instance_id", "language", "annotator", "text"])
    tokens = tokenize_descriptions(descriptions, "en", stem=False, keep_words=keep_words_with([]))
    labels = {**DEFAULTS["labels"], "min_positive_instances": 3}
    return lambda: list(
        labels_and_negatives_by_fraction(
            tokens,
            folds,
            descriptions,
            [1.0],
            0,
            label_params=labels,
            pvdm_params=DEFAULTS["negatives"]["pvdm"],
            keep_fraction=0.5,
            strategies=["all"],
            map_units=map,
        )
    )


def feature_set_twice(d: Path):
    from udm.core.plan import load_experiments

    experiment = {**TINY["experiments"]["tiny_table"], "features": ["kernel+kernel"]}
    config = {**TINY, "experiments": {"tiny_table": experiment}, "run_experiments": ["tiny_table"]}
    config["datasets"] = {"tiny": {"source": "synthetic", **TINY["datasets"]["tiny"]}}
    return lambda: load_experiments(config)


def description_folder(d: Path):
    spec = _uw(d)
    (d / "en.txt").unlink()
    (d / "en.txt").mkdir()
    return ingest(d, spec)


def bom_mid_file(d: Path):
    lines = gls_lines()
    lines[2] = "\ufeff" + lines[2]
    spec = _uw(d, lines=lines)
    return ingest(d, spec)


def empty_predict_folder(d: Path):
    from udm.data.ingest.manifest import check_image_folder

    (d / "new").mkdir()
    images = {"root": str(d / "new"), "rgb_pattern": "{class}/{instance}/{image}_rgb.png"}
    return lambda: check_image_folder(images, "predict.images")


def broken_yaml(d: Path):
    path = d / "config.yaml"
    path.write_text("datasets:\n  mine:\n    source: files\n    languages: [en\n")
    return lambda: check_yaml_syntax(path)


def read_only_results(d: Path):
    from udm.core.artifacts import write_text_atomic

    folder = d / "results"
    folder.mkdir()
    folder.chmod(0o555)
    if os.access(folder, os.W_OK):  # root writes a read-only folder anyway
        pytest.skip("run as root: a read-only folder is writable")
    return lambda: write_text_atomic("{}\n", folder / "summary.json")


def wordless_instance(d: Path):
    from udm.core.artifacts import write_table
    from udm.stages.tokenize_descriptions import main

    texts = {"apple_1": "a red apple", "apple_2": "it is the ...", "bowl_1": "a blue bowl"}
    descriptions = pd.DataFrame(
        {
            "description_id": [f"{i}#0" for i in texts],
            "instance_id": list(texts),
            "language": "en",
            "annotator": "a",
            "text": list(texts.values()),
        }
    )
    write_table(descriptions, d / "descriptions.parquet", "descriptions")
    outputs = {"tokens": d / "tokens.parquet", "mentions": d / "mentions.parquet"}
    params = {"tokenize": {"stem": False, "extra_keep_words": []}}
    return lambda: main(
        inputs={"descriptions": d / "descriptions.parquet"}, outputs=outputs, params=params, wildcards={"lang": "en"}
    )


GREY = np.full((6, 5), 90, np.uint8)
RGB_PATH = "apple/apple_1/apple_1_1_1_crop.png"
DEPTH_PATH = "apple/apple_1/apple_1_1_1_depthcrop.png"
BLANK = np.zeros((6, 5), np.uint16)

CASES = [
    # text encoding
    Case("utf16_le_no_bom", "encoding", utf16_description, "error", ("en.txt", "not UTF-8 (looks like UTF-16 LE)")),
    Case(
        "utf16_with_bom",
        "encoding",
        lambda d: utf16_description(d, bom=True),
        "error",
        ("not UTF-8", "UTF-16 LE, with a byte-order mark"),
    ),
    Case("utf16_be_no_bom", "encoding", utf16_be_description, "error", ("not UTF-8 (looks like UTF-16 BE)",)),
    Case("latin1", "encoding", latin1_description, "error", ("en.txt:9:", "invalid UTF-8", "save the file as UTF-8")),
    Case("utf8_bom", "encoding", utf8_bom_description, "accepted"),
    Case("bom_mid_file", "encoding", bom_mid_file, "error", ("en.txt:3:", "byte-order mark (U+FEFF) in the middle")),
    # description lines
    Case("nul_byte", "descriptions", nul_in_description, "warning", ("en.txt", "NUL byte", "line(s) 2")),
    Case("no_comma", "descriptions", no_comma_line, "error", ("en.txt:9:", "no comma")),
    Case("unknown_id", "descriptions", unknown_id_line, "error", ("en.txt:9:", "'apple_9'", "no known instance")),
    Case(
        "description_path_folder", "descriptions", description_folder, "error", ("en.txt:", "is a folder, not a file")
    ),
    Case(
        "wordless_instance",
        "descriptions",
        wordless_instance,
        "warning",
        ("1 instance(s) whose descriptions hold only stop words or punctuation", "apple_2"),
    ),
    # annotations
    Case(
        "bare_id_object_first",
        "annotation",
        annotation(["apple_1,apple red ellipsoid"]),
        "accepted",
        ("red", "apple", "ellipsoid"),
    ),
    Case(
        "bare_id_no_known_class",
        "annotation",
        bare_annotation_without_class,
        "error",
        ("ann.txt:1:", "no '<class>/' prefix", "write '<class>/apple_1'"),
    ),
    Case(
        "words_without_class_name",
        "annotation",
        annotation(["apple/apple_1,orange ellipsoid"]),
        "warning",
        ("ann.txt:1", "do not name the class 'apple'"),
    ),
    Case("one_word", "annotation", annotation(["apple/apple_1,apple"]), "error", ("ann.txt:1:", "at least two words")),
    # images
    Case(
        "blank_depth",
        "images",
        image_change(DEPTH_PATH, BLANK),
        "error",
        ("apple_1_1_1_depthcrop.png", "all zeros", "images.allow_blank_depth"),
    ),
    Case(
        "blank_depth_allowed",
        "images",
        image_change(DEPTH_PATH, BLANK, allow_blank_depth=True),
        "warning",
        ("1 depth map(s) are all zeros", "apple_1_1_1_depthcrop.png"),
    ),
    Case("grey_rgb", "images", image_change(RGB_PATH, GREY), "warning", ("one grey channel", "apple_1_1_1_crop.png")),
    Case(
        "grey_rgb_headers",
        "images",
        image_change(RGB_PATH, GREY, verify="exists"),
        "warning",
        ("one grey channel", "apple_1_1_1_crop.png"),
    ),
    Case(
        "8bit_depth",
        "images",
        image_change(DEPTH_PATH, np.full((6, 5), 200, np.uint8)),
        "error",
        ("apple_1_1_1_depthcrop.png", "8-bit", "16-bit"),
    ),
    Case("truncated_png", "images", truncated_png, "error", ("apple_1_1_1_crop.png", "cannot be read")),
    Case(
        "depth_saturated",
        "images",
        image_change(DEPTH_PATH, np.full((6, 5), 65535, np.uint16)),
        "warning",
        ("1 depth map(s) vary by less than 5 mm", "apple_1_1_1_depthcrop.png", "saturated at 65535"),
    ),
    Case(
        "depth_in_metres",
        "images",
        image_change(DEPTH_PATH, (np.arange(30).reshape(6, 5) % 3).astype(np.uint16)),
        "warning",
        ("vary by less than 5 mm", "depth in metres", "apple_1_1_1_depthcrop.png"),
    ),
    # cross-validation folds
    Case(
        "n_folds_too_large_synthetic",
        "folds",
        synthetic_folds(13),
        "error",
        ("cv.n_folds=13", "24 instances", "largest workable value is 12"),
    ),
    Case("n_folds_largest_synthetic", "folds", synthetic_folds(12), "accepted"),
    Case(
        "n_folds_too_large_files",
        "folds",
        file_folds(3),
        "error",
        ("cv.n_folds=3", "4 instances", "largest workable value is 2"),
    ),
    Case("n_folds_files", "folds", file_folds(2), "accepted"),
    Case(
        "no_testable_concept",
        "folds",
        no_testable_concept,
        "error",
        ("none can be tested in any fold", "12 instances in 2 folds (cv.n_folds)", "labels.min_positive_instances = 3"),
    ),
    # config
    Case(
        "feature_set_twice",
        "config",
        feature_set_twice,
        "error",
        ("experiments.tiny_table.features", "'kernel+kernel' names a feature set twice"),
    ),
    Case(
        "yaml_syntax",
        "config",
        broken_yaml,
        "error",
        ("config.yaml:5:1:", "not valid YAML", "while parsing a flow sequence from line 4"),
    ),
    # intermediate artifacts
    Case(
        "truncated_parquet",
        "artifacts",
        truncated_artifact("table"),
        "error",
        ("kernel.parquet", "truncated or corrupt", "--forcerun merge_features"),
    ),
    Case(
        "truncated_parquet_metadata",
        "artifacts",
        truncated_artifact("metadata"),
        "error",
        ("kernel.parquet", "--forcerun merge_features"),
    ),
    # predict feature tables
    Case(
        "predict_table_no_set_fits",
        "predict",
        predict_table(["foo", "bar"], "kernel"),
        "error",
        ("column 'foo' is not a 'kernel' feature column",),
    ),
    Case(
        "predict_table_lacks_a_group",
        "predict",
        predict_table(["color__0", "shape__0"], "kernel"),
        "error",
        ("no column of group 'object'",),
    ),
    Case(
        "predict_table_external_columns",
        "predict",
        predict_table(["f_1", "f_0"], "external", ["f_0", "f_1"]),
        "error",
        ("not those of the training feature table",),
    ),
    Case(
        "predict_empty_image_folder",
        "predict",
        empty_predict_folder,
        "error",
        ("predict.images.root holds no file matching", "no new images to predict"),
    ),
    Case(
        "read_only_results",
        "artifacts",
        read_only_results,
        "error",
        ("summary.json: cannot write", "the results folder must be writable"),
    ),
    Case("predict_table_kernel", "predict", predict_table(["color__0", "shape__0", "object__0"], "kernel"), "accepted"),
]

# families the other modules test case by case (verdict: error naming file and line / key)
COVERED_ELSEWHERE = {
    "test_ingest.py": [
        "test_gls_line_without_comma",
        "test_gls_id_not_class_slash_instance",
        "test_gls_id_naming_no_known_instance",
        "test_invalid_utf8_names_line",
        "test_missing_depth_file",
        "test_depth_file_without_rgb",
        "test_unreadable_png",
        "test_instance_with_images_but_no_descriptions",
        "test_class_conflict_between_folder_and_description",
        "test_language_without_description_file",
        "test_unknown_spec_key",
        "test_table_missing_text_column",
        "test_table_ragged_row",
        "test_feature_csv_bad_cell",
        "test_feature_csv_duplicate_ids",
        "test_feature_id_not_matching_instance_regex",
        "test_feature_parquet_nan_names_row",
        "test_feature_column_in_no_group_or_two",
        "test_feature_ids_without_image_files",
        "test_category_table_bad_category",
        "test_annotation_bad_line",
        "test_8bit_depth_png_is_an_error_not_millimetres",
        "test_3_channel_depth_png_is_caught_at_ingestion",
        "test_depth_of_another_size_than_its_rgb_view_is_an_error",
        "test_duplicate_column_headers_in_a_feature_csv",
        "test_duplicate_column_names_in_a_feature_parquet",
        "test_all_constant_feature_table_is_an_error",
        "test_header_only_feature_table_is_reported_as_such",
    ],
    "test_config.py": ["test_bad_key_is_rejected_with_its_name", "test_plan_rejects_unknown_dataset_and_language"],
    "test_folds.py": ["test_a_fold_without_instances_is_an_error"],
    "test_predict.py": [
        "test_predict_config_defaults_and_errors",
        "test_column_check_names_the_first_missing_extra_or_misplaced_column",
    ],
    "test_artifacts.py": ["test_a_truncated_artifact_names_the_file_and_the_rule_to_rerun"],
}


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_catalogue(case: Case, tmp_path, caplog):
    call = case.build(tmp_path)
    with caplog.at_level(logging.WARNING):
        if case.verdict == "error":
            with pytest.raises((InputError, ArtifactError, NotWritableError)) as info:
                call()
            text = str(info.value)
        else:
            result = call()
            warnings = [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
            text = "\n".join(warnings)
            if case.verdict == "accepted":
                assert not warnings, warnings
                text = " ".join(map(str, result)) if isinstance(result, list) else ""
            else:
                assert warnings, "expected a warning"
    for word in case.words:
        assert word in text, f"{word!r} not in: {text}"


def test_every_family_has_an_end_to_end_run():
    assert {c.family for c in CASES} <= set(E2E)


def test_covered_elsewhere_still_exist():
    for module, names in COVERED_ELSEWHERE.items():
        source = (REPO / "tests" / module).read_text()
        for name in names:
            assert f"def {name}(" in source, f"{module}::{name} is gone: move its case here"


def test_warnings_are_counted_in_the_dataset_summary(tmp_path):
    """grey RGB, allowed blank depth and NUL bytes: counts in summary.json's source summary."""
    lines = gls_lines()
    lines[0] = lines[0].replace("red", "r\x00ed")
    spec = _uw(tmp_path, lines=lines)
    spec["images"]["allow_blank_depth"] = True
    cv2.imwrite(str(tmp_path / "rgbd" / RGB_PATH), GREY)
    cv2.imwrite(str(tmp_path / "rgbd" / DEPTH_PATH), BLANK)
    summary = ingest_dataset(spec, ["en"], base_dir=tmp_path)["summary"]
    assert summary["grey_rgb_images"] == 1 and summary["blank_depth_maps"] == 1
    assert summary["descriptions"]["en"]["nul_bytes"] == 1


# ---- one workflow run per family, on a small files dataset ------------------------


def snakemake(workdir: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    return run_snakemake(REPO / "Snakefile", workdir, *args, check=check)


def planned(result: subprocess.CompletedProcess) -> set[str]:
    return planned_rules(result.stdout + result.stderr, {"features"})


def mini_dataset(d: Path, annotation_lines: list[str] | None = None) -> Path:
    """4 instances in the UW layout, GLS descriptions and an external feature
    table; a config running only its feature stage (2 folds). Paths relative to
    the working directory `d`, so a copy of it is the same run."""
    uw_tree(d / "rgbd")
    write_gls(d / "en.txt", gls_lines())
    feature_csv(d / "features.csv")
    spec = {
        "source": "files",
        "languages": ["en"],
        "descriptions": {"en": {"path": "en.txt", "format": "gls"}},
        "images": {
            "root": "rgbd",
            "rgb_pattern": "{class}/{instance}/{image}_crop.png",
            "depth_pattern": "{class}/{instance}/{image}_depthcrop.png",
        },
        "features": {
            "path": "features.csv",
            "id_column": "image_name",
            "instance_regex": r"^(?P<instance>.+)_\d+_\d+$",
            "groups": {"external": r"^feature_\d+$"},
        },
    }
    if annotation_lines:
        write_gls(d / "ann.txt", annotation_lines)
        spec["categories"] = {"en": {"path": "ann.txt", "format": "annotation"}}
    config = {
        "seed": 3,
        "cv": {"n_folds": 2},
        "datasets": {"mini": spec},
        "experiments": {
            "mini_table": {
                "dataset": "mini",
                "languages": ["en"],
                "features": ["external"],
                "negatives": ["all"],
                "fractions": [1.0],
                "latent_dims": [4],
                "methods": ["lr"],
            }
        },
        "run_experiments": ["mini_table"],
    }
    path = d / "mini.yaml"
    path.write_text(yaml.safe_dump(config))
    return path


def rewrite_keeping_mtime(path: Path, write: Callable[[Path], object]) -> None:
    """New bytes, old timestamps: as `cp -p`, `rsync -a` or `tar x` leave a file."""
    st = path.stat()
    write(path)
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns))


@pytest.fixture(scope="module")
def mini_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("mini")
    config = mini_dataset(d)
    snakemake(d, "features", "--configfile", str(config))
    return d, config


def copy_run(mini_run, tmp_path) -> tuple[Path, Path]:
    src, _ = mini_run
    d = tmp_path / "run"
    shutil.copytree(src, d, symlinks=True, copy_function=shutil.copy2)
    # the copy has new ctimes: one dry run refreshes the digest cache (nothing reruns)
    assert planned(snakemake(d, "features", "-n", "--configfile", str(d / "mini.yaml"))) == set()
    return d, d / "mini.yaml"


def e2e_encoding(mini_run, tmp_path):
    d, config = copy_run(mini_run, tmp_path)
    text = (d / "en.txt").read_text(encoding="utf-8")
    (d / "en.txt").write_bytes(text.encode("utf-16-le"))
    result = snakemake(d, "features", "--configfile", str(config), check=False)
    assert result.returncode != 0
    assert "en.txt: file is not UTF-8 (looks like UTF-16 LE)" in result.stderr


def e2e_descriptions(mini_run, tmp_path):
    d, config = copy_run(mini_run, tmp_path)
    rewrite_keeping_mtime(d / "en.txt", lambda p: p.write_text(p.read_text().replace("red", "re\x00d", 1)))
    snakemake(d, "features", "--configfile", str(config))
    summary = json.loads((d / "results" / "mini" / "dataset" / "summary.json").read_text())
    assert summary["descriptions"]["en"]["nul_bytes"] == 1
    assert "NUL byte" in (d / "logs" / "mini" / "prepare_dataset.log").read_text()


def e2e_annotation(mini_run, tmp_path):
    d, config = copy_run(mini_run, tmp_path)
    mini_dataset(d, ["apple_1,apple red ellipsoid"])
    snakemake(d, "features", "--configfile", str(config))
    gt = read_table(d / "results" / "mini" / "dataset" / "ground_truth.parquet", "ground_truth")
    assert gt.set_index("instance_id").loc["apple_1", ["colour", "object", "shape"]].tolist() == [
        "red",
        "apple",
        "ellipsoid",
    ]


def e2e_images(mini_run, tmp_path):
    d, config = copy_run(mini_run, tmp_path)
    cv2.imwrite(str(d / "rgbd" / DEPTH_PATH), BLANK)
    result = snakemake(d, "features", "--configfile", str(config), check=False)
    assert result.returncode != 0 and "depth map is all zeros" in result.stderr
    cv2.imwrite(str(d / "rgbd" / DEPTH_PATH), np.full((6, 5), 1100, np.uint16))
    cv2.imwrite(str(d / "rgbd" / RGB_PATH), GREY)
    snakemake(d, "features", "--configfile", str(config))
    summary = json.loads((d / "results" / "mini" / "dataset" / "summary.json").read_text())
    assert summary["grey_rgb_images"] == 1


def e2e_folds(mini_run, tmp_path):
    folds = tmp_path / "folds.yaml"
    folds.write_text("cv:\n  n_folds: 13\n")
    result = snakemake(tmp_path, "-n", "--configfile", str(TINY_CONFIG), str(folds), check=False)
    assert result.returncode != 0
    text = result.stdout + result.stderr  # an error at parse time
    assert "cv.n_folds=13 is too large for dataset 'tiny' (24 instances)" in text
    assert "largest workable value is 12" in text


def e2e_artifacts(mini_run, tmp_path):
    d, config = copy_run(mini_run, tmp_path)
    images = d / "results" / "mini" / "dataset" / "images.parquet"
    rewrite_keeping_mtime(images, lambda p: p.write_bytes(p.read_bytes()[:40]))
    result = snakemake(d, "features", "--forcerun", "extract_features", "--configfile", str(config), check=False)
    assert result.returncode != 0
    assert "images.parquet: cannot be read as Parquet" in result.stderr
    assert "snakemake --forcerun prepare_dataset" in result.stderr
    assert "Traceback" not in (d / "logs" / "mini" / "extract_features" / "external" / "0-end.log").read_text()


def e2e_predict(mini_run, tmp_path):
    (tmp_path / "bad.csv").write_text("image_id,foo\na,1\n")
    predict = tmp_path / "predict.yaml"
    predict.write_text(
        yaml.safe_dump(
            {"predict": {"name": "t", "dataset": "tiny", "features": {"path": "bad.csv", "id_column": "image_id"}}}
        )
    )
    result = snakemake(tmp_path, "predict", "-n", "--configfile", str(TINY_CONFIG), str(predict), check=False)
    assert result.returncode != 0
    text = result.stdout + result.stderr  # an error at parse time
    assert "bad.csv: predict.features: the 'kernel' final models cannot read this table" in text


def e2e_config(mini_run, tmp_path):
    twice = tmp_path / "twice.yaml"
    twice.write_text("experiments:\n  tiny_table:\n    features: [kernel+kernel]\n")
    result = snakemake(tmp_path, "-n", "--configfile", str(TINY_CONFIG), str(twice), check=False)
    assert result.returncode != 0
    text = result.stdout + result.stderr  # an error at parse time
    assert "config key 'experiments.tiny_table.features': 'kernel+kernel' names a feature set twice" in text


E2E = {
    "config": e2e_config,
    "encoding": e2e_encoding,
    "descriptions": e2e_descriptions,
    "annotation": e2e_annotation,
    "images": e2e_images,
    "folds": e2e_folds,
    "artifacts": e2e_artifacts,
    "predict": e2e_predict,
}


@pytest.mark.parametrize("family", sorted(E2E))
def test_family_end_to_end(family, mini_run, tmp_path):
    E2E[family](mini_run, tmp_path)


# ---- inputs known by content (issue 33, item 2) ------------------------------------


def test_content_not_timestamps_decides_what_reruns(mini_run, tmp_path):
    d, config = copy_run(mini_run, tmp_path)

    def plan():
        return planned(snakemake(d, "features", "-n", "--configfile", str(config)))

    # a touch changes no byte: nothing reruns
    for path in (d / "en.txt", d / "features.csv", d / "rgbd" / RGB_PATH):
        path.touch()
    assert plan() == set()
    # a description edited, its mtime restored: the dataset stage only, not the features
    rewrite_keeping_mtime(d / "en.txt", lambda p: p.write_text(p.read_text().replace("shiny 0", "glossy 0", 1)))
    assert plan() == {"prepare_dataset"}
    snakemake(d, "features", "--configfile", str(config))
    assert plan() == set()
    # an image rewritten with other pixels at the same size and mtime: dataset and features
    rewrite_keeping_mtime(d / "rgbd" / RGB_PATH, lambda p: cv2.imwrite(str(p), np.full((6, 5, 3), 101, np.uint8)))
    assert plan() == {"prepare_dataset", "record_visual_inputs", "extract_features", "merge_features"}
    # the feature table edited, mtime restored: the same
    snakemake(d, "features", "--configfile", str(config))
    rewrite_keeping_mtime(d / "features.csv", lambda p: p.write_text(p.read_text().replace("0.1", "0.2", 1)))
    assert plan() == {"prepare_dataset", "record_visual_inputs", "extract_features", "merge_features"}
