"""Rule plot_predictions: see udm.stages.plot_predictions."""

from udm.core.rulelog import run_stage
from udm.stages import plot_predictions

run_stage(snakemake, plot_predictions.main)
