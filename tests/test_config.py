"""Config validation: the schema rejects bad keys before any job runs, naming them,
and the experiment plan rejects bad combinations."""

import copy
import subprocess
import sys
from pathlib import Path

import numpy as np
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
        (lambda c: c["classifier"].update(class_weight="tiles"), "class_weight"),
        (lambda c: c["classifier"].update(standardize_features="no"), "standardize_features"),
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
    assert en_pvdm["methods"] == ["lr", "mlp", "predefined", "svm", "udm"]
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


@pytest.mark.parametrize("fraction", [0.625, 0.504, 0.004])
def test_fraction_that_is_not_a_whole_percent_is_rejected_naming_the_key(fraction):
    """0.625 would be labelled p62, run as 0.62 and lose its results; 0.504 would
    show as "50%" beside 0.5."""
    config = default_config()
    validate(config, SCHEMA)
    config["experiments"]["low_resource"]["fractions"] = [0.5, fraction]
    with pytest.raises(InputError, match=r"experiments\.low_resource\.fractions.*not a whole percent"):
        Plan(config)


def test_two_fractions_with_one_label_are_rejected():
    config = default_config()
    validate(config, SCHEMA)
    config["experiments"]["low_resource"]["fractions"] = [0.1, 0.1000000001, 0.5]
    with pytest.raises(InputError, match=r"experiments\.low_resource\.fractions.*both 10%"):
        Plan(config)


def test_fraction_labels_round_trip_exactly():
    from udm.core.vocab import TrainingFraction

    for pct in range(1, 101):
        assert TrainingFraction.parse(TrainingFraction.of(pct / 100).path).value == pct / 100
        assert TrainingFraction.of(np.float32(pct / 100)).column == f"{pct}%"  # as stored in the artifacts
    for bad in (0.625, 0.504, 0.004, 1.5):
        with pytest.raises(ValueError, match="not a whole percent"):
            TrainingFraction.of(bad)
    with pytest.raises(ValueError):
        TrainingFraction.parse("p62.5")


def test_plan_fractions_are_exact_whole_percents():
    config = default_config()
    validate(config, SCHEMA)
    config["experiments"]["low_resource"]["fractions"] = [0.07, 0.3000000000000001, 1.0]
    plan = Plan(config)
    assert plan.experiments["low_resource"].fractions == (0.07, 0.3, 1.0)


def test_category_group_the_features_lack_is_rejected():
    """The predefined baseline on a feature set without a category's group would
    silently cover fewer concepts: an error naming the key."""
    config = default_config()
    validate(config, SCHEMA)
    config["classifier"]["category_groups"]["colour"] = "colour"  # kernel's group is "color"
    with pytest.raises(InputError, match=r"classifier\.category_groups\.colour.*'colour'.*color, shape, object"):
        Plan(config)
    config = default_config()
    validate(config, SCHEMA)
    config["experiments"]["table1"]["features"] = ["kernel", "cnn"]  # cnn has one group, "cnn"
    with pytest.raises(InputError, match=r"classifier\.category_groups\.colour.*feature set 'cnn'"):
        Plan(config)


def test_category_groups_of_an_external_table_are_checked_when_it_has_categories():
    config = default_config()
    validate(config, SCHEMA)
    external = {
        "source": "files",
        "languages": ["en"],
        "descriptions": {"en": {"path": "en.txt"}},
        "features": {"path": "f.csv", "id_column": "image", "groups": {"object": "^f_"}},
    }
    config["datasets"] = {"real": external}
    config["experiments"] = {
        "t": {
            "dataset": "real",
            "languages": ["en"],
            "features": ["external"],
            "negatives": ["pvdm"],
            "fractions": [1.0],
            "methods": ["predefined", "lr"],
        }
    }
    config["run_experiments"] = ["t"]
    validate(config, SCHEMA)
    Plan(config)  # no categories: the predefined baseline is "not available", nothing to check
    external["categories"] = {"en": {"path": "cats.csv", "format": "table"}}
    with pytest.raises(InputError, match=r"classifier\.category_groups\.colour.*its groups: object"):
        Plan(config)
    config["classifier"]["category_groups"] = {"colour": "object", "shape": "object", "object": "object"}
    Plan(config)


def test_feature_group_names_match_the_extractors():
    from udm.core.vocab import FEATURE_GROUPS
    from udm.features import cnn, kernel

    assert tuple(kernel.GROUP_SIZES) == FEATURE_GROUPS["kernel"]
    assert FEATURE_GROUPS["cnn"] == ("cnn",) and cnn.N_FEATURES == 1280


def test_every_figure_has_a_title_for_the_report():
    from udm.core.vocab import FIGURE_TITLES, FIGURES

    assert sorted(FIGURE_TITLES) == sorted(FIGURES)


def test_the_schema_lists_the_figure_kinds_of_the_registry():
    """The schema is YAML and cannot read udm.core.figure_kinds: its enum must
    repeat the registry's names, in order, and every kind has a plot."""
    import yaml

    from udm.core.figure_kinds import FIGURE_KINDS, INPUTS
    from udm.core.vocab import SCHEMA_PATH
    from udm.report.experiment_figures import PLOTS

    schema = yaml.safe_load(SCHEMA_PATH.read_text())
    enum = schema["$defs"]["experiment"]["properties"]["figures"]["items"]["enum"]
    assert enum == list(FIGURE_KINDS)
    assert sorted(PLOTS) == sorted(FIGURE_KINDS)
    assert all(kind.reads and set(kind.reads) <= set(INPUTS) for kind in FIGURE_KINDS.values())
