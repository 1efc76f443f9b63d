"""Rule plot_contact_sheet: one view per instance, RGB and depth side by side."""

import pandas as pd

from udm.contact_sheet import write_contact_sheet
from udm.rulelog import run

run(
    snakemake,
    write_contact_sheet,
    images=pd.read_parquet(snakemake.input.images),
    instances=pd.read_parquet(snakemake.input.instances),
    path=snakemake.output.sheet,
)
