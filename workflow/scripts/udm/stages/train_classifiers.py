"""Rule train_classifiers: every classifier of one feature set (per training
fraction, setting, fold - every fold, or the job's one with
`scale_out.fold_jobs` - and concept; UDM's per latent size and VAE seed, on its
fold's VAEs) on the fraction's labelled training images, and its probabilities
on its fold's test images; the classifiers themselves and their inputs'
standardization (udm.models.training.saved). merge_classifier_folds joins fold
jobs' tables."""

from __future__ import annotations

import logging
import time

import pandas as pd

from udm.core.artifacts import embedding_file, read_table, write_table
from udm.core.vocab import TrainingFraction
from udm.data.subsets import by_fraction, fold_training_images, job_folds
from udm.stages.classifier_tables import read_classifier_tables

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> dict[str, float]:
    """Returns the job's time in the solver calls and around them (the job's timings record)."""
    job_start = time.perf_counter()
    from udm.models.methods.interface import from_job_params
    from udm.models.training.driver import TrainingRequest, train
    from udm.models.training.folds import cross_validation_folds
    from udm.models.training.layout import concat_predictions
    from udm.models.training.views import EmbeddingParts

    # the inputs all three classifier-training stages share (udm.stages.classifier_tables)
    tables = read_classifier_tables(inputs, params["tokenize"]["stem"])
    features, groups, images = tables.features, tables.groups, tables.images
    categories, all_labels, all_negatives = tables.categories, tables.labels, tables.negatives
    folds = read_table(inputs["folds"], "folds")
    with_features = images[images["image_id"].isin(features["image_id"])]
    labels_at = {lang: by_fraction(table) for lang, table in all_labels.items()}
    negatives_at = {lang: by_fraction(table) for lang, table in all_negatives.items()}
    methods = from_job_params(params.get("methods"))
    unsaved = [name for name, m in methods.items() if not m.save_fold_models]  # their fold models are not kept
    fold = int(wildcards["fold"]) if "fold" in wildcards else None  # None: every fold
    embeddings = {}  # read and split once: the training fractions share their VAEs' files
    predictions, summaries, classifiers, standardization = [], [], [], []
    solver_seconds = 0.0
    for i, run in enumerate(params["runs"], start=1):
        pct, settings = run["pct"], run["settings"]
        step, start = f"{pct} ({i} of {len(params['runs'])} training fractions)", time.perf_counter()
        log.info("%s: %s", step, "; ".join(describe_setting(s) for s in settings))
        fraction = TrainingFraction.parse(pct).value
        languages = sorted({s["language"] for s in settings})
        latents = sorted({L for s in settings for L in s["latent_dims"]})
        files = {L: embedding_file(inputs["embeddings"], run["vae_subset"], L) for L in latents}
        # every fold's ids, a fold job's kept: a fold's ids do not depend on the others
        train_ids = job_folds(
            fold_training_images(with_features, folds, fraction, params["seed"]), fold, inputs["folds"]
        )
        embeddings = {
            f: embeddings[f] if f in embeddings else EmbeddingParts(read_table(f, "embeddings"), L)
            for L, f in files.items()
        }
        result = train(
            TrainingRequest(
                features=features,
                groups=groups,
                embeddings={L: embeddings[f] for L, f in files.items()},
                images=images,
                labels={lang: labels_at[lang](fraction) for lang in languages},
                negatives={lang: negatives_at[lang](fraction) for lang in languages},
                categories=categories,
                folds=cross_validation_folds(images, folds, train_ids),
                settings=settings,
                params=params["classifier"],
                feature_set=wildcards["fs"],
                fraction=fraction,
                threads=threads,
                vae_subset=run["vae_subset"] if latents else None,
                methods=methods,
                seed=params["seed"],
            )
        )
        pred, summary, models = result.predictions, result.summary, result.classifiers
        solver_seconds += result.solver_seconds
        log.info(
            "%s: %d predictions, %d (setting, fold, concept) rows in %.1f s",
            step,
            len(pred),
            len(summary),
            time.perf_counter() - start,
        )
        predictions.append(pred)
        summaries.append(summary)
        classifiers.append(models[~models["method"].isin(unsaved)] if unsaved else models)
        standardization.append(result.standardization)
    # in the artifact's order already: write_table's sort then moves no row
    write_table(concat_predictions(predictions), outputs["predictions"], "predictions")
    write_table(pd.concat(summaries, ignore_index=True), outputs["summary"], "classifier_summary")
    write_table(pd.concat(classifiers, ignore_index=True), outputs["classifiers"], "classifiers")
    write_table(pd.concat(standardization, ignore_index=True), outputs["standardization"], "standardization")
    total, fits = time.perf_counter() - job_start, solver_seconds
    log.info(
        "solver %.2f s, reading, preparing, predicting and writing around it %.2f s (%.0f%% of the job)",
        fits,
        total - fits,
        100 * (total - fits) / total,
    )
    return {"solver_seconds": fits, "around_solver_seconds": total - fits}


def describe_setting(setting: dict) -> str:
    """'en, pvdm negatives: lr, predefined, udm-12/50'."""
    methods = [
        m if m != "udm" else "udm-" + "/".join(str(L) for L in setting["latent_dims"]) for m in setting["methods"]
    ]
    return f"{setting['language']}, {setting['negatives']} negatives: {', '.join(methods)}"
