"""Rule select_negatives: a thin wrapper around udm.stages.select_negatives."""

from udm import stages
from udm.rulelog import run

run(
    snakemake,
    stages.select_negatives,
    inputs=dict(snakemake.input.items()),
    outputs=dict(snakemake.output.items()),
    params=dict(snakemake.params.items()),
    wildcards=dict(snakemake.wildcards.items()),
    threads=snakemake.threads,
)
