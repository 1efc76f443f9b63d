"""Rule pretrain_vae: see udm.stages.pretrain_vae."""

from udm.core.rulelog import run_stage
from udm.stages import pretrain_vae

run_stage(snakemake, pretrain_vae.main)
