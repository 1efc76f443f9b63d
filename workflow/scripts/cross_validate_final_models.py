"""Rule cross_validate_final_models: see udm.stages.cross_validate_final_models."""

from udm.core.rulelog import run_stage
from udm.stages import cross_validate_final_models

run_stage(snakemake, cross_validate_final_models.main)
