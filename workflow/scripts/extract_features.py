"""Rule extract_features: see udm.stages.extract_features."""

from udm.core.rulelog import run_stage
from udm.stages import extract_features

run_stage(snakemake, extract_features.main)
