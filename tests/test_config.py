"""Config validation: the schema rejects bad keys before any job runs, naming them,
and the experiment plan rejects bad combinations."""

import copy
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from snakemake.utils import validate

from udm.core.errors import InputError
from udm.core.plan import Plan
from udm.data.synthetic.params import check_synthetic_datasets

REPO = Path(__file__).resolve().parents[1]
SCHEMA = str(REPO / "workflow" / "schemas" / "config.schema.yaml")


def default_config():
    with open(REPO / "config" / "config.yaml") as fh:
        return yaml.safe_load(fh)


def test_default_config_is_valid_and_gets_defaults():
    config = default_config()
    del config["cv"]
    validate(config, SCHEMA)
    assert config["cv"]["n_folds"] == 4  # filled in from the schema's default


@pytest.mark.parametrize(
    "change, key",
    [
        (lambda c: c["vae"].update(learnig_rate=0.01), "learnig_rate"),
        (lambda c: c.update(unknown_top_level=1), "unknown_top_level"),
        (lambda c: c["vae"].update(learning_rate=-0.1), "learning_rate"),
        (lambda c: c["experiments"]["table1"].update(latent_dims=[0, 50]), "latent_dims"),
        (lambda c: c["cv"].update(n_folds="four"), "n_folds"),
        (lambda c: c["classifier"].update(solver="newton"), "solver"),
    ],
)
def test_bad_key_is_rejected_with_its_name(change, key):
    config = default_config()
    change(config)
    with pytest.raises(Exception) as info:
        validate(config, SCHEMA)
    text = str(info.value)
    assert key in text or key in str(getattr(info.value, "__cause__", "")), text


def test_plan_rejects_unknown_dataset_and_language():
    config = default_config()
    validate(config, SCHEMA)
    bad = copy.deepcopy(config)
    bad["experiments"]["table1"]["dataset"] = "nope"
    with pytest.raises(InputError, match="experiments.table1.dataset"):
        Plan(bad)
    bad = copy.deepcopy(config)
    bad["experiments"]["larger"]["languages"] = ["es"]
    with pytest.raises(InputError, match="experiments.larger.languages"):
        Plan(bad)
    bad = copy.deepcopy(config)
    bad["evaluation"]["negatives"] = [6, 4]
    with pytest.raises(InputError, match="evaluation.negatives"):
        Plan(bad)


def test_plan_shares_jobs_between_experiments():
    config = default_config()
    validate(config, SCHEMA)
    plan = Plan(config)
    vae_jobs = plan.vae_jobs("synthetic")
    # table1 and low_resource both need the kernel VAE at full data, latent 50: once
    # the paper's protocol: one set of VAEs (all training images) serves every fraction
    assert vae_jobs.count(("kernel", "all", 50)) == 1
    assert ("kernel", "all", 12) in vae_jobs and ("cnn", "all", 50) in vae_jobs
    assert all(subset == "all" for _, subset, _ in vae_jobs)
    settings = plan.settings("synthetic", "kernel", "p100")
    en_pvdm = [s for s in settings if s["language"] == "en" and s["negatives"] == "pvdm"][0]
    assert en_pvdm["methods"] == ["lr", "predefined", "udm"]
    assert en_pvdm["latent_dims"] == [12, 50, 100]
    # the multilingual experiment never asks for 100% data
    assert not [s for s in settings if s["language"] == "es"]


def test_workflow_stops_on_a_bad_key_before_any_job(tmp_path):
    config = default_config()
    config["vae"]["epoch"] = 3
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config))
    result = subprocess.run(
        [sys.executable, "-m", "snakemake", "-n", "--configfile", str(path), "--directory", str(REPO)],
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    assert result.returncode != 0
    assert "'epoch' was unexpected" in result.stdout + result.stderr


def test_parse_time_check_rejects_unknown_synthetic_parameter():
    config = default_config()
    validate(config, SCHEMA)
    config["datasets"]["synthetic"]["synthetic"]["viewz"] = 3
    with pytest.raises(InputError, match=r"datasets\.synthetic\.synthetic.*viewz"):
        check_synthetic_datasets(config["datasets"])
