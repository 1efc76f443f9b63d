"""The paper's evaluation protocol: sampled test trials per concept and fold.

For every (language, fold, concept) that has predictions, the *positive pool* is the
test images of test instances labelled 1 and the *negative pool* the test images of
test instances labelled 0 (ambiguous instances, label -1, are in neither).  Each
trial draws 3-4 positives and 4-6 negatives, distinct images, without replacement.
The generator of a trial is ``rng(seed, dataset, language, concept, fold, trial)``:
it does not depend on the features, negatives strategy, training fraction or method,
so every classifier of the same (language, fold, concept) is scored on the very same
images (a paired comparison).  Samples are drawn once and joined to the predictions,
which keeps scoring a few million prediction rows down to seconds.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
import pyarrow as pa

from udm.core.artifacts import SCHEMAS
from udm.core.errors import InputError
from udm.core.seeds import rng
from udm.evaluation.coded import CodedPredictions, code_predictions

POOL_KEYS = ["language", "fold", "concept"]
# vae_seed: UDM has one classifier per VAE seed (null for the baselines)
SETTING_KEYS = ["language", "features", "negatives", "fraction", "method", "latent_dim", "vae_seed"]
GROUP_KEYS = SETTING_KEYS + ["fold", "concept"]
SUMMARY_KEYS = ["language", "features", "negatives", "fraction", "fold", "concept"]


# ---------------------------------------------------------------- metrics


def binary_metrics(tp, fp, fn):
    """Precision, recall and F1 from counts (arrays or scalars), each 0 where its
    denominator is 0 (the paper's convention: an undefined score counts as 0)."""
    tp = np.asarray(tp, dtype=float)
    fp = np.asarray(fp, dtype=float)
    fn = np.asarray(fn, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        precision = np.where(tp + fp > 0, tp / (tp + fp), 0.0)
        recall = np.where(tp + fn > 0, tp / (tp + fn), 0.0)
        # 2TP / (2TP + FP + FN) equals the harmonic mean of P and R where both are
        # defined, and is 0 whenever TP is 0.
        f1 = np.where(2 * tp + fp + fn > 0, 2 * tp / (2 * tp + fp + fn), 0.0)
    return precision, recall, f1


def micro_f1(tp, fp, fn) -> float:
    """F1 of pooled counts (0 when nothing was positive in truth or prediction)."""
    return float(binary_metrics(np.sum(tp), np.sum(fp), np.sum(fn))[2])


# ---------------------------------------------------------------- pools and sampling


def image_pools(
    labels: Mapping[str, pd.DataFrame],
    images: pd.DataFrame,
    keys: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """Test images eligible as positives (label 1) or negatives (label 0).

    Returns language, fold, concept, image_id, label sorted by those columns (so the
    pool order, and hence the sample, depends only on the ids).  `keys`, if given,
    restricts the result to its (language, fold, concept) rows.
    """
    image_map = images[["image_id", "instance_id"]]
    parts = []
    for language in sorted(labels):
        lab = labels[language]
        missing = [c for c in ("fold", "concept", "instance_id", "split", "label") if c not in lab.columns]
        if missing:
            raise InputError(f"labels[{language}]", f"missing columns {missing}")
        dup = lab.duplicated(["fold", "concept", "instance_id"])
        if dup.any():
            row = lab[dup].iloc[0]
            raise InputError(
                f"labels[{language}]",
                f"duplicate label for fold {row['fold']}, concept {row['concept']!r}, instance {row['instance_id']!r}",
                where=f"row {int(np.flatnonzero(dup.to_numpy())[0])}",
            )
        test = lab.loc[
            (lab["split"] == "test") & lab["label"].isin([0, 1]), ["fold", "concept", "instance_id", "label"]
        ]
        test = test.assign(language=language)
        if keys is not None:
            test = test.merge(keys[POOL_KEYS].drop_duplicates(), on=POOL_KEYS, how="inner")
        parts.append(test)
    if not parts:
        return pd.DataFrame(
            {
                c: pd.Series(dtype=t)
                for c, t in [
                    ("language", "str"),
                    ("fold", "int64"),
                    ("concept", "str"),
                    ("image_id", "str"),
                    ("label", "int8"),
                ]
            }
        )
    pools = pd.concat(parts, ignore_index=True).merge(image_map, on="instance_id", how="inner")
    pools = pools[["language", "fold", "concept", "image_id", "label"]]
    pools["label"] = pools["label"].astype("int8")
    return pools.sort_values(["language", "fold", "concept", "image_id"], kind="mergesort").reset_index(drop=True)


def sample_trials(
    pools: pd.DataFrame,
    *,
    dataset: str,
    seed: int,
    n_trials: int = 10,
    positives: tuple[int, int] = (3, 4),
    negatives: tuple[int, int] = (4, 6),
) -> pd.DataFrame:
    """Draw the test images of every trial of every (language, fold, concept) whose
    positive and negative pools are both non-empty.

    Trial t draws n_pos uniformly from positives (inclusive range) and n_neg from
    negatives, capped at the pool size (then the whole pool is taken), and samples
    that many distinct images.  Returns one row per drawn image: language, fold,
    concept, trial, image_id, label, n_pos, n_neg (the numbers actually drawn),
    n_pos_pool, n_neg_pool.
    """
    _check_range("positives", positives)
    _check_range("negatives", negatives)
    if n_trials < 1:
        raise InputError(None, f"evaluation.n_trials must be at least 1, got {n_trials}")
    columns = [
        "language",
        "fold",
        "concept",
        "trial",
        "image_id",
        "label",
        "n_pos",
        "n_neg",
        "n_pos_pool",
        "n_neg_pool",
    ]
    is_pos = pools["label"].to_numpy() == 1
    drawn: list[np.ndarray] = []  # row positions in `pools`, per trial
    meta: list[tuple[int, int, int, int, int]] = []  # (trial, k_pos, k_neg, pool sizes)
    for (language, fold, concept), idx in pools.groupby(POOL_KEYS, sort=True).indices.items():
        idx = np.sort(idx)  # pool order = image_id order (pools are sorted)
        pos, neg = idx[is_pos[idx]], idx[~is_pos[idx]]
        if len(pos) == 0 or len(neg) == 0:
            continue
        for trial in range(n_trials):
            gen = rng(seed, dataset, language, concept, int(fold), trial)
            want_pos = int(gen.integers(positives[0], positives[1] + 1))
            want_neg = int(gen.integers(negatives[0], negatives[1] + 1))
            k_pos, k_neg = min(want_pos, len(pos)), min(want_neg, len(neg))
            drawn.append(pos[gen.choice(len(pos), size=k_pos, replace=False)])
            drawn.append(neg[gen.choice(len(neg), size=k_neg, replace=False)])
            meta.append((trial, k_pos, k_neg, len(pos), len(neg)))
    if not meta:
        empty = pools.iloc[:0][["language", "fold", "concept", "image_id", "label"]]
        return empty.assign(
            trial=np.int16(0), n_pos=np.int16(0), n_neg=np.int16(0), n_pos_pool=np.int32(0), n_neg_pool=np.int32(0)
        )[columns]
    rows = np.concatenate(drawn)
    trial, k_pos, k_neg, n_pos_pool, n_neg_pool = (np.array(m) for m in zip(*meta))
    size = k_pos + k_neg
    out = pools.iloc[rows][["language", "fold", "concept", "image_id", "label"]].reset_index(drop=True)
    out["trial"] = np.repeat(trial, size).astype(np.int16)
    out["n_pos"] = np.repeat(k_pos, size).astype(np.int16)
    out["n_neg"] = np.repeat(k_neg, size).astype(np.int16)
    out["n_pos_pool"] = np.repeat(n_pos_pool, size).astype(np.int32)
    out["n_neg_pool"] = np.repeat(n_neg_pool, size).astype(np.int32)
    return out[columns]


def skipped_concepts(keys: pd.DataFrame, pools: pd.DataFrame) -> pd.DataFrame:
    """(language, fold, concept) rows of `keys` that cannot be evaluated, with the
    reason, the pool sizes and how many trained classifiers this leaves unscored."""
    counts = (
        pools.assign(pos=pools["label"] == 1, neg=pools["label"] == 0)
        .groupby(POOL_KEYS, sort=False)[["pos", "neg"]]
        .sum()
        .rename(columns={"pos": "n_pos_pool", "neg": "n_neg_pool"})
        .reset_index()
    )
    per_key = keys.groupby(POOL_KEYS, sort=False).size().rename("n_classifiers").reset_index()
    out = per_key.merge(counts, on=POOL_KEYS, how="left")
    out[["n_pos_pool", "n_neg_pool"]] = out[["n_pos_pool", "n_neg_pool"]].fillna(0).astype("int32")
    no_pos, no_neg = out["n_pos_pool"] == 0, out["n_neg_pool"] == 0
    out = out[no_pos | no_neg].copy()
    reason = np.where(
        no_pos[out.index] & no_neg[out.index],
        "no positive and no negative test image",
        np.where(no_pos[out.index], "no positive test image", "no negative test image"),
    )
    out["reason"] = pd.Series(reason, index=out.index, dtype="str")
    out = out[["language", "fold", "concept", "reason", "n_pos_pool", "n_neg_pool", "n_classifiers"]]
    return out.sort_values(POOL_KEYS, kind="mergesort").reset_index(drop=True)


# ---------------------------------------------------------------- scoring


def evaluate(
    predictions: pd.DataFrame | pa.Table,
    labels: Mapping[str, pd.DataFrame],
    images: pd.DataFrame,
    summary: pd.DataFrame,
    *,
    dataset: str,
    seed: int,
    n_trials: int = 10,
    positives: tuple[int, int] = (3, 4),
    negatives: tuple[int, int] = (4, 6),
    threshold: float = 0.5,
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """Score every trained classifier with the paired trial protocol.

    Returns (trials, scores, skipped): the "trials" artifact (one row per classifier
    and trial), the "scores" artifact (one row per classifier: counts summed and
    precision / recall / F1 averaged over trials, plus n_train_mentions,
    n_pos_instances and tn) and the (language, fold, concept) rows that were skipped
    because a pool was empty.
    """
    _check_columns(predictions)
    # Work on integer codes: gid = classifier (settings, method, fold, concept),
    # img = image, sid = sampled (language, fold, concept).  String joins on millions
    # of rows are what would make this slow.
    coded = code_predictions(predictions, GROUP_KEYS)
    _check_predictions(coded)
    gid, groups, img, img_ids = coded.gid, coded.groups, coded.img, coded.image_ids
    n_groups = len(groups)
    missing_lang = sorted(set(groups["language"].unique()) - set(labels))
    if missing_lang:
        raise InputError("predictions", f"no labels given for language(s) {missing_lang}")

    pools = image_pools(labels, images, groups)
    skipped = skipped_concepts(groups, pools)
    samples = sample_trials(
        pools, dataset=dataset, seed=seed, n_trials=n_trials, positives=positives, negatives=negatives
    )

    sample_groups = samples[POOL_KEYS].drop_duplicates().reset_index(drop=True)
    sample_groups["sid"] = np.arange(len(sample_groups), dtype=np.int64)
    s = samples.merge(sample_groups, on=POOL_KEYS, how="left")
    radix = len(img_ids) + 1  # +1: a sampled image nobody predicted gets code 0
    s_img = pd.Index(img_ids).get_indexer(s["image_id"]) + 1
    s_sid = s["sid"].to_numpy()
    group_sid = groups.merge(sample_groups, on=POOL_KEYS, how="left")["sid"].fillna(-1).to_numpy(np.int64)

    row_sid = group_sid[gid]
    rows = np.flatnonzero(row_sid >= 0)  # classifiers of skipped concepts drop out here
    j_row, j_sample = _join_on_keys(row_sid[rows] * radix + img[rows] + 1, s_sid * radix + s_img)
    j_row = rows[j_row]
    j_gid = gid[j_row]
    j_trial, j_label = s["trial"].to_numpy()[j_sample], s["label"].to_numpy()[j_sample]

    # paired comparison: a classifier must have scored every sampled image
    expected = np.bincount(s_sid, minlength=len(sample_groups))
    got = np.bincount(j_gid, minlength=n_groups)
    scored = group_sid >= 0
    short = np.flatnonzero(scored & (got < expected[np.maximum(group_sid, 0)]))
    if len(short):
        _raise_incomplete(
            groups.iloc[short[0]],
            set(img_ids[img[gid == short[0]]]),
            s.loc[s_sid == group_sid[short[0]], "image_id"],
        )

    positive = coded.probability[j_row] > threshold
    truth = j_label == 1
    cell = j_gid * n_trials + j_trial
    size = n_groups * n_trials

    def count(mask):
        return np.bincount(cell[mask], minlength=size).reshape(n_groups, n_trials)

    tp, fp = count(positive & truth), count(positive & ~truth)
    fn, tn = count(~positive & truth), count(~positive & ~truth)

    keep = np.flatnonzero(scored)
    sizes = s.drop_duplicates(["sid", "trial"])
    n_pos = np.zeros((len(sample_groups), n_trials), dtype=np.int16)
    n_neg = np.zeros((len(sample_groups), n_trials), dtype=np.int16)
    n_pos[sizes["sid"], sizes["trial"]] = sizes["n_pos"]
    n_neg[sizes["sid"], sizes["trial"]] = sizes["n_neg"]

    info = _attach_summary(groups.iloc[keep].reset_index(drop=True), summary)
    counts = {"tp": tp[keep], "fp": fp[keep], "fn": fn[keep], "tn": tn[keep]}
    precision, recall, f1 = binary_metrics(counts["tp"], counts["fp"], counts["fn"])

    trials = info.loc[info.index.repeat(n_trials), GROUP_KEYS + ["category"]].reset_index(drop=True)
    trials["trial"] = np.tile(np.arange(n_trials, dtype=np.int16), len(info))
    trials["n_pos"] = n_pos[group_sid[keep]].ravel()
    trials["n_neg"] = n_neg[group_sid[keep]].ravel()
    for name, values in counts.items():
        trials[name] = values.ravel().astype(np.int32)
    trials["precision"], trials["recall"], trials["f1"] = precision.ravel(), recall.ravel(), f1.ravel()

    scores = info.copy()
    scores["n_trials"] = np.int16(n_trials)
    for name, values in counts.items():
        scores[name] = values.sum(axis=1).astype(np.int32)
    scores["precision"], scores["recall"], scores["f1"] = precision.mean(1), recall.mean(1), f1.mean(1)

    # column order and sort keys of the artifacts (udm.core.artifacts.SCHEMAS); scores keep
    # three extra columns for the tables (tn, n_train_mentions, n_pos_instances)
    trial_columns, trial_keys = SCHEMAS["trials"]
    score_columns, score_keys = SCHEMAS["scores"]
    scores = scores[[*score_columns, "tn", "n_train_mentions", "n_pos_instances"]]
    trials = trials[list(trial_columns)]
    trials = trials.sort_values(list(trial_keys), kind="mergesort", na_position="first").reset_index(drop=True)
    scores = scores.sort_values(list(score_keys), kind="mergesort", na_position="first").reset_index(drop=True)
    return trials, scores, skipped


# ---------------------------------------------------------------- checks and joins


def _check_range(name: str, bounds: tuple[int, int]) -> None:
    lo, hi = bounds
    if not (1 <= lo <= hi):
        raise InputError(None, f"evaluation.{name} must be [low, high] with 1 <= low <= high, got {list(bounds)}")


def _check_columns(predictions: pd.DataFrame | pa.Table) -> None:
    names = predictions.column_names if isinstance(predictions, pa.Table) else list(predictions.columns)
    missing = [c for c in GROUP_KEYS + ["image_id", "probability"] if c not in names]
    if missing:
        raise InputError("predictions", f"missing columns {missing}")


def _check_predictions(coded: CodedPredictions) -> None:
    """Probabilities in [0, 1]; a latent size and VAE seed together (the
    embedding's classifiers, UDM's always).  Method, latent size and seed are group keys, so they are checked on
    each classifier's first row, and a bad group's first row is the first bad row."""
    prob = coded.probability.astype(float, copy=False)
    bad = ~np.isfinite(prob) | (prob < 0) | (prob > 1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError("predictions", f"probability {prob[i]!r} is not in [0, 1]", where=f"row {i}")
    groups = coded.groups
    # a method's name is any config can declare (udm.models.methods.interface); the
    # embedding's classifiers (udm, plug-ins reading it) have both a latent size
    # and a VAE seed, every other classifier neither
    latent, seed = groups["latent_dim"].notna().to_numpy(), groups["vae_seed"].notna().to_numpy()
    is_udm = (groups["method"] == "udm").to_numpy()
    for column, wrong in (("latent_dim", latent != seed), ("vae_seed", is_udm & ~seed)):
        if wrong.any():
            raise InputError(
                "predictions",
                f"{column} must be set with the other for an embedding's classifier (udm) and null for the others",
                where=f"row {coded.first_row[_first_group(coded, wrong)]}",
            )


def _first_group(coded: CodedPredictions, mask: np.ndarray) -> int:
    """The group, among those in `mask`, whose first row comes first."""
    candidates = np.flatnonzero(mask)
    return int(candidates[np.argmin(coded.first_row[candidates])])


def _join_on_keys(left: np.ndarray, right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions (i, j) of every pair with left[i] == right[j]: an inner join of
    millions of left keys with a few thousand right keys, by hashing the right
    keys' distinct values once."""
    distinct, right_code = np.unique(right, return_inverse=True)
    order = np.argsort(right_code, kind="stable")
    count = np.bincount(right_code, minlength=len(distinct))
    start = np.cumsum(count) - count
    code = pd.Index(distinct).get_indexer(left)
    hit = np.flatnonzero(code >= 0)
    n = count[code[hit]]
    i = np.repeat(hit, n)
    offset = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
    j = order[np.repeat(start[code[hit]], n) + offset]
    return i, j


def _raise_incomplete(group: pd.Series, have: set, need: pd.Series) -> None:
    """Every classifier must have a probability for every sampled image of its
    (language, fold, concept), otherwise the comparison would not be paired."""
    lacking = sorted(set(need.astype(str)) - {str(x) for x in have})
    described = ", ".join(f"{k}={group[k]}" for k in GROUP_KEYS)
    raise InputError(
        "predictions", f"classifier ({described}) has no probability for sampled test image(s) {lacking[:5]}"
    )


def _attach_summary(trials: pd.DataFrame, summary: pd.DataFrame) -> pd.DataFrame:
    cols = SUMMARY_KEYS + ["category", "n_train_pos", "n_train_neg", "n_train_mentions", "n_pos_instances"]
    missing = [c for c in cols if c not in summary.columns]
    if missing:
        raise InputError("summary", f"missing columns {missing}")
    summ = summary[cols]
    dup = summ.duplicated(SUMMARY_KEYS)
    if dup.any():
        i = int(np.flatnonzero(dup.to_numpy())[0])
        raise InputError(
            "summary", "duplicate (language, features, negatives, fraction, fold, concept)", where=f"row {i}"
        )
    out = trials.merge(summ, on=SUMMARY_KEYS, how="left", indicator=True)
    lost = out["_merge"] != "both"
    if lost.any():
        row = out[lost].iloc[0]
        raise InputError(
            "summary",
            f"no training summary for language={row['language']}, features={row['features']}, "
            f"negatives={row['negatives']}, fraction={row['fraction']}, fold={row['fold']}, concept={row['concept']!r}",
        )
    return out.drop(columns="_merge")
