"""Rule tokenize_descriptions: see udm.stages.tokenize_descriptions."""

from udm import stages
from udm.rulelog import run_stage

run_stage(snakemake, stages.tokenize_descriptions)
