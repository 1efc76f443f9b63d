"""Rule prepare_dataset: see udm.stages.prepare_dataset."""

from udm.core.rulelog import run_stage
from udm.stages import prepare_dataset

run_stage(snakemake, prepare_dataset.main)
