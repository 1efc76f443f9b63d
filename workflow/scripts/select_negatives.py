"""Rule select_negatives: see udm.stages.select_negatives."""

from udm.core.rulelog import run_stage
from udm.stages import select_negatives

run_stage(snakemake, select_negatives.main)
