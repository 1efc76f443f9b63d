"""Rule extract_features: see udm.stages.extract_features."""

from udm import stages
from udm.rulelog import run_stage

run_stage(snakemake, stages.extract_features)
