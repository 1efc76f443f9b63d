"""Rule select_negatives: see udm.stages.select_negatives."""

from udm import stages
from udm.rulelog import run_stage

run_stage(snakemake, stages.select_negatives)
