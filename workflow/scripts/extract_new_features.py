"""Rule extract_new_features: see udm.stages.extract_new_features."""

from udm.core.rulelog import run_stage
from udm.stages import extract_new_features

run_stage(snakemake, extract_new_features.main)
