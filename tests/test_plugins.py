"""A plug-in as a user writes one (examples/plugins/nearest_centroid.py), in the
tiny workflow (.test/config/plugin.yaml): trained, scored on the paper's
protocol, tabled (paired against UDM and LR), saved as final models and used
by `predict`; editing it reruns its classifier jobs and what follows, nothing
else; a plug-in that raises stops its job with one message and no results."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

from udm.core.artifacts import read_table
from udm.data.synthetic.generate import generate_synthetic

REPO = Path(__file__).resolve().parents[1]
TINY_CONFIG = REPO / ".test" / "config" / "config.yaml"
PLUGIN_CONFIG = REPO / ".test" / "config" / "plugin.yaml"
EMBEDDING_CONFIG = REPO / ".test" / "config" / "plugin_embedding.yaml"
TINY = yaml.safe_load(TINY_CONFIG.read_text())
LAYOUT = {
    "root": "new_objects",
    "rgb_pattern": "{class}/{instance}/{image}_rgb.png",
    "depth_pattern": "{class}/{instance}/{image}_depth.png",
}


def snakemake(workdir: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "snakemake", "--cores", "2", "--snakefile", str(REPO / "Snakefile")]
    cmd += ["--directory", str(workdir), *args]
    result = subprocess.run(cmd, capture_output=True, text=True, cwd=workdir)
    if check and result.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}")
    return result


def with_plugin(workdir: Path, name: str = "nearest_centroid") -> Path:
    """An example plug-in under the working directory, where the config's import path finds it."""
    target = workdir / "examples" / "plugins" / f"{name}.py"
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy(REPO / "examples" / "plugins" / f"{name}.py", target)
    return target


# every target of the tiny workflow with the plug-in: what the run below finishes
TARGETS = ("all", "models", "predict")


def finished_plugin_run(workdir: Path) -> tuple[Path, Path, list[str]]:
    """The tiny workflow with the plug-in, final models and `predict` on new
    images, run to completion in `workdir`: (workdir, the plug-in's file, the
    --configfile arguments). conftest.py's `plugin_run` runs it once for every
    module that reads it."""
    plugin = with_plugin(workdir)
    generate_synthetic(TINY["datasets"]["tiny"]["synthetic"], ["en"], TINY["seed"] + 1000, workdir / "new_objects")
    predict = workdir / "predict.yaml"
    spec = {"name": "fresh", "dataset": "tiny", "images": LAYOUT, "method": "centroid", "words": ["red", "banana"]}
    predict.write_text(yaml.safe_dump({"predict": spec}))
    configs = ["--configfile", str(TINY_CONFIG), str(PLUGIN_CONFIG), str(predict)]
    snakemake(workdir, *TARGETS, *configs)
    return workdir, plugin, configs


@pytest.fixture(scope="module")
def run(plugin_run):
    return plugin_run


def test_the_plugin_is_scored_on_the_same_test_images_as_the_paper_methods(run):
    workdir, _, _ = run
    scores = read_table(workdir / "results" / "tiny" / "metrics" / "scores.parquet", "scores")
    keys = ["fold", "concept", "n_trials"]
    lr = scores[scores["method"] == "lr"].set_index(["fold", "concept"])
    mine = scores[scores["method"] == "centroid"].set_index(["fold", "concept"])
    assert len(mine) == len(lr) > 0 and mine["latent_dim"].isna().all()
    pd.testing.assert_frame_equal(mine.reset_index()[keys], lr.reset_index()[keys])


def test_the_plugin_has_its_table_rows_and_paired_rows_against_udm_and_lr(run):
    workdir, _, _ = run
    tables = workdir / "results" / "tiny" / "tables"
    table1 = pd.read_csv(tables / "tiny_table.csv")
    assert {"predefined", "lr", "svm", "mlp", "centroid", "udm-4", "udm-8"} <= set(table1["method"])
    assert table1.set_index("method").loc["centroid", "n_concepts"] > 0
    paired = pd.read_csv(tables / "tiny_table_paired.csv")
    pairs = set(zip(paired["reference"], paired["baseline"]))
    assert {("udm-4", "centroid"), ("centroid", "lr"), ("svm", "lr"), ("mlp", "lr")} <= pairs
    assert paired["n_concepts"].gt(0).all()


def test_predict_uses_the_plugins_final_models(run):
    workdir, _, _ = run
    final = read_table(
        workdir / "results" / "tiny" / "models" / "final" / "kernel" / "classifiers.parquet", "classifiers"
    )
    assert set(final["method"]) == {"lr", "udm", "centroid"}
    assert final.loc[final["method"] == "centroid", "state"].notna().all()
    probs = read_table(workdir / "results" / "tiny" / "predict" / "fresh.parquet", "word_probabilities")
    mine = probs[probs["method"] == "centroid"]
    assert len(mine) and mine["probability"].between(0, 1).all()
    retrieval = pd.read_csv(workdir / "results" / "tiny" / "predict" / "fresh_retrieval.csv")
    assert set(retrieval["concept"]) == {"red", "banana"}


def test_editing_the_plugin_reruns_its_classifier_jobs_and_what_follows_only(run):
    workdir, plugin, configs = run
    text = plugin.read_text()
    try:
        plugin.write_text(text + "\n# an edit\n")
        dry = snakemake(workdir, *TARGETS, *configs, "--dry-run")
        out = dry.stdout + dry.stderr
        for rerun in (
            "train_classifiers",
            "evaluate_predictions",
            "make_tables",
            "train_final_models",
            "predict_words",
        ):
            assert f"rule {rerun}:" in out, out[-3000:]
        for upstream in ("pretrain_vae", "extract_features", "select_negatives", "prepare_dataset", "tokenize"):
            assert f"rule {upstream}" not in out, out[-3000:]
    finally:
        plugin.write_text(text)


def test_a_plugin_that_raises_stops_its_job_with_one_message_and_no_results(tmp_path):
    (tmp_path / "broken.py").write_text(
        "INPUT = 'features'\n"
        "def fit(X, y, *, seed):\n    raise ValueError('cannot learn this word')\n"
        "def predict_proba(model, X):\n    return X[:, 0]\n"
    )
    config = tmp_path / "broken.yaml"
    experiment = {**TINY["experiments"]["tiny_table"], "methods": ["lr", "broken"], "figures": []}
    config.write_text(
        yaml.safe_dump(
            {
                "methods": {"broken": {"module": "broken"}},
                "experiments": {"tiny_table": experiment},
                "run_experiments": ["tiny_table"],
            }
        )
    )
    result = snakemake(tmp_path, "predictions", "--configfile", str(TINY_CONFIG), str(config), check=False)
    assert result.returncode != 0
    log = (tmp_path / "logs" / "tiny" / "train_classifiers" / "kernel.log").read_text()
    assert "method 'broken', concept '" in log and ", fold " in log and "cannot learn this word" in log
    assert not list((tmp_path / "results" / "tiny" / "predictions").glob("*.parquet"))
    assert not (tmp_path / "results" / "tiny" / "classifiers").exists() or not list(
        (tmp_path / "results" / "tiny" / "classifiers").glob("*.parquet")
    )


def test_the_embedding_example_plans_every_figure_and_reruns_when_the_module_it_imports_changes(tmp_path):
    """.test/config/plugin_embedding.yaml: the example on the embedding imports
    the features example, whose edit is part of its source digest."""
    helper = with_plugin(tmp_path)
    with_plugin(tmp_path, "nearest_centroid_embedding")
    configs = ["--configfile", str(TINY_CONFIG), str(EMBEDDING_CONFIG)]
    dry = snakemake(tmp_path, "figures", *configs, "--dry-run", "--printshellcmds")
    for figure in ("tiny_table_f1_by_category", "tiny_table_f1_vs_labelled_examples", "tiny_low_low_resource_curves"):
        assert f"results/tiny/figures/{figure}.png" in dry.stdout, dry.stdout[-3000:]
    # the digest as the workflow computes it at parse time, in a fresh interpreter in the working directory
    script = (
        "import yaml, sys; from udm.models.methods.interface import resolve; "
        f"m = resolve(yaml.safe_load(open({str(EMBEDDING_CONFIG)!r}))['methods'], ['centroid_z'])['centroid_z']; "
        "print(m.input, m.source)"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO / "workflow" / "scripts")}

    def digest() -> str:
        return subprocess.run(
            [sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True, check=True
        ).stdout

    before = digest()
    assert before.startswith("embedding ")
    (tmp_path / "examples" / "plugins" / "unrelated.py").write_text("X = 1\n")
    assert digest() == before
    helper.write_text(helper.read_text() + "# an edit\n")
    assert digest() != before
