"""Rule make_study_tables: see udm.stages.make_study_tables."""

from udm.core.rulelog import run_stage
from udm.stages import make_study_tables

run_stage(snakemake, make_study_tables.main)
