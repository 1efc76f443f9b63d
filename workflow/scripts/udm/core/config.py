"""The config schema's defaults, for code that runs outside the workflow (tests,
benchmarks). Inside the workflow, Snakemake validates the config against the
schema and fills in these defaults before any job runs; the library then reads
every setting from the validated config and holds no defaults of its own."""

from __future__ import annotations

import copy

from udm.core.vocab import SCHEMA_PATH

_MINIMAL = {
    "seed": 0,
    "datasets": {"d": {"source": "synthetic", "languages": ["en"]}},
    "experiments": {
        "e": {
            "dataset": "d",
            "languages": ["en"],
            "features": ["kernel"],
            "negatives": ["all"],
            "fractions": [1.0],
            "methods": ["lr"],
        }
    },
    "run_experiments": ["e"],
}


def validated(config: dict) -> dict:
    """`config` validated against the schema, with its defaults filled in (a copy)."""
    from snakemake.utils import validate

    config = copy.deepcopy(config)
    validate(config, str(SCHEMA_PATH))
    return config


def defaults(section: str) -> dict:
    """The defaults of one top-level config section, e.g. ``defaults("vae")``."""
    return validated(_MINIMAL)[section]
