"""Rule make_study_tables: a study's table (CSV and Markdown) from the metrics
of its dataset and of its variant runs."""

from __future__ import annotations

import logging

import pandas as pd

from udm.core.artifacts import as_paths, read_table

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.core.studies import method_display
    from udm.report.study_tables import predefined_table, study_table
    from udm.report.tables import write_csv_md

    runs = params["runs"]
    paths = as_paths(inputs["scores"])
    scores = {run: read_table(path, "scores") for run, path in zip(runs, paths, strict=True)}
    study = params["study"]
    table = study_table(scores, params["rows"], study, seed=params["seed"])
    log.info("%s: %d rows over %d runs", wildcards["study"], len(table), len(runs))
    method = study.get("method", "udm")
    name = method_display(method)
    design = (
        f"every combination of the factors' values (crossed); {name}'s settings vary, LR keeps the dataset's own"
        if study.get("design") == "crossed"
        else "one factor at a time around the default settings"
    )
    embedding = any(row["latent_dim"] is not None for row in params["rows"])
    latent = (
        f"{name} with latent size {study['latent_dim']} unless the factor is latent_dim"
        if embedding
        else f"{name} reads no VAE embedding"
    )
    notes = [
        f"dataset {study['dataset']}; language {study['language']}; negatives {study['negatives']}; {latent}",
        f"{design}; every row scores {name} and category-free LR "
        "on the same sampled test images, over all concepts both evaluated",
        f"difference = mean over concepts of {name} F1 - LR F1"
        + (f" ({name}: mean over the VAE seeds)" if embedding else "")
        + ", with its 95% percentile-bootstrap interval over concepts and the Wilcoxon signed-rank p-value",
        f"wins / ties / losses: concepts where {name}'s F1 is above / equal to / below LR's, whatever the margin",
        f"{method}_seed_sd: standard deviation over VAE seeds of {name}'s mean concept F1"
        + ("" if embedding else " (n/a: no VAE)"),
    ]
    write_csv_md(table, outputs["table"], outputs["markdown"], f"{wildcards['study']}: {name} against LR", notes=notes)
    if params["predefined_runs"]:
        predefined = predefined_table(scores, params["predefined_runs"], study, seed=params["seed"])
        predefined_notes = [
            f"dataset {study['dataset']}; language {study['language']}; negatives {study['negatives']}; "
            f"UDM-{study['latent_dim']}; concepts that have a category and every baseline's classifier",
            "category-matched: the classifier on the feature group of the concept's category (the pipeline's "
            "predefined baseline); mean RGB: the colour group cut to its first 3 values "
            f"({study['predefined']['mean_rgb_group']})",
            "single groups: every concept with a colour, a shape and an object classifier; the best of the three "
            "is chosen per concept on the test scores (an oracle upper bound), the mean averages their F1",
            "difference = UDM F1 - baseline F1, mean over concepts, with its 95% bootstrap interval and the "
            "Wilcoxon p-value",
        ]
    else:
        predefined = pd.DataFrame({"note": ["this study has no 'predefined' entry"]})
        predefined_notes = []
    write_csv_md(
        predefined,
        outputs["predefined"],
        outputs["predefined_markdown"],
        f"{wildcards['study']}: the predefined-category baseline two ways",
        notes=predefined_notes,
    )
