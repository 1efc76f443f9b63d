"""Rule compile_solver: see udm.stages.compile_solver."""

from udm.core.rulelog import run_stage
from udm.stages import compile_solver

run_stage(snakemake, compile_solver.main)
