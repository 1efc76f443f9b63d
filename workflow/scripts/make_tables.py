"""Rule make_tables: see udm.stages.make_tables."""

from udm import stages
from udm.rulelog import run_stage

run_stage(snakemake, stages.make_tables)
