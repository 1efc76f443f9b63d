"""Rule plot_study: a study's forest plot (PNG and PDF) from its table."""

from __future__ import annotations

import pandas as pd


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.report.study_figure import plot_study_forest

    # the values as written ("1", "0.02"), not parsed into floats ("1.0") when every one is a number
    table = pd.read_csv(inputs["table"], dtype={"value": str})
    plot_study_forest(table, outputs["png"], outputs["pdf"], title=params["title"], method=params["method"])
