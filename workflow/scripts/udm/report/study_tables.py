"""The table of a one-factor-at-a-time study: per (factor, value), feature set
and training fraction, UDM against category-free LR on the same test images.

Each row pairs the two methods over the concepts both evaluated (all concepts,
with or without a category): their mean concept F1, the mean UDM - LR
difference with its 95% bootstrap interval and the Wilcoxon signed-rank p-value,
and the spread of UDM's mean F1 over the VAE seeds. A row's UDM scores come
from its variant run, its LR scores from the same run when the factor changes
LR too (C, class weighting, the label rule) and from the dataset's own run
otherwise (LR does not read VAE or embedding settings).
"""

from __future__ import annotations

import pandas as pd

from udm.evaluation.statistics import paired_comparison
from udm.report.tables import seed_spread, select

COLUMNS = [
    "factor",
    "value",
    "default",
    "features",
    "fraction",
    "n_concepts",
    "udm_f1",
    "lr_f1",
    "difference",
    "ci_low",
    "ci_high",
    "p_value",
    "udm_seed_sd",
]


def study_table(scores: dict[str, pd.DataFrame], rows: list[dict], study: dict, seed: int) -> pd.DataFrame:
    """`scores`: run -> its scores artifact; `rows`: the study's rows (factor,
    value, default, udm_run, lr_run, latent_dim) in config order."""
    out = []
    for row in rows:
        for features in study["features"]:
            for fraction in study["fractions"]:
                where = dict(language=study["language"], features=features, negatives=study["negatives"])
                udm = select(scores[row["udm_run"]], **where, fraction=fraction, method="udm")
                udm = select(udm, latent_dim=row["latent_dim"])
                lr = select(scores[row["lr_run"]], **where, fraction=fraction, method="lr")
                # the same bootstrap draws for every row of a (features, fraction):
                # rows then differ by their scores, not by resampling luck
                paired = paired_comparison(
                    pd.concat([udm, lr], ignore_index=True),
                    reference=("udm", row["latent_dim"]),
                    baselines=[("lr", None)],
                    seed=seed,
                    **where,
                    fraction=fraction,
                ).iloc[0]
                out.append(
                    {
                        "factor": row["factor"],
                        "value": row["value_label"],
                        "default": bool(row["default"]),
                        "features": features,
                        "fraction": float(fraction),
                        "n_concepts": int(paired["n_concepts"]),
                        "udm_f1": paired["mean_reference"],
                        "lr_f1": paired["mean_baseline"],
                        "difference": paired["mean_difference"],
                        "ci_low": paired["ci_low"],
                        "ci_high": paired["ci_high"],
                        "p_value": paired["p_value"],
                        "udm_seed_sd": seed_spread(udm),
                    }
                )
    return pd.DataFrame(out, columns=COLUMNS)


def verdict(row: pd.Series) -> str:
    """'ahead', 'behind' or 'level': whether the interval excludes zero."""
    if row["ci_low"] > 0:
        return "ahead"
    if row["ci_high"] < 0:
        return "behind"
    return "level"
