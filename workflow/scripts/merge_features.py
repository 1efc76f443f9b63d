"""Rule merge_features: see udm.stages.merge_features."""

from udm.core.rulelog import run_stage
from udm.stages import merge_features

run_stage(snakemake, merge_features.main)
