"""The README's first picture is the current default: the settings recorded
beside it (docs/images/predict_contact_sheet.json, written with the picture by
`python perf/predict_ranking.py --picture`) are the default config's."""

from __future__ import annotations

import json
from pathlib import Path

import yaml

from udm.core.config import validated
from udm.core.deploy import Deploy
from udm.core.plan import Plan

REPO = Path(__file__).resolve().parents[1]
PICTURE = REPO / "docs" / "images" / "predict_contact_sheet.jpg"
IMAGES = {"root": "new_objects", "rgb_pattern": "{class}/{instance}/{image}_rgb.png"}


def default_settings() -> dict:
    """What `predict` of new RGB-D images with the default config runs with."""
    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    config["predict"] = {"name": "readme", "dataset": "synthetic", "images": IMAGES}
    config = validated(config)
    spec = Deploy(config, Plan(config)).predict
    return {
        "rank_by": spec["rank_by"],
        "feature_set": spec["feature_set"],
        "method": spec["method"],
        "labels": config["labels"],
        "models_labels": config["models"]["labels"],
    }


def test_readme_picture_records_the_default_settings():
    assert PICTURE.exists()
    assert f"]({PICTURE.relative_to(REPO)})" in (REPO / "README.md").read_text()
    recorded = json.loads(PICTURE.with_suffix(".json").read_text())
    wanted = default_settings()
    assert {k: recorded.get(k) for k in wanted} == wanted, "remake it: python perf/predict_ranking.py --picture"
