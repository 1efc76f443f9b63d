"""Rule merge_vae_folds: the fold jobs' embedding and loss tables of one feature
set joined into one table per (VAE subset, latent size), the files that the
readers of every fold (the loss figure, the embedding-scale study) read. Arrow
tables only: the job loads no torch."""

from __future__ import annotations

import logging

import pyarrow as pa

from udm.core.artifacts import as_paths, embedding_file, read_arrow, write_table

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    # the fold folders in fold order: the tables' rows are sorted by fold first
    folds = as_paths(inputs["folds"])
    for run in params["runs"]:
        subset = run["subset"]
        for latent in run["latent_dims"]:
            for suffix, artifact, metadata in (("", "embeddings", {"latent_dim": latent}), ("_loss", "vae_loss", None)):
                paths = [embedding_file(d, subset, latent, suffix) for d in folds]
                # every column (the embedding's too), in one chunk as a table built in one piece
                table = pa.concat_tables([read_arrow(p, artifact) for p in paths]).combine_chunks()
                write_table(table, embedding_file(outputs["embeddings"], subset, latent, suffix), artifact, metadata)
        log.info("%s: latent %s of %d folds", subset, run["latent_dims"], len(folds))
