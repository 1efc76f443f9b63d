"""Rule prepare_dataset: synthetic generation or file ingestion, then folds."""

import logging

from udm.dataset import prepare_dataset
from udm.rulelog import run

run(
    snakemake,
    prepare_dataset,
    spec=snakemake.params.spec,
    n_folds=snakemake.params.n_folds,
    seed=snakemake.params.seed,
    image_dir=snakemake.params.image_dir,
    outputs=dict(snakemake.output.items()),
)
