"""Rule cross_validate_final_models: the final models' setting cross-validated,
for their calibration (calibrate_final_models) - per fold of the dataset's
cross-validation, one classifier per language, method and concept trained as
the final models are (their label rule and negatives, methods, latent size,
features and classifier settings) on the training folds at full data, and its
probabilities on the held-out fold. UDM reads the experiments' fold-wise VAEs
(pretrain_vae), the first `n_seeds` of each fold as the final models have."""

from __future__ import annotations

import logging
import time

from udm.core.artifacts import embedding_file, read_table, write_table
from udm.core.deploy import language_settings
from udm.stages.classifier_tables import read_classifier_tables

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.data.subsets import fold_training_images
    from udm.models.methods.interface import from_job_params
    from udm.models.training.driver import TrainingRequest, train
    from udm.models.training.folds import cross_validation_folds

    start = time.perf_counter()
    settings = params["settings"]
    # the inputs all three classifier-training stages share (udm.stages.classifier_tables)
    tables = read_classifier_tables(inputs, params["tokenize"]["stem"])
    features, groups, images = tables.features, tables.groups, tables.images
    categories, labels, negatives = tables.categories, tables.labels, tables.negatives
    folds = read_table(inputs["folds"], "folds")
    latent = int(settings["latent_dim"])
    embedded = bool(settings["embedding_methods"])
    embeddings = {}
    if embedded:
        table = read_table(embedding_file(inputs["embeddings"], params["vae_subset"], latent), "embeddings")
        embeddings = {latent: table[table["vae_seed"].astype(int) < int(settings["n_seeds"])]}
        log.info("VAE seeds per fold: %s", sorted(int(k) for k in embeddings[latent]["vae_seed"].unique()))
    with_features = images[images["image_id"].isin(features["image_id"])]
    result = train(
        TrainingRequest(
            features=features,
            groups=groups,
            embeddings=embeddings,
            images=images,
            labels=labels,
            negatives=negatives,
            categories=categories,
            # every training-fold image: the final models see all of the data
            folds=cross_validation_folds(
                images, folds, fold_training_images(with_features, folds, 1.0, params["seed"])
            ),
            settings=language_settings(settings, labels, [latent] if embedded else []),
            params=params["classifier"],
            feature_set=wildcards["fs"],
            fraction=1.0,
            threads=threads,
            vae_subset=params["vae_subset"] if embedded else None,
            methods=from_job_params(params.get("methods")),
            seed=params["seed"],
        )
    )
    log.info(
        "%s: %d out-of-fold predictions of %s in %.1f s (solver %.1f s)",
        wildcards["fs"],
        result.predictions.num_rows,
        ", ".join(settings["methods"]),
        time.perf_counter() - start,
        result.solver_seconds,
    )
    write_table(result.predictions, outputs["predictions"], "predictions")
