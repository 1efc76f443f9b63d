"""The four tables of one experiment, from its slice of the scores.

One training fraction: the paper's Table 1 layout (a row per method: min / mean /
max concept F1 and micro-F1).  Several fractions: a row per (setting, method) and
a column per fraction (mean concept F1), as in the multilingual table.
Settings that do not vary within the experiment (e.g. a single language) are left
out of the row labels.
"""

from __future__ import annotations

import pandas as pd

from udm.core.vocab import TrainingFraction, baselines_of, reference_latent
from udm.evaluation import statistics as stats
from udm.report import tables

SETTING_COLUMNS = ("language", "features", "negatives")


def experiment_slice(scores: pd.DataFrame, experiment: dict) -> pd.DataFrame:
    s = scores
    keep = (
        s["language"].isin(experiment["languages"])
        & s["features"].isin(experiment["features"])
        & s["negatives"].isin(experiment["negatives"])
        & s["method"].isin(experiment["methods"])
        & s["fraction"].round(6).isin([round(f, 6) for f in experiment["fractions"]])
    )
    embedded = s["latent_dim"].notna()  # udm and any method on the embedding
    keep &= ~embedded | s["latent_dim"].isin(list(experiment["latent_dims"]))
    return s[keep].reset_index(drop=True)


def _settings(experiment: dict) -> list[dict]:
    return [
        {"language": lang, "features": fs, "negatives": neg}
        for lang in experiment["languages"]
        for fs in experiment["features"]
        for neg in experiment["negatives"]
    ]


def _varying(experiment: dict) -> list[str]:
    return [c for c in SETTING_COLUMNS if len(experiment[c if c != "language" else "languages"]) > 1]


def _per_setting(builder, scores: pd.DataFrame, experiment: dict, fraction: float, **kwargs) -> pd.DataFrame:
    varying = _varying(experiment)
    frames = []
    for setting in _settings(experiment):
        df = builder(scores, **setting, fraction=fraction, **kwargs)
        for col in reversed(varying):
            df.insert(0, col, setting[col])
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def like_with_like(scores: pd.DataFrame, experiment: dict) -> tuple[pd.DataFrame, dict[str, int]]:
    """The rows of the concepts that have a classifier and test data at every
    training fraction of the experiment, for every setting and method of their
    language (so a learning curve compares the same concepts at each fraction),
    and the number of such concepts per language."""
    combo = ["features", "negatives", "method", "latent_dim"]
    kept, counts = [], {}
    for language, rows in scores.groupby("language", sort=True):
        need = rows[combo].drop_duplicates().shape[0] * len(experiment["fractions"])
        have = rows.drop_duplicates(["concept", "fraction", *combo]).groupby("concept").size()
        concepts = set(have[have == need].index)
        counts[str(language)] = len(concepts)
        kept.append(rows[rows["concept"].isin(concepts)])
    if not kept:
        return scores.iloc[:0], counts
    return pd.concat(kept).sort_index(), counts


def summary_tables(scores: pd.DataFrame, experiment: dict, seed: int) -> dict[str, pd.DataFrame]:
    (fraction,) = experiment["fractions"]
    embedded = [m for m in experiment.get("embedding_methods", ()) if m != "udm"]
    latents = list(experiment["latent_dims"]) if "udm" in experiment["methods"] or embedded else []
    baselines = [m for m in baselines_of(experiment["methods"]) if m not in embedded]
    common = dict(latent_dims=latents, baselines=baselines, embedded=embedded)
    headline_categories = bool(scores["category"].notna().any())
    headline = _per_setting(
        tables.table1, scores, experiment, fraction, with_category_only=headline_categories, **common
    )
    out = {
        "table": headline,
        "table_each_fraction": headline,
        "table_all_concepts": _per_setting(
            tables.table1, scores, experiment, fraction, with_category_only=False, **common
        ),
        "table_per_category": _per_setting(tables.per_category_table, scores, experiment, fraction, **common),
        "table_paired": _paired(scores, experiment, [fraction], seed),
    }
    return out


def beyond_paper(experiment: dict) -> list[str]:
    """The experiment's methods beyond the paper's three (built-in or plug-in)."""
    return [m for m in experiment["methods"] if m not in ("predefined", "lr", "udm")]


def _paired(scores: pd.DataFrame, experiment: dict, fractions: list[float], seed: int) -> pd.DataFrame:
    """UDM (the reference latent size) against every other method; then every
    method beyond the paper's three against category-free LR, when both ran."""
    latent = reference_latent(experiment["latent_dims"])
    embedded = set(experiment.get("embedding_methods", ()))
    others = [m for m in experiment["methods"] if m != "udm"]
    baselines = [(m, latent if m in embedded else None) for m in others]
    if "udm" in experiment["methods"]:  # the latent sweep: the reference size against each other size
        baselines += [("udm", d) for d in experiment["latent_dims"] if d != latent]
    beyond = beyond_paper(experiment) if "lr" in others else []
    against_lr = [(m, latent if m in embedded else None) for m in beyond]
    frames = []
    for fraction in fractions:
        parts = [(("udm", latent), baselines)]
        parts += [(reference, [("lr", None)]) for reference in against_lr]
        for reference, versus in parts:
            df = _per_setting(
                stats.paired_comparison,
                scores,
                experiment,
                fraction,
                reference=reference,
                baselines=versus,
                seed=seed,
            )
            if len(fractions) > 1:
                df.insert(0, "fraction", fraction)
            frames.append(df)
    return pd.concat(frames, ignore_index=True)


def fraction_tables(scores: pd.DataFrame, experiment: dict, seed: int) -> dict[str, pd.DataFrame]:
    rows = _varying(experiment) + ["method", "latent_dim"]
    same, _ = like_with_like(scores, experiment)
    headline_categories = bool(scores["category"].notna().any())
    return {
        "table": tables.fraction_table(same, rows=rows, with_category_only=headline_categories),
        "table_each_fraction": tables.fraction_table(scores, rows=rows, with_category_only=headline_categories),
        "table_all_concepts": tables.fraction_table(same, rows=rows, with_category_only=False),
        "table_per_category": tables.fraction_table(same, rows=["category"] + rows, with_category_only=True),
        "table_paired": _paired(same, experiment, list(experiment["fractions"]), seed),
    }


def experiment_tables(scores: pd.DataFrame, experiment: dict, outputs: dict[str, str], seed: int) -> None:
    sliced = experiment_slice(scores, experiment)
    several = len(experiment["fractions"]) > 1
    built = fraction_tables(sliced, experiment, seed) if several else summary_tables(sliced, experiment, seed)
    name = experiment["name"]
    has_categories = bool(sliced["category"].notna().any())
    headline = "concepts with a category" if has_categories else "all concepts (no concept has a category)"
    titles = {
        "table": f"{name}: {headline}",
        "table_each_fraction": f"{name}: {headline}, each fraction's own concepts",
        "table_all_concepts": f"{name}: all concepts",
        "table_per_category": f"{name}: mean F1 per category",
        "table_paired": f"{name}: UDM against each baseline (paired over concepts)"
        if not beyond_paper(experiment)
        else f"{name}: UDM against each baseline, and each method beyond the paper's against LR (paired over concepts)",
    }
    notes = [describe(experiment)]
    if not has_categories:
        notes.append(
            "no concept of this slice has a category, so the headline table covers all concepts "
            "(the same as the _all_concepts table)"
        )
    if several:
        _, counts = like_with_like(sliced, experiment)
        same = ", ".join(f"{lang} {n}" for lang, n in counts.items())
        notes.append(
            f"like with like: every table but _each_fraction covers the concepts that have a classifier "
            f"and test data at every fraction ({same} concepts); _each_fraction covers whatever concepts "
            "each fraction has"
        )
    else:
        notes.append("one training fraction: _each_fraction is the same as the main table")
    if "udm" in experiment["methods"]:
        notes.append(
            "UDM: each concept's F1 is the mean over the VAE seeds' classifiers, all scored on the same test "
            "images; seed_sd (seed_sd_max: its largest value over the fractions) is the standard deviation "
            "over seeds of the mean concept F1"
        )
    for key, df in built.items():
        tables.write_csv_md(
            df, outputs[f"{key}_csv"], outputs[f"{key}_md"], titles[key], notes=notes, html_path=outputs[f"{key}_html"]
        )


def describe(experiment: dict) -> str:
    fr = ", ".join(TrainingFraction.of(f).column for f in experiment["fractions"])
    return (
        f"dataset {experiment['dataset']}; languages {', '.join(experiment['languages'])}; "
        f"features {', '.join(experiment['features'])}; negatives {', '.join(experiment['negatives'])}; "
        f"training fractions {fr}"
    )
