"""Rule evaluate_predictions: a thin wrapper around udm.stages.evaluate_predictions."""

from udm import stages
from udm.rulelog import run

run(
    snakemake,
    stages.evaluate_predictions,
    inputs=dict(snakemake.input.items()),
    outputs=dict(snakemake.output.items()),
    params=dict(snakemake.params.items()),
    wildcards=dict(snakemake.wildcards.items()),
    threads=snakemake.threads,
)
