"""Rule make_study_tables: a study's table (CSV and Markdown) from the metrics
of its dataset and of its variant runs."""

from __future__ import annotations

import logging

from udm.core.artifacts import as_paths, read_table

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.report.study_tables import study_table
    from udm.report.tables import write_csv_md

    runs = params["runs"]
    paths = as_paths(inputs["scores"])
    scores = {run: read_table(path, "scores") for run, path in zip(runs, paths, strict=True)}
    study = params["study"]
    table = study_table(scores, params["rows"], study, seed=params["seed"])
    log.info("%s: %d rows over %d runs", wildcards["study"], len(table), len(runs))
    notes = [
        f"dataset {study['dataset']}; language {study['language']}; negatives {study['negatives']}; "
        f"UDM with latent size {study['latent_dim']} unless the factor is latent_dim",
        "one factor at a time around the default settings; every row scores UDM and category-free LR "
        "on the same sampled test images, over all concepts both evaluated",
        "difference = mean over concepts of UDM F1 - LR F1 (UDM: mean over the VAE seeds), with its 95% "
        "percentile-bootstrap interval over concepts and the Wilcoxon signed-rank p-value",
        "udm_seed_sd: standard deviation over VAE seeds of UDM's mean concept F1",
    ]
    write_csv_md(table, outputs["table"], outputs["markdown"], f"{wildcards['study']}: UDM against LR", notes=notes)
