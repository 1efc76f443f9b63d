"""A study that varies a method's own parameters (`studies.<name>.method`,
factors `methods.<method>.params.<name>`): its rows and variant runs, the
clear errors at parse time, and the tiny study of the example plug-in
(.test/config/plugin_study.yaml) run end to end."""

from __future__ import annotations

import copy
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from snakemake.utils import update_config

from udm.core.config import validated
from udm.core.errors import InputError
from udm.core.plan import Plan
from udm.core.studies import study_rows
from udm.core.vocab import BUILTIN_INPUTS
from udm.models.methods.interface import job_params, resolve
from udm.models.methods.study_params import check_study_params, with_params

REPO = Path(__file__).resolve().parents[1]
CONFIGS = REPO / ".test" / "config"
STUDY = "tiny_centroid"
INPUTS = {**BUILTIN_INPUTS, "centroid": "features"}


@pytest.fixture(autouse=True)
def _from_the_repository(monkeypatch):
    # the example plug-in imports as examples.plugins.nearest_centroid from the working directory
    monkeypatch.chdir(REPO)


def config(*extra: dict, study: dict | None = None) -> dict:
    """The default config, the tiny one, the plug-in's and the plug-in study's,
    merged as Snakemake merges config files; `study` changes the study's keys."""
    merged = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    for name in ("config.yaml", "plugin.yaml", "plugin_study.yaml"):
        update_config(merged, yaml.safe_load((CONFIGS / name).read_text()))
    for more in extra:
        update_config(merged, copy.deepcopy(more))
    if study:
        merged["studies"][STUDY].update(study)
    return validated(merged)


def test_a_plugin_parameter_is_a_variant_run_of_that_method_only():
    rows, overrides = study_rows(config(), INPUTS)
    by_label = {r.label: r for r in rows}
    default = by_label["methods.centroid.params.temperature=0.1"]  # the config's own value
    assert default.default and default.method_run == default.lr_run == "tiny" and default.method == "centroid"
    hot = by_label["methods.centroid.params.temperature=1"]
    # named by the method (svm's C is not classifier.C); LR is the dataset's: LR reads no plug-in parameter
    assert hot.method_run == "tiny/variants/centroid_temperature_1" and hot.lr_run == "tiny"
    assert hot.latent_dim is None  # the plug-in reads the features: no latent size
    assert overrides[hot.method_run] == {"methods": {"centroid": {"temperature": 1.0}}}
    # a label setting changes both methods' side
    labels = by_label["labels.min_mentions=2"]
    assert labels.method_run == labels.lr_run == "tiny/variants/min_mentions_2"

    plan = Plan(config(), INPUTS)
    run = hot.method_run
    assert plan.labels_run(run) == "tiny" and plan.vae_run(run) == "tiny" and plan.vae_jobs(run) == []
    assert [s["methods"] for s in plan.settings(run, "kernel", "p50")] == [["centroid"]]
    assert plan.settings("tiny/variants/min_mentions_2", "kernel", "p50")[0]["methods"] == ["centroid", "lr"]
    # the default rows read the dataset's own classifier job, which trains the plug-in
    assert "centroid" in plan.settings("tiny", "kernel", "p50")[0]["methods"]
    assert not any("temperature_0.1" in r for r in plan.runs())
    # the variant's parameters are its job's: a change reruns that job
    methods = resolve(config()["methods"])
    varied = with_params(methods["centroid"], plan.method_params(run)["centroid"], "methods.centroid.params")
    assert job_params({"centroid": varied})["centroid"]["params"] == {"temperature": 1.0}
    assert job_params({"centroid": methods["centroid"]})["centroid"]["params"] == {"temperature": 0.1}


def test_a_builtin_methods_parameter_does_not_share_the_paper_classifiers_variant():
    svm_study = {"method": "svm", "factors": [{"key": "methods.svm.params.C", "values": [0.1, 1.0]}]}
    udm_study = {"tiny_udm": {**config()["studies"][STUDY], "method": "udm",
                              "factors": [{"key": "classifier.C", "values": [0.1, 1.0]}]}}  # fmt: skip
    cfg = config({"studies": udm_study, "run_studies": [STUDY, "tiny_udm"]}, study=svm_study)
    plan = Plan(cfg, INPUTS)
    runs = {r.study: r.method_run for r in plan.study_rows if not r.default}
    assert runs == {STUDY: "tiny/variants/svm_C_0.1", "tiny_udm": "tiny/variants/C_0.1"}
    assert plan.method_params("tiny/variants/svm_C_0.1") == {"svm": {"C": 0.1}}
    assert plan.section("tiny/variants/svm_C_0.1", "classifier")["C"] == cfg["classifier"]["C"]
    assert [s["methods"] for s in plan.settings("tiny/variants/svm_C_0.1", "kernel", "p50")] == [["svm"]]


def test_an_embedding_plugin_is_read_at_the_studys_latent_size():
    inputs = {**INPUTS, "centroid": "embedding"}
    factors = [
        {"key": "methods.centroid.params.temperature", "values": [0.1, 1.0]},
        {"key": "vae.hidden_units", "values": [32]},
        {"key": "latent_dim", "values": [4, 8]},
    ]
    rows, _ = study_rows(config(study={"factors": factors}), inputs)
    assert {r.latent_dim for r in rows if r.factor != "latent_dim"} == {8}
    assert all(r.lr_run == "tiny" for r in rows)  # LR reads neither the VAE nor the plug-in
    plan = Plan(config(study={"factors": factors}), inputs)
    assert plan.vae_jobs("tiny/variants/centroid_temperature_1") == [("kernel", "all", 8)]
    assert plan.vae_run("tiny/variants/centroid_temperature_1") == "tiny"  # the dataset's VAEs


def test_a_crossed_study_of_a_methods_parameters():
    factors = [
        {"key": "methods.svm.params.C", "values": [0.1, 1.0]},
        {"key": "methods.svm.params.class_weight", "values": ["balanced", None]},
    ]
    rows, overrides = study_rows(config(study={"method": "svm", "design": "crossed", "factors": factors}), INPUTS)
    assert len(rows) == 4 and sum(r.default for r in rows) == 1 and all(r.lr_run == "tiny" for r in rows)
    both = "tiny/variants/svm_C_0.1+svm_class_weight_none"
    assert overrides[both] == {"methods": {"svm": {"C": 0.1, "class_weight": None}}}


@pytest.mark.parametrize(
    "study, message",
    [
        # a factor of another method than the study's
        (
            {"factors": [{"key": "methods.svm.params.C", "values": [0.1]}]},
            r"studies\.tiny_centroid\.factors.*'methods\.svm\.params\.C' varies method 'svm'.*method: svm",
        ),
        # a parameter the config gives the plug-in no value of (a typo)
        (
            {"factors": [{"key": "methods.centroid.params.temprature", "values": [0.1]}]},
            r"studies\.tiny_centroid\.factors.*no value of 'temprature' \(it gives: temperature\)",
        ),
        ({"factors": [{"key": "methods.centroid.temperature", "values": [0.1]}]}, r"methods\.<method>\.params"),
        # settings the plug-in does not read
        ({"factors": [{"key": "latent_dim", "values": [4]}]}, r"embedding setting; method 'centroid' reads no"),
        ({"factors": [{"key": "classifier.C", "values": [0.1]}]}, r"paper's logistic regressions.*'centroid'"),
        # the study's method itself
        ({"method": "nosuch"}, r"studies\.tiny_centroid\.method.*unknown method 'nosuch'"),
        ({"method": "lr"}, r"studies\.tiny_centroid\.method"),
        (
            {"predefined": {"features": "kernel", "mean_rgb_group": "color[0:3]"}},
            r"studies\.tiny_centroid\.predefined",
        ),
    ],
)
def test_a_factor_the_study_cannot_vary_fails_naming_the_key(study, message):
    with pytest.raises(InputError, match=message):
        Plan(config(study=study), INPUTS)


def test_a_udm_study_cannot_vary_a_plugin():
    with pytest.raises(InputError, match=r"varies method 'centroid', but study 'tiny_centroid' compares method 'udm'"):
        study_rows(config(study={"method": "udm"}), INPUTS)


@pytest.mark.parametrize(
    "method, key, value, message",
    [
        ("centroid", "temperature", -1.0, r"temperature must be > 0 \(value -1\.0 of methods\.centroid"),
        ("svm", "C", 0, r"C must be a number > 0, got 0 \(value 0 of methods\.svm\.params\.C\)"),
        ("svm", "calibration_folds", 1, r"calibration_folds must be an integer from 2 to 10"),
        ("mlp", "hidden_units", 0.5, r"hidden_units must be an integer"),
    ],
)
def test_a_value_the_method_refuses_fails_at_parse_time_naming_the_key(method, key, value, message):
    cfg = config(study={"method": method, "factors": [{"key": f"methods.{method}.params.{key}", "values": [value]}]})
    methods = resolve(cfg["methods"])
    Plan(cfg, {name: m.input for name, m in methods.items()})  # the factor names the study's method
    with pytest.raises(InputError, match=r"config key 'studies\.tiny_centroid\.factors'.*" + message):
        check_study_params(cfg, methods)


def test_the_workflow_refuses_a_bad_value_before_any_job(tmp_path):
    bad = tmp_path / "bad.yaml"
    factors = [{"key": "methods.centroid.params.temperature", "values": [0.1, 0.0]}]
    bad.write_text(yaml.safe_dump({"studies": {STUDY: {"factors": factors}}}))
    configs = [str(CONFIGS / n) for n in ("config.yaml", "plugin.yaml", "plugin_study.yaml")] + [str(bad)]
    shutil.copytree(REPO / "examples", tmp_path / "examples")
    result = snakemake(tmp_path, "-n", "--configfile", *configs, check=False)
    assert result.returncode != 0
    out = result.stdout + result.stderr
    assert "studies.tiny_centroid.factors" in out and "temperature must be > 0" in out, out[-2000:]


def snakemake(workdir: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "snakemake", "--cores", "2", "--snakefile", str(REPO / "Snakefile")]
    result = subprocess.run([*cmd, "--directory", str(workdir), *args], capture_output=True, text=True, cwd=workdir)
    if check and result.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}")
    return result


@pytest.fixture(scope="module")
def study_run(tmp_path_factory):
    """The tiny plug-in study, run to its table and forest plot (about a minute on 2 cores)."""
    workdir = tmp_path_factory.mktemp("plugin_study")
    shutil.copytree(REPO / "examples", workdir / "examples")
    configs = [str(CONFIGS / n) for n in ("config.yaml", "plugin.yaml", "plugin_study.yaml")]
    snakemake(workdir, "studies", "--configfile", *configs)
    return workdir


@pytest.mark.slow
def test_the_plugin_study_tables_the_plugin_against_lr(study_run):
    tables = study_run / "results" / "tiny" / "tables"
    table = pd.read_csv(tables / f"{STUDY}.csv", dtype={"value": str})  # the values as written
    assert list(table.columns[:2]) == ["factor", "value"] and "centroid_f1" in table and "udm_f1" not in table
    temperature = table[table["factor"] == "methods.centroid.params.temperature"]
    assert sorted(temperature["value"].astype(float).unique()) == [0.02, 0.1, 1.0]
    assert set(table.loc[table["default"], "value"]) == {"0.1", "1"}  # labels.min_mentions: the paper's 1
    assert (table["n_concepts"] > 0).all() and table["difference"].notna().all()
    assert np.allclose(table["difference"], table["centroid_f1"] - table["lr_f1"], atol=2e-4)  # 4 decimals
    # the temperature scales the margin only: P > 0.5 on the same images, so the same F1 in every row
    f1 = temperature.pivot_table(index="fraction", columns="value", values="centroid_f1")
    assert np.allclose(f1.to_numpy(), f1.to_numpy()[:, :1])
    # ... while the label rule changes the concepts both methods learn
    labels = table[table["factor"] == "labels.min_mentions"].set_index(["value", "fraction"])
    assert (labels.loc["1", "n_concepts"] != labels.loc["2", "n_concepts"]).all()
    assert "centroid against LR" in (tables / f"{STUDY}.md").read_text()
    assert (study_run / "results" / "tiny" / "figures" / f"{STUDY}_forest.png").stat().st_size > 0


@pytest.mark.slow
def test_the_variant_runs_retrain_the_plugin_only_with_their_temperature(study_run):
    results = study_run / "results" / "tiny"
    base = pd.read_parquet(results / "predictions" / "kernel.parquet")
    hot = pd.read_parquet(results / "variants" / "centroid_temperature_1" / "predictions" / "kernel.parquet")
    assert set(hot["method"]) == {"centroid"}  # LR and the rest come from the dataset's job
    assert not (results / "variants" / "centroid_temperature_0.1").exists()  # the default row: the dataset's
    keys = ["fraction", "fold", "concept", "image_id"]
    pair = base[base["method"] == "centroid"].merge(hot, on=keys, suffixes=("_base", "_hot"))
    assert len(pair) == len(hot) > 0
    # the same decisions at 0.5, the probabilities pulled towards 0.5 by the 10x temperature
    p0, p1 = pair["probability_base"].to_numpy(), pair["probability_hot"].to_numpy()
    assert ((p0 > 0.5) == (p1 > 0.5)).all() and np.abs(p1 - 0.5).mean() < np.abs(p0 - 0.5).mean()
