"""The table of a one-factor-at-a-time study: per (factor, value), feature set
and training fraction, the study's method (UDM unless its `method` says
otherwise) against category-free LR on the same test images.

Each row pairs the two methods over the concepts both evaluated (all concepts,
with or without a category): their mean concept F1, the mean method - LR
difference with its 95% bootstrap interval and the Wilcoxon signed-rank p-value,
and the spread of the method's mean F1 over the VAE seeds (embedding methods).
A row's method scores come from its variant run, its LR scores from the same
run when the factor changes LR too (C, class weighting, the label rule) and
from the dataset's own run otherwise (LR does not read VAE or embedding
settings, nor another method's parameters). The columns name the method:
`udm_f1`, `udm_seed_sd` (a study of svm: `svm_f1`, `svm_seed_sd`).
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
    "wins",
    "ties",
    "losses",
    "udm_seed_sd",
]


def method_columns(method: str) -> list[str]:
    """The table's columns, named after the study's method."""
    return [c.replace("udm_", f"{method}_", 1) if c.startswith("udm_") else c for c in COLUMNS]


def study_table(scores: dict[str, pd.DataFrame], rows: list[dict], study: dict, seed: int) -> pd.DataFrame:
    """`scores`: run -> its scores artifact; `rows`: the study's rows (factor,
    value, default, method, method_run, lr_run, latent_dim (None: a method
    without embedding), settings) in config order. A crossed study's table has
    one column per factor in place of factor and value."""
    crossed = study.get("design") == "crossed"
    method = study.get("method", "udm")
    keys = [f["key"] for f in study["factors"]] if crossed else []
    named = method_columns(method)
    columns = keys + named[2:] if crossed else named
    out = []
    for row in rows:
        lead = dict(row["settings"]) if crossed else {"factor": row["factor"], "value": row["value_label"]}
        for features in study["features"]:
            for fraction in study["fractions"]:
                where = dict(language=study["language"], features=features, negatives=study["negatives"])
                mine = select(scores[row["method_run"]], **where, fraction=fraction, method=method)
                mine = select(mine, latent_dim=row["latent_dim"])
                lr = select(scores[row["lr_run"]], **where, fraction=fraction, method="lr")
                # the same bootstrap draws for every row of a (features, fraction):
                # rows then differ by their scores, not by resampling luck
                paired = paired_comparison(
                    pd.concat([mine, lr], ignore_index=True),
                    reference=(method, row["latent_dim"]),
                    baselines=[("lr", None)],
                    seed=seed,
                    **where,
                    fraction=fraction,
                ).iloc[0]
                out.append(
                    {
                        **lead,
                        "default": bool(row["default"]),
                        "features": features,
                        "fraction": float(fraction),
                        "n_concepts": int(paired["n_concepts"]),
                        f"{method}_f1": paired["mean_reference"],
                        "lr_f1": paired["mean_baseline"],
                        "difference": paired["mean_difference"],
                        "ci_low": paired["ci_low"],
                        "ci_high": paired["ci_high"],
                        "p_value": paired["p_value"],
                        "wins": int(paired["wins"]),
                        "ties": int(paired["ties"]),
                        "losses": int(paired["losses"]),
                        f"{method}_seed_sd": seed_spread(mine),
                    }
                )
    return pd.DataFrame(out, columns=columns)


def verdict(row: pd.Series) -> str:
    """'ahead', 'behind' or 'level': whether the interval excludes zero."""
    if row["ci_low"] > 0:
        return "ahead"
    if row["ci_high"] < 0:
        return "behind"
    return "level"


PREDEFINED_COLUMNS = [
    "baseline",
    "features",
    "fraction",
    "n_concepts",
    "predefined_f1",
    "udm_f1",
    "difference",
    "ci_low",
    "ci_high",
    "p_value",
]


def _concept_f1(scores: pd.DataFrame) -> pd.Series:
    from udm.report.tables import concept_scores

    return concept_scores(scores).set_index("concept")["f1"].astype(float)


def predefined_table(scores: dict[str, pd.DataFrame], runs: dict[str, str], study: dict, seed: int) -> pd.DataFrame:
    """The predefined-category baseline two ways, against UDM, over the concepts
    that have a category: category-matched (the concept's category's feature
    group), the colour group cut to mean RGB, each single group for every
    concept, and the best and the mean of the three single-group classifiers'
    F1 per concept (the best is an oracle choice made on the test scores: an
    upper bound, not a usable classifier). `runs` maps "matched", "mean_rgb" and
    each group name to the run holding those predefined scores."""
    from udm.core.seeds import rng
    from udm.evaluation.statistics import bootstrap_ci, signed_rank_p

    features = study["predefined"]["features"]
    groups = [k for k in runs if k not in ("matched", "mean_rgb")]
    out = []
    for fraction in study["fractions"]:
        where = dict(language=study["language"], features=features, negatives=study["negatives"], fraction=fraction)
        base = scores[runs["matched"]]
        udm = _concept_f1(select(select(base, **where, method="udm"), latent_dim=study["latent_dim"]))
        per = {key: _concept_f1(select(scores[run], **where, method="predefined")) for key, run in runs.items()}
        shared = sorted(set.intersection(*(set(s.index) for s in per.values())) & set(udm.index))
        single = pd.DataFrame({g: per[g].loc[shared] for g in groups})
        variants = {
            "category-matched": per["matched"].loc[shared],
            "category-matched, colour = mean RGB": per["mean_rgb"].loc[shared],
            **{f"{g} group for every concept": single[g] for g in groups},
            "best of the three groups (oracle)": single.max(axis=1),
            "mean of the three groups": single.mean(axis=1),
        }
        for name, f1 in variants.items():
            d = (udm.loc[shared] - f1).to_numpy(float)
            lo, hi = bootstrap_ci(d, 2000, rng(seed, "predefined_table", features, f"{fraction:g}"))
            out.append(
                {
                    "baseline": name,
                    "features": features,
                    "fraction": float(fraction),
                    "n_concepts": len(shared),
                    "predefined_f1": float(f1.mean()) if len(f1) else float("nan"),
                    "udm_f1": float(udm.loc[shared].mean()) if shared else float("nan"),
                    "difference": float(d.mean()) if len(d) else float("nan"),
                    "ci_low": lo,
                    "ci_high": hi,
                    "p_value": signed_rank_p(d)[1],
                }
            )
    return pd.DataFrame(out, columns=PREDEFINED_COLUMNS)
