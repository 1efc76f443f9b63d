"""Rule tokenize_descriptions: see udm.stages.tokenize_descriptions."""

from udm.core.rulelog import run_stage
from udm.stages import tokenize_descriptions

run_stage(snakemake, tokenize_descriptions.main)
