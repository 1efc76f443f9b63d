"""Rule tabulate_calibration: see udm.stages.tabulate_calibration."""

from udm.core.rulelog import run_stage
from udm.stages import tabulate_calibration

run_stage(snakemake, tabulate_calibration.main)
