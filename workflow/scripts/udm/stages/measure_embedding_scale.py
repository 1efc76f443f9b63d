"""Rule measure_embedding_scale: a study's table of the embedding's column
scales and of where UDM's classifiers put their weight, raw and rescaled
(udm.report.embedding_scale), at the study's latent size and largest fraction."""

from __future__ import annotations

import logging

from udm.core.artifacts import as_paths, embedding_file, read_table

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.report.embedding_scale import embedding_scale_table
    from udm.report.tables import write_csv_md

    study = params["study"]
    features, latent = list(study["features"]), int(study["latent_dim"])
    fraction = max(float(f) for f in study["fractions"])
    embeddings = {
        fs: read_table(embedding_file(directory, params["vae_subset"], latent), "embeddings")
        for fs, directory in zip(features, as_paths(inputs["embeddings"]), strict=True)
    }
    classifiers = {
        label: {fs: read_table(path, "classifiers") for fs, path in zip(features, as_paths(inputs[label]), strict=True)}
        for label in ("raw", "standardized")
    }
    table = embedding_scale_table(
        embeddings,
        classifiers,
        latent_dim=latent,
        fraction=fraction,
        language=study["language"],
        negatives=study["negatives"],
    )
    log.info("%s: %d rows", wildcards["study"], len(table))
    notes = [
        f"dataset {study['dataset']}; language {study['language']}; negatives {study['negatives']}; UDM-{latent} "
        f"on [mu, sigma]; {int(round(fraction * 100))}% training data; every other setting at the config's own",
        "mu_sd, sigma_sd: standard deviation of each mu / sigma column over a VAE's training images, mean over the "
        "columns, folds and VAE seeds (the embedding as the encoder gives it); sd_ratio = mu_sd / sigma_sd",
        "sigma_coef_share: the sigma columns' share of a classifier's squared coefficient norm; sigma_logit_share: "
        "their share of the logit's spread over the training images (coefficient x column sd, squared; the "
        "rescaled columns have sd 1); medians over the classifiers (concepts, folds, VAE seeds)",
    ]
    write_csv_md(
        table, outputs["table"], outputs["markdown"], f"{wildcards['study']}: the embedding's scale", notes=notes
    )
