"""Rule plot_study: see udm.stages.plot_study."""

from udm.core.rulelog import run_stage
from udm.stages import plot_study

run_stage(snakemake, plot_study.main)
