"""Paired comparison of two methods over the concepts both evaluated.

Because every method is scored on the very same sampled test images, the
difference of two methods' concept F1 is a paired quantity; we report its mean, a
seeded percentile-bootstrap 95% CI over concepts and the Wilcoxon signed-rank test.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
import pandas as pd

from udm.core.seeds import rng
from udm.evaluation.scores import concept_scores, method_label, select

Method = tuple[str, "int | None"]


def concept_f1(scores: pd.DataFrame, method: str, latent_dim: int | None) -> pd.Series:
    """Concept F1 (mean over folds) of one method, indexed by concept."""
    part = select(scores, method=method, latent_dim=latent_dim)
    if part.empty:
        return concept_scores(part).set_index("concept")["f1"].astype(float)
    # concept_scores' F1 alone (the same group means): its other aggregations were
    # most of the time of the paired tables, which call this ~100 times
    return part.groupby("concept", sort=True)["f1"].mean().astype(float)


def bootstrap_ci(
    differences: np.ndarray, n_boot: int, generator: np.random.Generator, level: float = 0.95
) -> tuple[float, float]:
    """Percentile bootstrap CI of the mean, resampling concepts with replacement."""
    if len(differences) == 0:
        return (np.nan, np.nan)
    draws = generator.integers(0, len(differences), size=(n_boot, len(differences)))
    means = differences[draws].mean(axis=1)
    alpha = (1 - level) / 2
    return (float(np.quantile(means, alpha)), float(np.quantile(means, 1 - alpha)))


def signed_rank_p(differences: np.ndarray) -> tuple[float, float]:
    """Wilcoxon signed-rank (statistic, p) with zero differences dropped (scipy's
    default "wilcox").  All differences zero -> (0.0, 1.0): no evidence of any
    difference.  No concept -> (NaN, NaN)."""
    if len(differences) == 0:
        return (np.nan, np.nan)
    if np.all(differences == 0):
        return (0.0, 1.0)
    # imported here: scipy.stats takes ~1 s to import, and the figure jobs import
    # this module (through the experiment tables) without ever testing anything
    from scipy.stats import wilcoxon

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy warns about ties / small n
        result = wilcoxon(differences)
    return (float(result.statistic), float(result.pvalue))


# two concept F1s closer than this are a tie (a mean over trials of exact F1 values)
TIE_TOLERANCE = 1e-9


def win_tie_loss(differences: np.ndarray) -> tuple[int, int, int]:
    """Concepts where the reference is ahead, level and behind. Beside the mean
    difference and the Wilcoxon p-value this answers a third question: how often
    one method wins, whatever the margin (many small losses and a few large wins
    give a mean near zero and a small p-value)."""
    d = np.asarray(differences, dtype=float)
    return int((d > TIE_TOLERANCE).sum()), int((np.abs(d) <= TIE_TOLERANCE).sum()), int((d < -TIE_TOLERANCE).sum())


def paired_comparison(
    scores: pd.DataFrame,
    *,
    reference: Method = ("udm", 50),
    baselines: Sequence[Method] = (("lr", None), ("predefined", None)),
    n_boot: int = 2000,
    seed: int,
    **filters,
) -> pd.DataFrame:
    """One row per baseline: n_concepts evaluated by both, mean concept F1 of each,
    mean difference (reference - baseline), 95% bootstrap CI of it, Wilcoxon
    statistic and p-value.  `filters` select the slice (language, features,
    negatives, fraction, ...; see `tables.select`)."""
    sub = select(scores, **filters)
    ref_label = method_label(*reference)
    ref = concept_f1(sub, *reference)
    rows = []
    for method, dim in baselines:
        base = concept_f1(sub, method, dim)
        both = ref.index.intersection(base.index).sort_values()
        d = (ref.loc[both] - base.loc[both]).to_numpy(dtype=float)
        gen = rng(
            seed,
            "paired_comparison",
            ref_label,
            method_label(method, dim),
            *sorted(f"{k}={v}" for k, v in filters.items()),
        )
        lo, hi = bootstrap_ci(d, n_boot, gen)
        stat, p = signed_rank_p(d)
        wins, ties, losses = win_tie_loss(d)
        rows.append(
            {
                "reference": ref_label,
                "baseline": method_label(method, dim),
                "n_concepts": int(len(both)),
                "mean_reference": float(ref.loc[both].mean()) if len(both) else np.nan,
                "mean_baseline": float(base.loc[both].mean()) if len(both) else np.nan,
                "mean_difference": float(d.mean()) if len(d) else np.nan,
                "ci_low": lo,
                "ci_high": hi,
                "wilcoxon_statistic": stat,
                "p_value": p,
                "wins": wins,
                "ties": ties,
                "losses": losses,
            }
        )
    return pd.DataFrame(rows)
