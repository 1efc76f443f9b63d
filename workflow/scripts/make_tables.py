"""Rule make_tables: see udm.stages.make_tables."""

from udm.core.rulelog import run_stage
from udm.stages import make_tables

run_stage(snakemake, make_tables.main)
