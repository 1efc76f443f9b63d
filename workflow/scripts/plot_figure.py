"""Rule plot_figure: a thin wrapper around udm.stages.plot_figure."""

from udm import stages
from udm.rulelog import run

run(
    snakemake,
    stages.plot_figure,
    inputs=dict(snakemake.input.items()),
    outputs=dict(snakemake.output.items()),
    params=dict(snakemake.params.items()),
    wildcards=dict(snakemake.wildcards.items()),
    threads=snakemake.threads,
)
