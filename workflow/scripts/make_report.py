"""Rule make_report: see udm.stages.make_report."""

from udm.core.rulelog import run_stage
from udm.stages import make_report

run_stage(snakemake, make_report.main)
