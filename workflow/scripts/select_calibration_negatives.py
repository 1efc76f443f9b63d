"""Rule select_calibration_negatives: see udm.stages.select_calibration_negatives."""

from udm.core.rulelog import run_stage
from udm.stages import select_calibration_negatives

run_stage(snakemake, select_calibration_negatives.main)
