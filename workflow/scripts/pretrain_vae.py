"""Rule pretrain_vae: a thin wrapper around udm.stages.pretrain_vae."""

from udm import stages
from udm.rulelog import run

run(
    snakemake,
    stages.pretrain_vae,
    inputs=dict(snakemake.input.items()),
    outputs=dict(snakemake.output.items()),
    params=dict(snakemake.params.items()),
    wildcards=dict(snakemake.wildcards.items()),
    threads=snakemake.threads,
)
