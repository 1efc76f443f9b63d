"""Rule plot_study_heatmap: see udm.stages.plot_study_heatmap."""

from udm.core.rulelog import run_stage
from udm.stages import plot_study_heatmap

run_stage(snakemake, plot_study_heatmap.main)
