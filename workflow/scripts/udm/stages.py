"""One entry point per workflow rule: read the rule's inputs, call the library,
write its outputs.  Each takes the rule's inputs / outputs / params / wildcards as
plain dicts (see workflow/scripts/<rule>.py) so it can also be called from tests.
Heavy imports (torch, gensim, cv2, matplotlib) happen inside the stage that needs
them, so light jobs start fast.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pandas as pd

from .artifacts import read_metadata, read_table, write_table
from .subsets import label_fraction, training_images

log = logging.getLogger(__name__)


def as_paths(value) -> list[str]:
    if value is None:
        return []
    if isinstance(value, (str, Path)):
        return [str(value)]
    return [str(v) for v in value]


# --- tokens ---------------------------------------------------------------------------

def tokenize_descriptions(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from .text.tokenize import keep_words_with, mention_counts, tokenize_descriptions as tokenize_all

    language = wildcards["lang"]
    options = params["tokenize"]
    descriptions = read_table(inputs["descriptions"], "descriptions")
    descriptions = descriptions[descriptions["language"] == language]
    if descriptions.empty:
        from .errors import InputError

        raise InputError(inputs["descriptions"], f"no descriptions in language '{language}'")
    tokens = tokenize_all(
        descriptions,
        language,
        stem=options.get("stem", False),
        keep_words=keep_words_with(options.get("extra_keep_words", [])),
    )
    n_empty = int((tokens["tokens"].map(len) == 0).sum())
    log.info("%s: %d descriptions, %d with no token left after stop words", language, len(tokens), n_empty)
    write_table(tokens, outputs["tokens"], "tokens")
    write_table(mention_counts(tokens), outputs["mentions"], "mentions")


# --- labels and negatives ---------------------------------------------------------------

def select_negatives(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from .subsets import fraction_label
    from .text.negatives import labels_and_negatives

    language = wildcards["lang"]
    tokens = read_table(inputs["tokens"], "tokens")
    descriptions = read_table(inputs["descriptions"], "descriptions")
    descriptions = descriptions[descriptions["language"] == language]
    folds = read_table(inputs["folds"], "folds")
    all_labels, all_negatives, all_vectors = [], [], []
    for fraction in params["fractions"]:
        labels, negatives, vectors = labels_and_negatives(
            tokens,
            folds,
            descriptions,
            fraction,
            params["seed"],
            label_params=params["labels"],
            pvdm_params=params["negatives"].get("pvdm", {}),
            keep_fraction=params["negatives"].get("keep_fraction", 0.5),
            strategies=params["strategies"],
        )
        for frame in (labels, negatives, vectors):
            frame.insert(0, "fraction", np.float32(fraction))
        n_concepts = labels.groupby("fold")["concept"].nunique().to_dict()
        log.info("%s %s: concepts per fold %s", language, fraction_label(fraction), n_concepts)
        all_labels.append(labels)
        all_negatives.append(negatives)
        all_vectors.append(vectors)
    # fractions come in increasing order and write_table's sort is stable, so
    # rows of equal keys stay ordered by fraction
    write_table(pd.concat(all_labels, ignore_index=True), outputs["labels"], "labels")
    write_table(pd.concat(all_negatives, ignore_index=True), outputs["negatives"], "negatives")
    write_table(pd.concat(all_vectors, ignore_index=True), outputs["vectors"], "paragraph_vectors")


# --- features ----------------------------------------------------------------------------

def extract_features(*, inputs, outputs, params, wildcards, threads=1) -> None:
    base = wildcards["base"]
    images = read_table(inputs["images"], "images")
    if base == "external":
        table = read_table(inputs["feature_table"], "feature_table")
        groups = read_metadata(inputs["feature_table"]).get("groups", {})
        if not groups:
            from .errors import InputError

            raise InputError(inputs["feature_table"], "the dataset has no external feature table (set datasets.<name>.features)")
    elif base == "kernel":
        from .features.kernel import extract_kernel_features

        table, groups = extract_kernel_features(images, params=params.get("options") or None, threads=threads)
    elif base == "cnn":
        from .features.cnn import extract_cnn_features

        table, groups = extract_cnn_features(images, batch_size=params["options"].get("batch_size", 4), threads=threads)
    else:  # the wildcard constraint makes this unreachable
        raise ValueError(base)
    log.info("%s features: %d images, groups %s", base, len(table), groups)
    write_table(table, outputs["table"], "feature_table", metadata={"groups": groups})


def load_features(paths: list[str]) -> tuple[pd.DataFrame, dict[str, int]]:
    from .features.combine import load_feature_set

    return load_feature_set(paths)


def fold_training_images(images: pd.DataFrame, folds: pd.DataFrame, fraction: float, seed: int) -> dict[int, np.ndarray]:
    return {int(k): training_images(images, folds, int(k), fraction, seed) for k in sorted(folds["fold"].unique())}


# --- VAE -----------------------------------------------------------------------------------

def pretrain_vae(*, inputs, outputs, params, wildcards, threads=1) -> None:
    """Every VAE of one feature set: per training fraction, fold and latent size."""
    import os

    import torch

    from .artifacts import atomic_path
    from .embed import pretrain_fold_vaes

    features, _ = load_features(as_paths(inputs["features"]))
    images = read_table(inputs["images"], "images")
    images = images[images["image_id"].isin(features["image_id"])]
    folds = read_table(inputs["folds"], "folds")
    for run in params["runs"]:
        pct, latents = run["pct"], run["latent_dims"]
        train_ids = fold_training_images(images, folds, label_fraction(pct), params["seed"])
        embeddings, losses, states = pretrain_fold_vaes(
            features, train_ids, latent_dims=latents, params=params["vae"], seed=params["seed"], threads=threads
        )
        for latent in latents:
            base = Path(outputs["embeddings"]) / pct / f"latent{latent}"
            write_table(embeddings[latent], f"{base}.parquet", "embeddings", metadata={"latent_dim": latent})
            write_table(losses[losses["latent_dim"] == latent], f"{base}_loss.parquet", "vae_loss")
            model = Path(outputs["models"]) / pct / f"latent{latent}.pt"
            tmp = atomic_path(model)
            torch.save({k: v for k, v in states.items() if k[1] == latent}, tmp)
            os.replace(tmp, model)
        log.info("%s: %d VAEs (%d folds x latent %s)", pct, len(states), len(train_ids), latents)


def embedding_path(directory: str, pct: str, latent: int) -> Path:
    return Path(directory) / pct / f"latent{latent}.parquet"


# --- classifiers ---------------------------------------------------------------------------

def train_classifiers(*, inputs, outputs, params, wildcards, threads=1) -> None:
    """Every classifier of one feature set: per training fraction, setting, fold, concept."""
    from .classify import train_and_predict

    features, groups = load_features(as_paths(inputs["features"]))
    images = read_table(inputs["images"], "images")
    folds = read_table(inputs["folds"], "folds")
    categories = normalized_categories(inputs["categories"], params["tokenize"].get("stem", False))
    label_paths = {Path(p).stem: p for p in as_paths(inputs["labels"])}
    negative_paths = {Path(p).stem: p for p in as_paths(inputs["negatives"])}
    all_labels = {lang: read_table(p, "labels") for lang, p in label_paths.items()}
    all_negatives = {lang: read_table(p, "negatives") for lang, p in negative_paths.items()}
    with_features = images[images["image_id"].isin(features["image_id"])]
    predictions, summaries = [], []
    for run in params["runs"]:
        pct, settings = run["pct"], run["settings"]
        fraction = label_fraction(pct)
        languages = sorted({s["language"] for s in settings})
        latents = sorted({L for s in settings for L in s["latent_dims"]})
        embeddings = {L: read_table(embedding_path(inputs["embeddings"], pct, L), "embeddings") for L in latents}
        train_ids = fold_training_images(with_features, folds, fraction, params["seed"])
        pred, summary = train_and_predict(
            features=features,
            groups=groups,
            embeddings=embeddings,
            images=images,
            folds=folds,
            labels={lang: at_fraction(all_labels[lang], fraction) for lang in languages},
            negatives={lang: at_fraction(all_negatives[lang], fraction) for lang in languages},
            categories=categories,
            train_image_ids=train_ids,
            settings=settings,
            params=params["classifier"],
            feature_set=wildcards["fs"],
            fraction=fraction,
            threads=threads,
        )
        log.info("%s: %d predictions, %d (setting, fold, concept) rows", pct, len(pred), len(summary))
        predictions.append(pred)
        summaries.append(summary)
    write_table(pd.concat(predictions, ignore_index=True), outputs["predictions"], "predictions")
    write_table(pd.concat(summaries, ignore_index=True), outputs["summary"], "classifier_summary")


def normalized_categories(path: str, stem: bool) -> pd.DataFrame:
    """Concept categories with their words tokenized like the descriptions, so
    they match the concept tokens (e.g. when stemming is on)."""
    from .text.tokenize import normalize_token

    categories = read_table(path, "concept_categories")
    if categories.empty:
        return categories
    normalized = [normalize_token(t, lang, stem) for t, lang in zip(categories["token"], categories["language"])]
    unusable = categories[[t is None for t in normalized]]
    if len(unusable):
        log.warning("%d category words are not one token and are left out: %s",
                    len(unusable), ", ".join(unusable["token"].head(5)))
    categories = categories.assign(token=normalized).dropna(subset=["token"])
    return categories.drop_duplicates(["language", "token"]).reset_index(drop=True)


def at_fraction(df: pd.DataFrame, fraction: float) -> pd.DataFrame:
    """The rows of a labels or negatives artifact at one training fraction,
    without the fraction column."""
    return df[np.isclose(df["fraction"].astype(float), fraction)].drop(columns="fraction").reset_index(drop=True)


def test_labels(labels: pd.DataFrame) -> pd.DataFrame:
    """The test side of a labels artifact, once: test labels come from the test
    instances' own descriptions, so they are the same at every training fraction."""
    test = labels[labels["split"] == "test"].drop(columns="fraction")
    return test.drop_duplicates(["fold", "concept", "instance_id"]).reset_index(drop=True)


def read_fraction(path: str, artifact: str, fraction: float) -> pd.DataFrame:
    return at_fraction(read_table(path, artifact), fraction)


# --- evaluation ----------------------------------------------------------------------------

def evaluate_predictions(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from .evaluation import evaluate

    predictions = pd.concat([read_table(p, "predictions") for p in as_paths(inputs["predictions"])], ignore_index=True)
    summary = pd.concat([read_table(p, "classifier_summary") for p in as_paths(inputs["summaries"])], ignore_index=True)
    images = read_table(inputs["images"], "images")
    labels = {}
    for path in as_paths(inputs["labels"]):
        labels[Path(path).stem] = test_labels(read_table(path, "labels"))
    ev = params["evaluation"]
    trials, scores, skipped = evaluate(
        predictions,
        labels,
        images,
        summary,
        dataset=wildcards["dataset"],
        seed=params["seed"],
        n_trials=ev.get("n_trials", 10),
        positives=tuple(ev.get("positives", (3, 4))),
        negatives=tuple(ev.get("negatives", (4, 6))),
        threshold=ev.get("threshold", 0.5),
    )
    log.info("%d trial rows, %d score rows, %d (concept, fold) skipped", len(trials), len(scores), len(skipped))
    write_table(trials, outputs["trials"], "trials")
    write_table(scores, outputs["scores"], "scores")
    write_table(skipped, outputs["skipped"], "skipped")


# --- tables and figures ---------------------------------------------------------------------

def make_tables(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from .report_tables import experiment_tables

    scores = read_table(inputs["scores"], "scores")
    experiment_tables(scores, params["experiment"], outputs, seed=params["seed"])


def plot_figure(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from .report_figures import experiment_figure

    experiment_figure(wildcards["figure"], inputs, params["experiment"], outputs["png"], outputs["pdf"])
