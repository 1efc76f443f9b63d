"""The rerun matrix: one row per edit a user makes after a finished run, and the
exact set of rules the dry run then plans (docs/pipeline.md gives it in words).

Two finished runs serve every row, dry runs only:
- `tiny`: the tiny workflow with the example plug-in, final models and `predict`
  (conftest.py's `plugin_run`, shared with test_plugins.py), targets `all models
  predict`; config rows add an override file, code rows edit a module in a copy
  of the checkout (a moved checkout reruns nothing, its own row).
- `files`: a small dataset read from files (UW layout images, GLS descriptions in
  two languages, an annotation and a category table, an external feature table),
  run through its dataset, negatives and embeddings.

A row whose edit touches the working directory gets a copy of it (hard links,
the edited file written anew); the others share one. The dry runs run two at a
time in one fixture, each row's test checks its own set. A rule added to or
missing from a row's set fails the row. The named targets are left out of the
sets (they are planned whenever anything under them is).
"""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from dry_runs import planned_rules, run_snakemake
from test_ingest import feature_csv, gls_lines, uw_tree, write_gls

REPO = Path(__file__).resolve().parents[1]
DEFAULTS = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
TINY = yaml.safe_load((REPO / ".test" / "config" / "config.yaml").read_text())

TINY_TARGETS = ("all", "models", "predict")
FILES_TARGETS = ("dataset", "negatives", "embeddings")
TARGET_RULES = {*TINY_TARGETS, *FILES_TARGETS}
# the checkout as a user has it: what a copy must hold to run
CHECKOUT = ("Snakefile", "workflow", "config", "profiles")

# 3 classes x 6 instances, 2 views each: every class word is a testable concept
FILES_INSTANCES = {f"{cls}_{i}": cls for cls in ("apple", "bowl", "lemon") for i in range(1, 7)}


@dataclass
class Setup:
    """Where a row's dry run runs; an edit changes these files or adds config."""

    workdir: Path
    checkout: Path
    place: Path  # the row's own folder
    configs: list[str] = field(default_factory=list)

    def override(self, text: str) -> None:
        """A config override file merged over the run's config."""
        path = self.place / f"override_{len(self.configs)}.yaml"
        path.write_text(text)
        self.configs.append(str(path))


@dataclass(frozen=True)
class Row:
    name: str
    run: str  # "tiny" or "files"
    edit: Callable[[Setup], None]
    reruns: frozenset[str]
    own_workdir: bool = False  # the edit changes the working directory
    own_checkout: bool = False  # the edit changes the checkout (a moved copy)


# ---- edits


def config(text: str) -> Callable[[Setup], None]:
    return lambda s: s.override(text)


def module(relative: str) -> Callable[[Setup], None]:
    """A statement added to a library module (its syntax tree changes)."""

    def edit(s: Setup) -> None:
        path = s.checkout / "workflow" / "scripts" / "udm" / relative
        rewrite(path, path.read_text() + "\n_RERUN_MATRIX_EDIT = 1\n")

    return edit


def script(name: str) -> Callable[[Setup], None]:
    """A statement added to a rule script (workflow/scripts/<name>)."""

    def edit(s: Setup) -> None:
        path = s.checkout / "workflow" / "scripts" / name
        rewrite(path, path.read_text() + "\n_RERUN_MATRIX_EDIT = 1\n")

    return edit


def rewrite(path: Path, text: str | bytes) -> None:
    """New bytes in a new file (a hard-linked copy's source stays as it was)."""
    tmp = path.with_name(path.name + ".new")
    tmp.write_bytes(text if isinstance(text, bytes) else text.encode())
    os.replace(tmp, path)


def replace_in(relative: str, old: str, new: str) -> Callable[[Setup], None]:
    def edit(s: Setup) -> None:
        path = s.workdir / relative
        text = path.read_text()
        assert old in text, (relative, old)
        rewrite(path, text.replace(old, new, 1))

    return edit


def image_pixels(s: Setup) -> None:
    path = s.workdir / "rgbd" / "apple" / "apple_1" / "apple_1_1_1_crop.png"
    ok, png = cv2.imencode(".png", np.full((6, 5, 3), 37, np.uint8))
    assert ok
    rewrite(path, png.tobytes())


def touch_everything(s: Setup) -> None:
    """`touch` on every file of the checkout and of the working directory's
    inputs (config, plug-in, images, descriptions, tables) - not on the results,
    whose timestamps are Snakemake's."""
    made_by_the_run = {"results", "logs", ".snakemake"}
    roots = [s.checkout, *(p for p in s.workdir.iterdir() if p.name not in made_by_the_run)]
    for root in roots:
        files = [root] if root.is_file() else [p for p in root.rglob("*") if p.is_file()]
        for path in files:
            path.touch()


def nothing(s: Setup) -> None:
    pass


# ---- the rule sets the rows share

# the tables and figures the cross-validation's classifiers feed
SCORED = {
    "train_classifiers",
    "evaluate_predictions",
    "make_tables",
    "plot_figure",
    "tabulate_claims",
}
# what the tables feed: the figures and the claims table
TABLES = {"make_tables", "plot_figure", "tabulate_claims"}
# the final models and what applies them
FINAL_MODELS = {"train_final_models", "predict_words", "plot_predictions"}
# their calibration: their own cross-validation (the tiny config's has no UDM:
# its experiments pretrain no VAE of the final models' latent size)
CALIBRATION = {
    "cross_validate_final_models",
    "calibrate_final_models",
    "tabulate_calibration",
    "predict_words",
    "plot_predictions",
}
FINAL = FINAL_MODELS | CALIBRATION
TEXT = {"tokenize_descriptions", "select_negatives"}
LABELS = {"select_negatives", "select_final_negatives", "select_calibration_negatives"}
# the feature shards and their merge; the new images' shards (predict) read the same extractors
FEATURES = {"extract_features", "merge_features"}
NEW_FEATURES = "extract_new_features"
VISUAL = {"record_visual_inputs", *FEATURES}
VAES = {"record_instance_inputs", "pretrain_vae", "plot_contact_sheet"}


def S(*groups) -> frozenset[str]:
    out: set[str] = set()
    for g in groups:
        out |= {g} if isinstance(g, str) else set(g)
    return frozenset(out)


LABELS_MIN = DEFAULTS["labels"]["min_positive_instances"]
PVDM_EPOCHS = TINY["negatives"]["pvdm"]["epochs"]
VAE_EPOCHS = TINY["vae"]["epochs"]
FIGURES = "[f1_by_category, vae_loss, probability_matrix, f1_vs_labelled_examples]"

ROWS = [
    # ---- the data (files dataset; targets dataset, negatives, embeddings)
    Row("no_edit_files", "files", nothing, S()),
    # the text stages, not the VAEs nor the contact sheet (instance_inputs.txt is unchanged)
    Row("description_word", "files", replace_in("en.txt", "shiny 0", "glossy 0"), S("prepare_dataset", TEXT), True),
    Row("image_pixels", "files", image_pixels, S("prepare_dataset", TEXT, VISUAL, VAES), True),
    # every dataset table is rewritten: the text stages rerun too
    Row(
        "annotation_line",
        "files",
        replace_in("ann_en.txt", "apple/apple_1,red apple round", "apple/apple_1,green apple round"),
        S("prepare_dataset", TEXT),
        True,
    ),
    Row(
        "category_file",
        "files",
        replace_in("categories_es.csv", "shiny,colour", "shiny,shape"),
        S("prepare_dataset", TEXT),
        True,
    ),
    Row("touch_every_input_file", "files", touch_everything, S(), True, True),
    # ---- one key of each config section (tiny workflow; targets all, models, predict)
    Row("no_edit_tiny", "tiny", nothing, S()),
    Row("tokenize", "tiny", config("tokenize: {extra_keep_words: [zzz]}\n"), S(TEXT, LABELS, SCORED, FINAL)),
    Row("labels", "tiny", config(f"labels: {{min_positive_instances: {LABELS_MIN + 1}}}\n"), S(LABELS, SCORED, FINAL)),
    Row("negatives", "tiny", config(f"negatives: {{pvdm: {{epochs: {PVDM_EPOCHS + 1}}}}}\n"), S(LABELS, SCORED, FINAL)),
    Row(
        "features_kernel",
        "tiny",
        config("features: {kernel: {work_size: 96}}\n"),
        S(FEATURES, NEW_FEATURES, "pretrain_vae", SCORED, FINAL),
    ),
    # new shard files and their merge: the merged table has the same bytes, but a
    # new timestamp, so what reads it reruns too (docs/cluster.md)
    Row(
        "shard_size",
        "tiny",
        config("scale_out: {shard_images: 30}\n"),
        S(FEATURES, NEW_FEATURES, "pretrain_vae", SCORED, FINAL),
    ),
    # no experiment and no final model reads cnn features
    Row("features_cnn", "tiny", config("features: {cnn: {batch_size: 8}}\n"), S()),
    Row("vae", "tiny", config(f"vae: {{epochs: {VAE_EPOCHS + 1}}}\n"), S("pretrain_vae", SCORED, FINAL_MODELS)),
    Row("classifier", "tiny", config("classifier: {C: 2.0}\n"), S(SCORED, FINAL)),
    Row(
        "evaluation",
        "tiny",
        config("evaluation: {n_trials: 9}\n"),
        S("evaluate_predictions", TABLES),
    ),
    Row("figure_list", "tiny", config(f"experiments: {{tiny_table: {{figures: {FIGURES}}}}}\n"), S("plot_figure")),
    Row("predict", "tiny", config("predict: {words: [red, lemon]}\n"), S("predict_words", "plot_predictions")),
    # the final models' label rule: they and their calibration's cross-validation, not the experiments
    Row(
        "models_labels",
        "tiny",
        config("models: {labels: {min_share: 0.2}}\n"),
        S("select_final_negatives", "select_calibration_negatives", FINAL),
    ),
    # ---- one library module per stage, and a rule script (in a moved checkout)
    Row(
        "module_dataset",
        "tiny",
        module("data/folds.py"),
        # the new images' shards read the training images table (did it have depth?)
        S("prepare_dataset", TEXT, LABELS, VISUAL, VAES, SCORED, FINAL, NEW_FEATURES),
        own_checkout=True,
    ),
    Row("module_tokens", "tiny", module("text/tokenize.py"), S(TEXT, LABELS, SCORED, FINAL), own_checkout=True),
    Row("module_negatives", "tiny", module("text/negatives.py"), S(LABELS, SCORED, FINAL), own_checkout=True),
    Row(
        "module_features",
        "tiny",
        module("features/kernel.py"),
        # the platform record's fingerprints run the kernel features and the VAE
        S(FEATURES, NEW_FEATURES, "pretrain_vae", SCORED, FINAL, "record_platform"),
        own_checkout=True,
    ),
    Row(
        "module_embeddings",
        "tiny",
        module("models/embedding/vae.py"),
        S("pretrain_vae", SCORED, FINAL_MODELS, "record_platform"),
        own_checkout=True,
    ),
    Row("module_predictions", "tiny", module("models/training/driver.py"), S(SCORED, FINAL), own_checkout=True),
    Row(
        "module_metrics",
        "tiny",
        module("stages/evaluate_predictions.py"),
        S("evaluate_predictions", TABLES),
        own_checkout=True,
    ),
    Row(
        "module_tables",
        "tiny",
        module("report/experiment_tables.py"),
        S(TABLES),
        own_checkout=True,
    ),
    Row("module_figures", "tiny", module("report/experiment_figures.py"), S("plot_figure"), own_checkout=True),
    Row("module_contact_sheet", "tiny", module("report/contact_sheet.py"), S("plot_contact_sheet"), own_checkout=True),
    Row(
        "module_final_models",
        "tiny",
        module("models/deploy/final.py"),
        S("train_final_models", "predict_words", "plot_predictions"),
        own_checkout=True,
    ),
    Row(
        "module_calibration",
        "tiny",
        module("evaluation/calibration.py"),
        S("calibrate_final_models", "tabulate_calibration", "predict_words", "plot_predictions"),
        own_checkout=True,
    ),
    Row(
        "module_predict",
        "tiny",
        module("report/predict_tables.py"),
        S("predict_words", "plot_predictions"),
        own_checkout=True,
    ),
    Row("rule_script", "tiny", script("make_tables.py"), S("make_tables", "tabulate_claims"), own_checkout=True),
    # ---- a plug-in, the checkout, timestamps
    Row(
        "plugin_file",
        "tiny",
        replace_in("examples/plugins/nearest_centroid.py", "import numpy as np", "import numpy as np\n\nX_ = 1"),
        S(SCORED, FINAL),
        own_workdir=True,
    ),
    Row("checkout_moved", "tiny", nothing, S(), own_checkout=True),
    Row("touch_every_file", "tiny", touch_everything, S(), True, True),
]


# ---- the runs


def snakemake(checkout: Path, workdir: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    return run_snakemake(checkout / "Snakefile", workdir, *args, check=check)


def planned(result: subprocess.CompletedProcess) -> set[str]:
    return planned_rules(result.stdout + result.stderr, TARGET_RULES)


def files_dataset(d: Path) -> Path:
    """The files dataset and a config that runs it: 18 instances in the UW
    layout, GLS descriptions in en and es, an annotation (en) and a category
    table (es), an external feature table; 2 folds. Paths are relative to `d`."""
    uw_tree(d / "rgbd", FILES_INSTANCES)
    lines = gls_lines(FILES_INSTANCES)
    write_gls(d / "en.txt", lines)
    write_gls(d / "es.txt", lines)
    write_gls(d / "ann_en.txt", [f"{cls}/{inst},red {cls} round" for inst, cls in FILES_INSTANCES.items()])
    (d / "categories_es.csv").write_text("token,category\nred,colour\nshiny,colour\n")
    feature_csv(d / "features.csv", FILES_INSTANCES)
    spec = {
        "source": "files",
        "languages": ["en", "es"],
        "descriptions": {lang: {"path": f"{lang}.txt", "format": "gls"} for lang in ("en", "es")},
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
        "categories": {
            "en": {"path": "ann_en.txt", "format": "annotation"},
            "es": {"path": "categories_es.csv", "format": "table"},
        },
    }
    experiment = {
        "dataset": "files",
        "languages": ["en", "es"],
        "features": ["external"],
        "negatives": ["all"],
        "fractions": [1.0],
        "latent_dims": [4],
        "methods": ["lr", "udm"],
        "figures": [],
    }
    cfg = {
        "seed": 3,
        "cv": {"n_folds": 2},
        "datasets": {"files": spec},
        "vae": {"epochs": 3, "n_seeds": 1},
        "experiments": {"files_table": experiment},
        "run_experiments": ["files_table"],
    }
    path = d / "files.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def copy_checkout(target: Path) -> Path:
    target.mkdir(parents=True)
    for name in CHECKOUT:
        src = REPO / name
        if src.is_dir():
            shutil.copytree(src, target / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(src, target / name)
    return target


def linked_copy(src: Path, target: Path) -> Path:
    """A copy of a working directory whose files are hard links (edits write new files)."""
    shutil.copytree(src, target, symlinks=True, copy_function=os.link)
    return target


@pytest.fixture(scope="module")
def finished(plugin_run, tmp_path_factory):
    """Both finished runs, copied: {run: (workdir, config args, targets)}."""
    src, _, configs = plugin_run
    tiny = tmp_path_factory.mktemp("matrix_tiny") / "run"
    shutil.copytree(src, tiny, symlinks=True, copy_function=shutil.copy2)
    files = tmp_path_factory.mktemp("matrix_files") / "run"
    files.mkdir()
    files_config = files_dataset(files)
    snakemake(REPO, files, *FILES_TARGETS, "--configfile", str(files_config))
    runs = {
        "tiny": (tiny, configs, TINY_TARGETS),
        "files": (files, ["--configfile", str(files_config)], FILES_TARGETS),
    }
    return runs


@pytest.fixture(scope="module")
def plans(finished, tmp_path_factory) -> dict[str, set[str]]:
    """Every row's edit made, then its dry run, two at a time."""
    jobs = {}
    for row in ROWS:
        workdir, configs, targets = finished[row.run]
        place = tmp_path_factory.mktemp(row.name)
        checkout = copy_checkout(place / "checkout") if row.own_checkout else REPO
        if row.own_workdir:
            workdir = linked_copy(workdir, place / "run")
        setup = Setup(workdir, checkout, place)
        row.edit(setup)
        jobs[row.name] = (checkout, workdir, [*targets, *configs, *setup.configs, "-n"])
    with ThreadPoolExecutor(max_workers=2) as pool:
        futures = {name: pool.submit(snakemake, *job[:2], *job[2]) for name, job in jobs.items()}
        return {name: planned(f.result()) for name, f in futures.items()}


@pytest.mark.parametrize("row", ROWS, ids=[r.name for r in ROWS])
def test_rerun_matrix(row: Row, plans):
    got = plans[row.name]
    added, missing = sorted(got - row.reruns), sorted(row.reruns - got)
    assert not added and not missing, f"{row.name}: planned {sorted(got)}; not expected {added}; missing {missing}"
