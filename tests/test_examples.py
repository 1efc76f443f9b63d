"""The example configs for real datasets are valid configs (merged over the
default, as `--configfile` does) and plan the expected jobs."""

from pathlib import Path

import pytest
import yaml
from snakemake.utils import validate

from udm.core.plan import Plan

REPO = Path(__file__).resolve().parents[1]


def merged(example: str) -> dict:
    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    for key, value in yaml.safe_load((REPO / "config" / "examples" / example).read_text()).items():
        if isinstance(value, dict) and isinstance(config.get(key), dict):
            config[key].update(value)
        else:
            config[key] = value
    validate(config, str(REPO / "workflow" / "schemas" / "config.schema.yaml"))
    return config


@pytest.mark.parametrize(
    "example, dataset, features",
    [
        ("uw300.yaml", "uw300", ["external"]),
        ("trilingual72.yaml", "trilingual72", ["kernel"]),
    ],
)
def test_example_config_is_valid_and_plans_its_dataset(example, dataset, features):
    plan = Plan(merged(example))
    assert plan.datasets() == [dataset]
    assert plan.feature_sets(dataset) == features
