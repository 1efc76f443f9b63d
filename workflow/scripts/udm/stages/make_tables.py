"""Rule make_tables: one experiment's tables (CSV, Markdown, HTML) from the metrics."""

from __future__ import annotations

from udm.core.artifacts import read_table


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.report.experiment_tables import experiment_tables

    scores = read_table(inputs["scores"], "scores")
    experiment_tables(scores, params["experiment"], outputs, seed=params["seed"])
