"""Rule train_classifiers: a thin wrapper around udm.stages.train_classifiers."""

from udm import stages
from udm.rulelog import run

run(
    snakemake,
    stages.train_classifiers,
    inputs=dict(snakemake.input.items()),
    outputs=dict(snakemake.output.items()),
    params=dict(snakemake.params.items()),
    wildcards=dict(snakemake.wildcards.items()),
    threads=snakemake.threads,
)
