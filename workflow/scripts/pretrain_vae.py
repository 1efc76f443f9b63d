"""Rule pretrain_vae: see udm.stages.pretrain_vae."""

from udm import stages
from udm.rulelog import run_stage

run_stage(snakemake, stages.pretrain_vae)
