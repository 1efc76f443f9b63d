"""Rule calibrate_final_models: see udm.stages.calibrate_final_models."""

from udm.core.rulelog import run_stage
from udm.stages import calibrate_final_models

run_stage(snakemake, calibrate_final_models.main)
