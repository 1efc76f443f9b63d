"""Rule make_tables: a thin wrapper around udm.stages.make_tables."""

from udm import stages
from udm.rulelog import run

run(
    snakemake,
    stages.make_tables,
    inputs=dict(snakemake.input.items()),
    outputs=dict(snakemake.output.items()),
    params=dict(snakemake.params.items()),
    wildcards=dict(snakemake.wildcards.items()),
    threads=snakemake.threads,
)
