"""Rule plot_figure: see udm.stages.plot_figure."""

from udm import stages
from udm.rulelog import run_stage

run_stage(snakemake, stages.plot_figure)
