"""Rule calibrate_final_models: per dataset and feature set, a calibration map
for every final classifier (language, method, concept), fit on the
out-of-fold probabilities of the final models' own setting and label rule
(cross_validate_final_models, `udm.evaluation.calibration`), with each
concept's base rate among the training instances; and the calibration's own
held-out scores and reliability curves."""

from __future__ import annotations

import logging
from pathlib import Path

import pandas as pd

from udm.core.artifacts import as_paths, read_table, write_table

log = logging.getLogger(__name__)


def wanted_maps(rates: pd.DataFrame, settings: dict) -> pd.DataFrame:
    """One row per final classifier: (language, method, latent_dim, concept)."""
    parts = []
    for method in sorted(settings["methods"]):
        latent = int(settings["latent_dim"]) if method == "udm" else None
        parts.append(rates[["language", "concept"]].assign(method=method, latent_dim=latent))
    out = pd.concat(parts, ignore_index=True)
    out["latent_dim"] = pd.array(out["latent_dim"], dtype="Int16")
    return out


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.evaluation.calibration import base_rates, bins, fold_priors, held_out, out_of_fold, scores
    from udm.models.calibration import fit_maps

    settings, spec = params["settings"], params["calibration"]
    fit = {"kind": spec["method"], "min_positives": spec["min_positives"], "min_negatives": spec["min_negatives"]}
    final_labels = {Path(p).stem: read_table(p, "labels") for p in as_paths(inputs["final_labels"])}
    rates = base_rates(final_labels)
    paths = as_paths(inputs.get("predictions", []))
    if paths:
        predictions = read_table(paths[0], "predictions")
        cv_labels = {Path(p).stem: read_table(p, "labels") for p in as_paths(inputs["labels"])}
        labels = {language: lab[lab["split"] == "test"] for language, lab in cv_labels.items()}
        oof = out_of_fold(predictions, labels, read_table(inputs["images"], "images"))
        # the final models' words only: a fold's concept they lack has no map to fit
        oof = oof.merge(rates[["language", "concept"]], on=["language", "concept"])
        priors = fold_priors(cv_labels)
    else:
        log.warning("no cross-validation of feature set %s: every map is the identity", wildcards["fs"])
        oof = out_of_fold(pd.DataFrame(), {}, None)
        priors = None
    log.info("%d out-of-fold predictions of the final models' setting", len(oof))
    # a pooled map moves to the concept's base rate among the final models' training instances
    final_priors = rates[["language", "concept", "base_rate"]].rename(columns={"base_rate": "prior"})
    maps = fit_maps(oof, wanted_maps(rates, settings), priors=final_priors, **fit)
    fractions = oof.groupby(["language", "method"])["fraction"].max().rename("fraction").reset_index()
    maps = maps.merge(fractions, on=["language", "method"], how="left").merge(rates, on=["language", "concept"])
    for (language, method), g in maps.groupby(["language", "method"]):
        counts = g["source"].value_counts().to_dict()
        log.info("%s %s: maps %s (out-of-fold fraction %s)", language, method, counts, g["fraction"].iloc[0])
    maps.insert(1, "features", wildcards["fs"])
    write_table(maps, outputs["calibration"], "calibration")
    held = held_out(oof, priors=priors, **fit)
    score = scores(held).assign(features=wildcards["fs"])
    for r in score.itertuples(index=False):
        log.info(
            "held-out %s %s: ECE %.3f -> %.3f, Brier %.3f -> %.3f",
            r.language,
            r.method,
            r.ece_raw,
            r.ece_calibrated,
            r.brier_raw,
            r.brier_calibrated,
        )
    write_table(score, outputs["scores"], "calibration_scores")
    write_table(bins(held).assign(features=wildcards["fs"]), outputs["bins"], "calibration_bins")
