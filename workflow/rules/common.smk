# Shared helpers: config validation, the experiment plan, input functions.
# No rules here.

import sys
from pathlib import Path

from snakemake.utils import validate

validate(config, schema="../schemas/config.schema.yaml")

# the library lives next to the rule scripts
sys.path.insert(0, str(Path(workflow.basedir) / "workflow" / "scripts"))

from udm.experiments import Plan  # noqa: E402
from udm.subsets import fraction_label  # noqa: E402

PLAN = Plan(config)
FIGURES = [
    "f1_vs_labelled_examples",
    "f1_by_category",
    "probability_matrix",
    "vae_loss",
    "low_resource_curves",
    "f1_vs_annotation_frequency",
]
DATASETS = PLAN.datasets()


wildcard_constraints:
    dataset="[A-Za-z0-9_]+",
    lang="[a-z]{2,3}",
    fs="[a-z]+(\\+[a-z]+)*",
    base="kernel|cnn|external",
    pct="p[0-9]+",
    latent="[0-9]+",
    # alternations of the known names, so "low_resource_low_resource_curves.png"
    # and "table1_all_concepts.csv" split into experiment and file unambiguously
    experiment="|".join(sorted(config["experiments"], key=len, reverse=True)),
    figure="|".join(FIGURES),


def dataset_dir(dataset):
    return f"results/{dataset}/dataset"


def dataset_artifacts(dataset):
    names = ["instances", "images", "descriptions", "folds", "ground_truth", "concept_categories", "feature_table"]
    return {n: f"{dataset_dir(dataset)}/{n}.parquet" for n in names}


def stage_params(name):
    """A stage's config sub-dict, so a change reruns exactly that stage's jobs."""
    return config.get(name, {})


def fraction_of(pct):
    return int(pct[1:]) / 100.0
