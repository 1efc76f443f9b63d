"""Rule tabulate_claims: the paper's claims against the run's tables
(results/claims.{csv,md,html}); udm.report.claims holds the claims."""

from __future__ import annotations

import pandas as pd

from udm.report.claims import claim_rows, notes
from udm.report.tables import write_csv_md

TITLE = "The paper's claims, one by one, against this run's tables"


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    # every table the run wrote for the claims' experiments, by '<group><suffix>'
    tables = {name: pd.read_csv(path) for name, path in inputs.items()}
    df = claim_rows(tables, params["sources"])
    write_csv_md(df, outputs["table"], outputs["markdown"], TITLE, notes=notes(df), html_path=outputs["html"])
