"""Rule select_final_negatives: see udm.stages.select_final_negatives."""

from udm.core.rulelog import run_stage
from udm.stages import select_final_negatives

run_stage(snakemake, select_final_negatives.main)
