"""Rule plot_study_heatmap: a crossed study's heat map (PNG and PDF) from its table."""

from __future__ import annotations

import pandas as pd


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.report.study_figure import plot_study_heatmap

    table = pd.read_csv(inputs["table"])
    plot_study_heatmap(table, list(params["factor_keys"]), outputs["png"], outputs["pdf"], title=params["title"])
