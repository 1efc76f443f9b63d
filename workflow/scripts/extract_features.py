"""Rule extract_features: a thin wrapper around udm.stages.extract_features."""

from udm import stages
from udm.rulelog import run

run(
    snakemake,
    stages.extract_features,
    inputs=dict(snakemake.input.items()),
    outputs=dict(snakemake.output.items()),
    params=dict(snakemake.params.items()),
    wildcards=dict(snakemake.wildcards.items()),
    threads=snakemake.threads,
)
