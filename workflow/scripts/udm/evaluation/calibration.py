"""The calibration of the final models, and how well it works on held-out folds.

`out_of_fold` gathers the out-of-fold probabilities of the final models'
setting (cross_validate_final_models: trained as the final models are, with
their label rule, on the training folds at full data) with each held-out
image's label under the same rule.

`held_out` scores the calibration itself honestly: for every fold, the maps
are fit on the other folds' out-of-fold rows and applied to that fold's, so no
row is calibrated by a map that saw it. `scores` and `bins` summarize it per
(language, method, latent_dim): expected calibration error and Brier score
before and after, and the reliability curve.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from udm.core.artifacts import SCHEMAS
from udm.models.calibration import GROUP, calibrate, expected_calibration_error, fit_maps, reliability_bins

N_BINS = 10
# the calibration_scores artifact's columns but the feature set, which the stage adds
SCORE_COLUMNS = [c for c in SCHEMAS["calibration_scores"][0] if c != "features"]


def out_of_fold(
    predictions: pd.DataFrame, test_labels: Mapping[str, pd.DataFrame], images: pd.DataFrame
) -> pd.DataFrame:
    """Rows language, method, latent_dim, fraction, fold, concept, image_id,
    probability, label, weight of `predictions` (a ``predictions`` artifact of
    the final models' setting). `test_labels` per language: the test side of
    the folds' labels (fold, concept, instance_id, label); ambiguous instances
    (label -1) are left out. ``weight`` is 1 / the number of VAE seeds, so
    each image counts once for UDM as for the baselines."""
    if predictions.empty:
        return _empty_oof()
    inst = images[["image_id", "instance_id"]].astype(str)
    parts = []
    for language, lab in test_labels.items():
        lab = lab[lab["label"].isin([0, 1])][["fold", "concept", "instance_id", "label"]]
        parts.append(lab.assign(language=language))
    if not parts:
        return _empty_oof()
    labels = pd.concat(parts, ignore_index=True).merge(inst, on="instance_id")
    labels["fold"] = labels["fold"].astype(int)
    p = predictions.assign(fold=predictions["fold"].astype(int), image_id=predictions["image_id"].astype(str))
    rows = p.merge(labels, on=["language", "fold", "concept", "image_id"], how="inner")
    seeds = rows.groupby(["language", "method"])["vae_seed"].transform(lambda s: max(1, s.nunique()))
    out = pd.DataFrame(
        {
            "language": rows["language"].astype(str),
            "method": rows["method"].astype(str),
            "latent_dim": pd.array(rows["latent_dim"], dtype="Int16"),
            "fraction": rows["fraction"].astype(float),
            "fold": rows["fold"].astype(int),
            "concept": rows["concept"].astype(str),
            "image_id": rows["image_id"],
            "probability": rows["probability"].astype(np.float64),
            "label": rows["label"].astype(np.int8),
            "weight": 1.0 / seeds.astype(float),
        }
    )
    return out.sort_values(["language", "method", "concept", "fold", "image_id"], kind="mergesort").reset_index(
        drop=True
    )


def _empty_oof() -> pd.DataFrame:
    return pd.DataFrame(
        {
            "language": pd.Series(dtype=str),
            "method": pd.Series(dtype=str),
            "latent_dim": pd.array([], dtype="Int16"),
            "fraction": pd.Series(dtype=float),
            "fold": pd.Series(dtype=int),
            "concept": pd.Series(dtype=str),
            "image_id": pd.Series(dtype=str),
            "probability": pd.Series(dtype=float),
            "label": pd.Series(dtype=np.int8),
            "weight": pd.Series(dtype=float),
        }
    )


def held_out(
    oof: pd.DataFrame, *, kind: str, min_positives: int, min_negatives: int, priors: pd.DataFrame | None = None
) -> pd.DataFrame:
    """`oof` with ``calibrated`` (each fold's rows under the maps fit on the
    other folds) and ``source`` (concept / pooled / none) added. `priors`:
    language, fold, concept, prior - the base rate of each fold's training
    set (`fold_priors`), for the pooled maps (`udm.models.calibration`)."""
    parts = []
    for fold in sorted(oof["fold"].unique()):
        test = oof[oof["fold"] == fold]
        maps = fit_maps(
            oof[oof["fold"] != fold],
            test,
            kind=kind,
            min_positives=min_positives,
            min_negatives=min_negatives,
            priors=None if priors is None else priors[priors["fold"] == fold],
        )
        keys = [*GROUP, "concept"]
        test = test.merge(maps[[*keys, "source"]], on=keys, how="left")
        parts.append(test.assign(calibrated=calibrate(test, maps)))
    if not parts:
        return oof.assign(calibrated=pd.Series(dtype=float), source=pd.Series(dtype=str))
    return pd.concat(parts, ignore_index=True)


def scores(held: pd.DataFrame) -> pd.DataFrame:
    """Per (language, method, latent_dim): concepts, those on the pooled map,
    predictions (images), ECE and Brier score of the raw and calibrated
    probabilities on the held-out folds."""
    rows = []
    for key, g in held.groupby(GROUP, dropna=False, sort=True):
        y, w = g["label"].to_numpy(float), g["weight"].to_numpy(float)
        raw, cal = g["probability"].to_numpy(float), g["calibrated"].to_numpy(float)
        concept_source = g.groupby(["concept", "fold"])["source"].first()
        rows.append(
            {
                **dict(zip(GROUP, key)),
                "fraction": float(g["fraction"].max()),
                "n_concepts": int(g["concept"].nunique()),
                # concept-folds on the pooled map, as a share of all
                "share_pooled": float((concept_source != "concept").mean()),
                "n_predictions": float(w.sum()),
                "ece_raw": expected_calibration_error(raw, y, w, N_BINS),
                "ece_calibrated": expected_calibration_error(cal, y, w, N_BINS),
                "brier_raw": float(np.average((raw - y) ** 2, weights=w)),
                "brier_calibrated": float(np.average((cal - y) ** 2, weights=w)),
            }
        )
    out = pd.DataFrame(rows, columns=SCORE_COLUMNS)
    out["latent_dim"] = pd.array(out["latent_dim"], dtype="Int16")
    return out


def bins(held: pd.DataFrame) -> pd.DataFrame:
    """The reliability curves: per (language, method, latent_dim) and
    probabilities (raw / calibrated), the bins of `reliability_bins`."""
    parts = []
    for key, g in held.groupby(GROUP, dropna=False, sort=True):
        y, w = g["label"].to_numpy(float), g["weight"].to_numpy(float)
        for which, column in (("raw", "probability"), ("calibrated", "calibrated")):
            b = reliability_bins(g[column].to_numpy(float), y, w, N_BINS)
            parts.append(b.assign(**dict(zip(GROUP, key)), probabilities=which))
    if not parts:
        return pd.DataFrame(columns=[*GROUP, "probabilities", "bin", "weight", "confidence", "frequency"])
    out = pd.concat(parts, ignore_index=True)
    out["latent_dim"] = pd.array(out["latent_dim"], dtype="Int16")
    return out[[*GROUP, "probabilities", "bin", "weight", "confidence", "frequency"]]


def fold_priors(labels: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """Per language, fold and concept: the share of positives among the
    labelled training instances of the fold (the base rate the fold's
    classifier saw) - from the training side only, so a held-out fold's labels
    never set it."""
    parts = []
    for language, lab in sorted(labels.items()):
        train = lab[(lab["split"] == "train") & lab["label"].isin([0, 1])]
        g = train.assign(pos=train["label"] == 1).groupby(["fold", "concept"])["pos"].mean().reset_index()
        parts.append(g.rename(columns={"pos": "prior"}).assign(language=language))
    if not parts:
        return pd.DataFrame(columns=["language", "fold", "concept", "prior"])
    out = pd.concat(parts, ignore_index=True)
    out["fold"] = out["fold"].astype(int)
    return out[["language", "fold", "concept", "prior"]]


def base_rates(final_labels: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """Per language and concept of the final models: the share of the training
    instances labelled 1 among those labelled 0 or 1 (``base_rate``), and the
    counts."""
    parts = []
    for language, lab in sorted(final_labels.items()):
        lab = lab[lab["label"].isin([0, 1])]
        g = lab.groupby("concept")["label"].agg(["sum", "count"]).reset_index()
        parts.append(
            pd.DataFrame(
                {
                    "language": language,
                    "concept": g["concept"].astype(str),
                    "n_pos_instances": g["sum"].astype("int32"),
                    "n_instances": g["count"].astype("int32"),
                    "base_rate": g["sum"] / g["count"],
                }
            )
        )
    return (
        pd.concat(parts, ignore_index=True)
        if parts
        else pd.DataFrame(columns=["language", "concept", "n_pos_instances", "n_instances", "base_rate"])
    )
