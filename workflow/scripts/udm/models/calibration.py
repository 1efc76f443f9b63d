"""Calibration of word classifiers from out-of-fold probabilities.

A final classifier is trained on every instance, so nothing is left to
calibrate it on; the cross-validation's classifiers of the same setting
(language, negatives, method, latent size) scored every instance once, while it
was held out. Those out-of-fold probabilities, with the held-out instances'
labels (1: the word applies, 0: no description uses it; ambiguous instances
are in neither), are what a map raw -> calibrated probability is fit on, per
concept - the cross-validated calibration of scikit-learn's
``CalibratedClassifierCV(ensemble=False)``. Nothing of the new objects is used.

Maps:
- ``platt``: p' = sigmoid(a * logit(p) + b), fit by Newton's method with
  Platt's smoothed targets ((n+ + 1) / (n+ + 2) and 1 / (n- + 2)), so a
  perfectly separated concept still gets a finite map. Strictly increasing
  for a > 0: a word's order of images does not change.
- ``isotonic``: a non-decreasing step function (scikit-learn's isotonic
  regression on the same smoothed targets), applied by linear interpolation.

Fallback (``source``): a concept with fewer than `min_positives` positive or
`min_negatives` negative out-of-fold images gets the map fit on all concepts
of its (language, method) pooled (``pooled``), with its intercept moved from
the pool's prior to the concept's own (the prior correction of Saerens et al.
2002: b + logit(prior) - logit(pool prior)), where the concept's prior is
known - the base rate of the training set of the classifier being calibrated.
The pooled map alone would give a rare word the average word's probabilities:
a word with 3 positive training objects has no out-of-fold positive at all
(the cross-validation trains it only in folds where every positive is in the
training set), so its own out-of-fold rows cannot say how often it applies.
A method without any out-of-fold prediction keeps its raw probability
(``none``).

Probabilities are clipped to [EPS, 1 - EPS] before the logit: the stored
probabilities are float32, which cannot tell 1 - 1e-8 from 1.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

EPS = 1e-7
KINDS = ("platt", "isotonic")
# the columns of a fitted map (one row per language, method, latent_dim, concept)
MAP_COLUMNS = ["kind", "source", "n_oof", "n_oof_pos", "a", "b", "x", "y"]
GROUP = ["language", "method", "latent_dim"]


def logit(p: np.ndarray) -> np.ndarray:
    p = np.clip(np.asarray(p, dtype=np.float64), EPS, 1 - EPS)
    return np.log(p) - np.log1p(-p)


def _sigmoid(m: np.ndarray) -> np.ndarray:
    return np.exp(-np.logaddexp(0.0, -m))


def smoothed_targets(y: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Platt's targets: (n+ + 1) / (n+ + 2) for positives, 1 / (n- + 2) for negatives."""
    n_pos, n_neg = float(w[y == 1].sum()), float(w[y == 0].sum())
    return np.where(y == 1, (n_pos + 1) / (n_pos + 2), 1 / (n_neg + 2))


def fit_platt(
    x: np.ndarray, t: np.ndarray, w: np.ndarray, groups: np.ndarray, n_groups: int, iterations: int = 100
) -> tuple[np.ndarray, np.ndarray]:
    """(a, b) per group minimizing the weighted cross-entropy of sigmoid(a x + b)
    against targets t: every group's Newton step at once (a group's sums by
    bincount), halved where it would not lower that group's loss."""

    def loss(a, b):
        m = a[groups] * x + b[groups]
        per = t * np.logaddexp(0.0, -m) + (1 - t) * np.logaddexp(0.0, m)
        return np.bincount(groups, weights=w * per, minlength=n_groups)

    sw = np.bincount(groups, weights=w, minlength=n_groups)
    prior = np.bincount(groups, weights=w * t, minlength=n_groups) / np.maximum(sw, 1e-300)
    a = np.zeros(n_groups)
    b = logit(prior)
    current = loss(a, b)
    active = sw > 0
    for _ in range(iterations):
        m = a[groups] * x + b[groups]
        p = _sigmoid(m)
        r, s = w * (p - t), w * p * (1 - p)
        ga, gb = np.bincount(groups, r * x, n_groups), np.bincount(groups, r, n_groups)
        # converged: the gradient is negligible against the group's weight
        active &= np.maximum(np.abs(ga), np.abs(gb)) > 1e-9 * np.maximum(sw, 1.0)
        if not active.any():
            break
        haa = np.bincount(groups, s * x * x, n_groups) + 1e-9
        hab = np.bincount(groups, s * x, n_groups)
        hbb = np.bincount(groups, s, n_groups) + 1e-9
        det = haa * hbb - hab * hab
        ok = det > 0
        da = np.where(ok, (hbb * ga - hab * gb) / np.where(ok, det, 1), ga / haa) * active
        db = np.where(ok, (haa * gb - hab * ga) / np.where(ok, det, 1), gb / hbb) * active
        step = np.ones(n_groups)
        pending = active.copy()
        for _ in range(40):  # step halving, per group, until the loss does not rise
            new = loss(a - step * da, b - step * db)
            better = pending & (new <= current + 1e-12 * np.abs(current))
            a = np.where(better, a - step * da, a)
            b = np.where(better, b - step * db, b)
            current = np.where(better, new, current)
            pending &= ~better
            if not pending.any():
                break
            step = np.where(pending, step / 2, step)
        active &= ~pending  # no step lowers the loss: at the optimum within rounding
    return a, b


def fit_isotonic(p: np.ndarray, t: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The thresholds (x, y) of a non-decreasing map p -> t (interpolated between them)."""
    from sklearn.isotonic import IsotonicRegression

    iso = IsotonicRegression(y_min=0.0, y_max=1.0, out_of_bounds="clip").fit(p, t, sample_weight=w)
    return np.asarray(iso.X_thresholds_, dtype=np.float64), np.asarray(iso.y_thresholds_, dtype=np.float64)


def apply_map(p: np.ndarray, kind: str, a: float, b: float, x, y) -> np.ndarray:
    """Calibrated probabilities of raw probabilities `p` under one map."""
    p = np.asarray(p, dtype=np.float64)
    if kind == "platt":
        return _sigmoid(a * logit(p) + b)
    if kind == "isotonic":
        return np.interp(np.clip(p, EPS, 1 - EPS), np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
    return p.copy()  # identity: no out-of-fold predictions to fit on


def fit_maps(
    oof: pd.DataFrame,
    wanted: pd.DataFrame,
    *,
    kind: str,
    min_positives: int,
    min_negatives: int,
    priors: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """One map per row of `wanted` (language, method, latent_dim, concept).

    `oof`: out-of-fold rows language, method, latent_dim, concept, probability,
    label (0/1), weight (1 / the VAE seeds, so n_oof counts images).
    `priors`: language, concept, prior - the base rate of the training set of
    the classifiers the maps are for, which moves a pooled map to the
    concept's prior (module text); without it a pooled map is not moved.
    Returns `wanted`'s columns and MAP_COLUMNS."""
    if kind not in KINDS:
        raise ValueError(f"unknown calibration kind {kind!r} (known: {', '.join(KINDS)})")
    keys = [*GROUP, "concept"]
    wanted = wanted[keys].drop_duplicates().reset_index(drop=True)
    oof = oof[[*keys, "probability", "label", "weight"]]
    counts = (
        oof.assign(pos=oof["weight"] * (oof["label"] == 1), neg=oof["weight"] * (oof["label"] == 0))
        .groupby(keys, dropna=False)[["pos", "neg"]]
        .sum()
        .reset_index()
    )
    out = wanted.merge(counts, on=keys, how="left").fillna({"pos": 0.0, "neg": 0.0})
    own = (out["pos"] >= min_positives) & (out["neg"] >= min_negatives)
    fitted = {}
    # own maps, for the concepts with enough out-of-fold images
    own_keys = out.loc[own, keys]
    rows = oof.merge(own_keys, on=keys, how="inner")
    fitted.update(_fit_groups(rows, keys, kind))
    # pooled maps, one per (language, method, latent_dim)
    pool_rows = oof.merge(out[GROUP].drop_duplicates(), on=GROUP, how="inner")
    pooled = _fit_groups(pool_rows, GROUP, kind)
    pool_priors = _pool_priors(pool_rows)
    prior = np.full(len(out), np.nan)
    if priors is not None:
        prior = out[["language", "concept"]].merge(priors, on=["language", "concept"], how="left")["prior"].to_numpy()
    records = []
    for r, is_own, concept_prior in zip(out.itertuples(index=False), own, prior):
        key = tuple(getattr(r, k) for k in keys)
        group = key[:3]
        if is_own:
            fit, source = fitted[_norm(key)], "concept"
        elif _norm(group) in pooled:
            fit, source = _shifted(pooled[_norm(group)], concept_prior, pool_priors[_norm(group)]), "pooled"
        else:
            fit, source = ("identity", np.nan, np.nan, None, None), "none"
        records.append((*fit, source, float(r.pos + r.neg), float(r.pos)))
    maps = pd.DataFrame(records, columns=["kind", "a", "b", "x", "y", "source", "n_oof", "n_oof_pos"])
    return pd.concat([out[keys], maps], axis=1)[[*keys, *MAP_COLUMNS]]


def _pool_priors(rows: pd.DataFrame) -> dict[tuple, float]:
    """Per (language, method, latent_dim): the weighted share of positives of
    the rows its pooled map was fit on."""
    if rows.empty:
        return {}
    g = rows.assign(pos=rows["weight"] * (rows["label"] == 1)).groupby(GROUP, dropna=False)[["pos", "weight"]].sum()
    return {_norm(k): float(v.pos / v.weight) for k, v in g.iterrows()}


def _shifted(fit: tuple, prior: float, pool_prior: float) -> tuple:
    """A pooled Platt map with its intercept moved from the pool's prior to
    `prior`; unchanged without a prior (NaN) and for isotonic maps, whose
    steps have no intercept to move."""
    kind, a, b, x, y = fit
    if kind != "platt" or not np.isfinite(prior):
        return fit
    shift = float(logit(np.array([prior]))[0] - logit(np.array([pool_prior]))[0])
    return kind, a, b + shift, x, y


def _norm(key: Sequence) -> tuple:
    return tuple(None if (v is None or (not isinstance(v, str) and pd.isna(v))) else v for v in key)


def _fit_groups(rows: pd.DataFrame, keys: list[str], kind: str) -> dict[tuple, tuple]:
    """key -> (kind, a, b, x, y), one map per group of `rows` by `keys`."""
    if rows.empty:
        return {}
    codes, uniques = pd.MultiIndex.from_frame(rows[keys]).factorize()
    y = rows["label"].to_numpy(dtype=np.int64)
    w = rows["weight"].to_numpy(dtype=np.float64)
    t = np.empty(len(rows))
    for g in range(len(uniques)):  # Platt's targets count each group's own positives and negatives
        sel = codes == g
        t[sel] = smoothed_targets(y[sel], w[sel])
    p = rows["probability"].to_numpy(dtype=np.float64)
    out = {}
    if kind == "platt":
        a, b = fit_platt(logit(p), t, w, codes, len(uniques))
        for g, key in enumerate(uniques):
            out[_norm(key)] = ("platt", float(a[g]), float(b[g]), None, None)
    else:
        for g, key in enumerate(uniques):
            sel = codes == g
            x, yy = fit_isotonic(np.clip(p[sel], EPS, 1 - EPS), t[sel], w[sel])
            out[_norm(key)] = ("isotonic", np.nan, np.nan, x.tolist(), yy.tolist())
    return out


def calibrate(probabilities: pd.DataFrame, maps: pd.DataFrame) -> np.ndarray:
    """Calibrated probabilities of `probabilities` rows (language, method,
    latent_dim, concept, probability) under `maps` (fit_maps' rows); a row
    without a map keeps its probability."""
    keys = [*GROUP, "concept"]
    out = probabilities["probability"].to_numpy(dtype=np.float64).copy()
    index = pd.MultiIndex.from_frame(maps[keys].astype(object).where(maps[keys].notna(), None))
    rows = pd.MultiIndex.from_frame(probabilities[keys].astype(object).where(probabilities[keys].notna(), None))
    pos = index.get_indexer(rows)
    for m in np.unique(pos[pos >= 0]):
        sel = pos == m
        r = maps.iloc[int(m)]
        out[sel] = apply_map(out[sel], r["kind"], r["a"], r["b"], r["x"], r["y"])
    return out


def expected_calibration_error(p: np.ndarray, y: np.ndarray, w: np.ndarray, n_bins: int = 10) -> float:
    """Weighted ECE over equal-width bins: sum over bins of |mean p - share of
    positives| times the bin's share of the weight."""
    bins = reliability_bins(p, y, w, n_bins)
    total = bins["weight"].sum()
    if total <= 0:
        return float("nan")
    return float((bins["weight"] * (bins["confidence"] - bins["frequency"]).abs()).sum() / total)


def reliability_bins(p: np.ndarray, y: np.ndarray, w: np.ndarray, n_bins: int = 10) -> pd.DataFrame:
    """Per non-empty equal-width bin of p: bin, weight, mean p (confidence),
    weighted share of positives (frequency)."""
    p, y, w = (np.asarray(v, dtype=np.float64) for v in (p, y, w))
    b = np.minimum((p * n_bins).astype(int), n_bins - 1)
    weight = np.bincount(b, w, n_bins)
    conf = np.bincount(b, w * p, n_bins)
    freq = np.bincount(b, w * y, n_bins)
    keep = weight > 0
    return pd.DataFrame(
        {
            "bin": np.flatnonzero(keep).astype("int16"),
            "weight": weight[keep],
            "confidence": conf[keep] / weight[keep],
            "frequency": freq[keep] / weight[keep],
        }
    )
