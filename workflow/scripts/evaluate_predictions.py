"""Rule evaluate_predictions: see udm.stages.evaluate_predictions."""

from udm.core.rulelog import run_stage
from udm.stages import evaluate_predictions

run_stage(snakemake, evaluate_predictions.main)
