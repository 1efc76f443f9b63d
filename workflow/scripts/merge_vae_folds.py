"""Rule merge_vae_folds: see udm.stages.merge_vae_folds."""

from udm.core.rulelog import run_stage
from udm.stages import merge_vae_folds

run_stage(snakemake, merge_vae_folds.main)
