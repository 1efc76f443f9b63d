"""Rule plot_figure: see udm.stages.plot_figure."""

from udm.core.rulelog import run_stage
from udm.stages import plot_figure

run_stage(snakemake, plot_figure.main)
