"""Rule train_final_models: see udm.stages.train_final_models."""

from udm.core.rulelog import run_stage
from udm.stages import train_final_models

run_stage(snakemake, train_final_models.main)
