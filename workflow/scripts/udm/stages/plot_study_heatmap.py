"""Rule plot_study_heatmap: a crossed study's heat map (PNG and PDF) from its table."""

from __future__ import annotations

import pandas as pd


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.report.study_figure import plot_study_heatmap

    keys = list(params["factor_keys"])
    # the factor columns as written ("false", "0.01"), not parsed into bools and floats
    table = pd.read_csv(inputs["table"], dtype={k: str for k in keys})
    plot_study_heatmap(table, keys, outputs["png"], outputs["pdf"], title=params["title"], method=params["method"])
