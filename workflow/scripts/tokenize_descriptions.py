"""Rule tokenize_descriptions: a thin wrapper around udm.stages.tokenize_descriptions."""

from udm import stages
from udm.rulelog import run

run(
    snakemake,
    stages.tokenize_descriptions,
    inputs=dict(snakemake.input.items()),
    outputs=dict(snakemake.output.items()),
    params=dict(snakemake.params.items()),
    wildcards=dict(snakemake.wildcards.items()),
    threads=snakemake.threads,
)
