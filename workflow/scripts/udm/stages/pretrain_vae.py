"""Rule pretrain_vae: the VAEs of one feature set - per fold (every fold, or the
job's one fold with `scale_out.fold_jobs`), latent size and VAE seed
(`vae.n_seeds`) - fit unsupervised on every image of the fold's training folds
(the paper's protocol, `vae.pretrain_on: all_training`; one set serves every
training fraction), or with `vae.pretrain_on: labelled` one set per fraction on
its labelled images only. Test-fold images are only embedded; Z = [mu, sigma].
merge_vae_folds joins fold jobs' tables."""

from __future__ import annotations

import logging
from pathlib import Path

from udm.core.artifacts import as_paths, embedding_file, read_feature_tables, read_table, write_table
from udm.core.run_names import ALL_TRAINING
from udm.core.vocab import TrainingFraction
from udm.data.subsets import fold_training_images, job_folds

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.core.workers import unit_map
    from udm.features.combine import combine_feature_tables
    from udm.models.embedding.pretraining import pretrain_fold_vaes, save_vae_states

    paths = as_paths(inputs["features"])
    features, _ = combine_feature_tables(read_feature_tables(paths), names=paths)
    images = read_table(inputs["images"], "images")
    images = images[images["image_id"].isin(features["image_id"])]
    folds = read_table(inputs["folds"], "folds")
    n_seeds = params["vae"]["n_seeds"]
    fold = int(wildcards["fold"]) if "fold" in wildcards else None  # None: every fold
    # the job's threads go to worker processes, each training one VAE at a time
    # on one thread: the same VAEs, whatever the threads
    with unit_map(threads) as map_units:
        for run in params["runs"]:
            subset, latents = run["subset"], run["latent_dims"]
            # "all": every training-fold image (the paper); else the labelled fraction's images
            fraction = 1.0 if subset == ALL_TRAINING else TrainingFraction.parse(subset).value
            # every fold's ids, a fold job's kept: a fold's ids do not depend on the others
            train_ids = job_folds(fold_training_images(images, folds, fraction, params["seed"]), fold, inputs["folds"])
            embeddings, losses, states = pretrain_fold_vaes(
                features,
                train_ids,
                latent_dims=latents,
                params=params["vae"],
                seed=params["seed"],
                map_units=map_units,
                n_seeds=n_seeds,
            )
            for latent in latents:
                write_table(
                    embeddings[latent],
                    embedding_file(outputs["embeddings"], subset, latent),
                    "embeddings",
                    metadata={"latent_dim": latent},
                )
                write_table(
                    losses[losses["latent_dim"] == latent],
                    embedding_file(outputs["embeddings"], subset, latent, "_loss"),
                    "vae_loss",
                )
                model = Path(outputs["models"]) / subset / f"latent{latent}.pt"
                save_vae_states({k: v for k, v in states.items() if k[1] == latent}, model)
            log.info(
                "%s: %d VAEs (folds %s x latent %s x %d seeds)",
                subset,
                len(states),
                sorted(train_ids),
                latents,
                n_seeds,
            )
