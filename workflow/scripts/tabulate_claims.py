"""Rule tabulate_claims: see udm.stages.tabulate_claims."""

from udm.core.rulelog import run_stage
from udm.stages import tabulate_claims

run_stage(snakemake, tabulate_claims.main)
