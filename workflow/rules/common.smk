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


def has_images(dataset):
    spec = config["datasets"][dataset]
    return spec["source"] == "synthetic" or bool(spec.get("images"))


def feature_inputs(wc):
    from udm.experiments import base_sets

    return [f"results/{wc.dataset}/features/{b}.parquet" for b in base_sets(wc.fs)]


def classifier_inputs(wc):
    d = wc.dataset
    languages = PLAN.classifier_languages(d, wc.fs)
    inputs = {
        "features": feature_inputs(wc),
        "labels": [f"results/{d}/labels/{lang}.parquet" for lang in languages],
        "negatives": [f"results/{d}/negatives/{lang}.parquet" for lang in languages],
        "images": f"{dataset_dir(d)}/images.parquet",
        "folds": f"{dataset_dir(d)}/folds.parquet",
        "categories": f"{dataset_dir(d)}/concept_categories.parquet",
    }
    if wc.fs in PLAN.vae_feature_sets(d):
        inputs["embeddings"] = f"results/{d}/embeddings/{wc.fs}"
    return inputs


def prediction_files(dataset):
    return [f"results/{dataset}/predictions/{fs}.parquet" for fs in PLAN.feature_sets(dataset)]


TABLE_KINDS = {
    "": ("table.rst", "the main table"),
    "_all_concepts": ("table_all_concepts.rst", "over all concepts"),
    "_per_category": ("table_per_category.rst", "per category"),
    "_paired": ("table_paired.rst", "paired comparison"),
}


def table_outputs(dataset, experiment):
    return [
        f"results/{dataset}/tables/{experiment}{suffix}.{ext}"
        for suffix in TABLE_KINDS
        for ext in ("csv", "md")
    ]


def table_output_patterns():
    """Named outputs: CSV files go into the HTML report, Markdown beside them."""
    outputs = {}
    for suffix, (caption, _) in TABLE_KINDS.items():
        path = f"results/{{dataset}}/tables/{{experiment}}{suffix}"
        name = f"table{suffix}"
        outputs[f"{name}_csv"] = report(
            f"{path}.csv", caption=f"../report/{caption}", category="Tables", subcategory="{experiment}"
        )
        outputs[f"{name}_md"] = f"{path}.md"
    return outputs


def figure_inputs(wc):
    d = wc.dataset
    exp = PLAN.experiments[wc.experiment]
    inputs = {"scores": f"results/{d}/metrics/scores.parquet"}
    if wc.figure == "vae_loss":
        inputs["losses"] = [f"results/{d}/embeddings/{fs}" for fs in exp.features if exp.udm_latents]
    if wc.figure == "probability_matrix":
        inputs["predictions"] = [f"results/{d}/predictions/{fs}.parquet" for fs in exp.features]
        inputs["labels"] = [f"results/{d}/labels/{lang}.parquet" for lang in exp.languages]
        inputs["images"] = f"{dataset_dir(d)}/images.parquet"
    return inputs
