"""The four tables of one experiment, from its slice of the scores.

One training fraction: the paper's Table 1 layout (a row per method: min / mean /
max concept F1 and micro-F1).  Several fractions: a row per (setting, method) and
a column per fraction (mean concept F1), as in the multilingual table.
Settings that do not vary within the experiment (e.g. a single language) are left
out of the row labels.
"""

from __future__ import annotations

import pandas as pd

from udm.core.vocab import BASELINES, reference_latent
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
    udm = s["method"] == "udm"
    keep &= ~udm | s["latent_dim"].isin(list(experiment["latent_dims"]))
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


def summary_tables(scores: pd.DataFrame, experiment: dict, seed: int) -> dict[str, pd.DataFrame]:
    (fraction,) = experiment["fractions"]
    latents = list(experiment["latent_dims"]) if "udm" in experiment["methods"] else []
    baselines = [m for m in BASELINES if m in experiment["methods"]]
    common = dict(latent_dims=latents, baselines=baselines)
    out = {
        "table": _per_setting(tables.table1, scores, experiment, fraction, with_category_only=True, **common),
        "table_all_concepts": _per_setting(
            tables.table1, scores, experiment, fraction, with_category_only=False, **common
        ),
        "table_per_category": _per_setting(tables.per_category_table, scores, experiment, fraction, **common),
        "table_paired": _paired(scores, experiment, [fraction], seed),
    }
    return out


def _paired(scores: pd.DataFrame, experiment: dict, fractions: list[float], seed: int) -> pd.DataFrame:
    latent = reference_latent(experiment["latent_dims"])
    baselines = [(m, None) for m in experiment["methods"] if m != "udm"]
    frames = []
    for fraction in fractions:
        df = _per_setting(
            stats.paired_comparison,
            scores,
            experiment,
            fraction,
            reference=("udm", latent),
            baselines=baselines,
            seed=seed,
        )
        if len(fractions) > 1:
            df.insert(0, "fraction", fraction)
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def fraction_tables(scores: pd.DataFrame, experiment: dict, seed: int) -> dict[str, pd.DataFrame]:
    rows = _varying(experiment) + ["method", "latent_dim"]
    return {
        "table": tables.fraction_table(scores, rows=rows, with_category_only=True),
        "table_all_concepts": tables.fraction_table(scores, rows=rows, with_category_only=False),
        "table_per_category": tables.fraction_table(scores, rows=["category"] + rows, with_category_only=True),
        "table_paired": _paired(scores, experiment, list(experiment["fractions"]), seed),
    }


def experiment_tables(scores: pd.DataFrame, experiment: dict, outputs: dict[str, str], seed: int) -> None:
    sliced = experiment_slice(scores, experiment)
    if len(experiment["fractions"]) == 1:
        built = summary_tables(sliced, experiment, seed)
    else:
        built = fraction_tables(sliced, experiment, seed)
    titles = {
        "table": f"{experiment['name']}: concepts with a category",
        "table_all_concepts": f"{experiment['name']}: all concepts",
        "table_per_category": f"{experiment['name']}: mean F1 per category",
        "table_paired": f"{experiment['name']}: UDM against each baseline (paired over concepts)",
    }
    for key, df in built.items():
        tables.write_csv_md(df, outputs[f"{key}_csv"], outputs[f"{key}_md"], titles[key], notes=describe(experiment))


def describe(experiment: dict) -> str:
    fr = ", ".join(f"{int(round(f * 100))}%" for f in experiment["fractions"])
    return (
        f"dataset {experiment['dataset']}; languages {', '.join(experiment['languages'])}; "
        f"features {', '.join(experiment['features'])}; negatives {', '.join(experiment['negatives'])}; "
        f"training fractions {fr}"
    )
