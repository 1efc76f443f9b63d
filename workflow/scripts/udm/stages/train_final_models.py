"""Rule train_final_models: a dataset's final word classifiers for one feature
set - per language, method and concept, trained on every instance (no held-out
fold); UDM on VAEs trained on every image (their states are saved too)."""

from __future__ import annotations

import logging

from udm.core.artifacts import write_table
from udm.core.deploy import FINAL_FOLD, language_settings
from udm.stages.classifier_tables import read_classifier_tables

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.core.workers import unit_map
    from udm.models.deploy.final import train_final_classifiers
    from udm.models.embedding.pretraining import pretrain_fold_vaes, save_vae_states
    from udm.models.methods.interface import from_job_params

    fs, settings = wildcards["fs"], params["settings"]
    # the inputs all three classifier-training stages share (udm.stages.classifier_tables)
    tables = read_classifier_tables(inputs, params["tokenize"]["stem"])
    features, groups, images = tables.features, tables.groups, tables.images
    categories, labels, negatives = tables.categories, tables.labels, tables.negatives
    latent = settings["latent_dim"]
    embeddings, states = {}, {}
    embedded = settings.get("embedding_methods", ["udm"] if "udm" in settings["methods"] else [])
    if embedded:
        # the VAE sees every image with features; nothing is held out
        all_images = {FINAL_FOLD: features["image_id"].astype(str).to_numpy()}
        with unit_map(threads) as map_units:  # one VAE per worker process at a time
            tables, losses, states = pretrain_fold_vaes(
                features,
                all_images,
                latent_dims=[latent],
                params=params["vae"],
                seed=params["seed"],
                n_seeds=settings["n_seeds"],
                map_units=map_units,
            )
        embeddings = {latent: tables[latent]}
        final_loss = losses.sort_values("epoch").groupby("vae_seed")["loss"].last().round(3).to_dict()
        log.info(
            "%d VAE(s), latent %d, on %d images; final loss per seed %s", len(states), latent, len(features), final_loss
        )
    save_vae_states(states, outputs["vae"])
    classifiers, standardization, summary = train_final_classifiers(
        features=features,
        groups=groups,
        embeddings=embeddings,
        images=images,
        labels=labels,
        negatives=negatives,
        categories=categories,
        settings=language_settings(settings, labels, [latent] if embedded else []),
        params=params["classifier"],
        feature_set=fs,
        threads=threads,
        vae_subset="final",
        methods=from_job_params(params.get("methods")),
        seed=params["seed"],
    )
    counts = classifiers.groupby(["language", "method"]).size().to_dict()
    log.info("%s: classifiers per (language, method) %s", fs, counts)
    write_table(classifiers, outputs["classifiers"], "classifiers")
    write_table(standardization, outputs["standardization"], "standardization")
    write_table(summary, outputs["summary"], "classifier_summary")
