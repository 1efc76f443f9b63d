"""Rule plot_contact_sheet: see udm.stages.plot_contact_sheet."""

from udm.core.rulelog import run_stage
from udm.stages import plot_contact_sheet

run_stage(snakemake, plot_contact_sheet.main)
