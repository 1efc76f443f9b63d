"""Rule evaluate_predictions: see udm.stages.evaluate_predictions."""

from udm import stages
from udm.rulelog import run_stage

run_stage(snakemake, stages.evaluate_predictions)
