"""The paper's tables, computed from the "scores" artifact.

A concept's F1 is the mean of its per-fold F1 over the folds where it was evaluated;
min / mean / max are over concepts; micro-F1 pools TP / FP / FN over concepts, folds
and trials.  Every function takes its slice (language, features, ...) explicitly and
returns a DataFrame; `write_csv_md` writes it as CSV, as a Markdown pipe table and,
for the HTML report, as an HTML page.
"""

from __future__ import annotations

import html
import math
import os
from collections.abc import Iterable, Sequence

import numpy as np
import pandas as pd

from udm.core.artifacts import write_text_atomic
from udm.core.vocab import BASELINES, CATEGORIES, METHODS, TrainingFraction
from udm.evaluation.protocol import micro_f1
from udm.evaluation.scores import concept_scores, method_label, select

METHOD_ORDER = {m: i for i, m in enumerate(METHODS)}


# ---------------------------------------------------------------- helpers


def _method_key(method: str, latent_dim) -> tuple:
    return (METHOD_ORDER.get(method, 9), method, -1 if pd.isna(latent_dim) else int(latent_dim))


def seed_spread(sub: pd.DataFrame) -> float:
    """Standard deviation over VAE seeds of the mean concept F1 (each seed's UDM
    classifiers on their own); NaN for the baselines or a single seed."""
    if "vae_seed" not in sub.columns or sub["vae_seed"].dropna().nunique() < 2:
        return np.nan
    per_seed = [concept_scores(g)["f1"].mean() for _, g in sub.groupby("vae_seed", sort=True)]
    return float(np.std(per_seed, ddof=1))


def _summary_row(sub: pd.DataFrame) -> dict:
    """n_concepts, min / mean / max concept F1 and micro-F1 of one method's rows
    (UDM: each concept's F1 averaged over the VAE seeds too), and the seed spread."""
    per = concept_scores(sub)
    if per.empty:
        return {
            "n_concepts": 0,
            "min_f1": np.nan,
            "mean_f1": np.nan,
            "max_f1": np.nan,
            "micro_f1": np.nan,
            "seed_sd": np.nan,
        }
    return {
        "n_concepts": int(len(per)),
        "min_f1": float(per["f1"].min()),
        "mean_f1": float(per["f1"].mean()),
        "max_f1": float(per["f1"].max()),
        "micro_f1": micro_f1(sub["tp"], sub["fp"], sub["fn"]),
        "seed_sd": seed_spread(sub),
    }


def _methods(
    latent_dims: Iterable[int], baselines: Sequence[str], embedded: Sequence[str] = ()
) -> list[tuple[str, object]]:
    """The table's rows: the baselines, the methods on the embedding (plug-ins)
    per latent size, then UDM per latent size."""
    dims = [int(d) for d in latent_dims]
    return [(m, pd.NA) for m in baselines] + [(m, d) for m in embedded for d in dims] + [("udm", d) for d in dims]


# ---------------------------------------------------------------- tables


def table1(
    scores: pd.DataFrame,
    *,
    language: str,
    features: str,
    negatives: str,
    fraction: float,
    latent_dims: Sequence[int],
    with_category_only: bool,
    baselines: Sequence[str] = BASELINES,
    embedded: Sequence[str] = (),
) -> pd.DataFrame:
    """Table 1: one row per method (predefined, lr, udm-<L>) with n_concepts,
    min / mean / max concept F1, micro-F1 and a notes column.

    With `with_category_only` every method is summarised over the concepts that have
    a category (the paper's "meaningful" concepts); otherwise over all concepts,
    where the predefined baseline can only cover the categorised ones (noted).
    """
    sub = select(scores, language=language, features=features, negatives=negatives, fraction=fraction)
    n_all = sub["concept"].nunique()
    n_cat = sub.loc[sub["category"].notna(), "concept"].nunique()
    rows = []
    for method, dim in _methods(latent_dims, baselines, embedded):
        part = select(sub, method=method, latent_dim=None if pd.isna(dim) else dim)
        note = ""
        if with_category_only:
            part = part[part["category"].notna()]
            note = "concepts with a category only"
            if n_cat == 0:
                note = "not available: no concept has a category"
        elif method == "predefined":
            note = (
                f"covers only the {n_cat} of {n_all} concepts that have a category"
                if n_cat
                else "not available: no concept has a category"
            )
        if part.empty and not note.startswith("not available"):
            note = "not run for this slice"
        rows.append({"method": method_label(method, dim), "latent_dim": dim, **_summary_row(part), "notes": note})
    out = pd.DataFrame(rows)
    out["latent_dim"] = out["latent_dim"].astype("Int16")
    return out


def per_category_table(
    scores: pd.DataFrame,
    *,
    language: str,
    features: str,
    negatives: str,
    fraction: float,
    latent_dims: Sequence[int],
    baselines: Sequence[str] = BASELINES,
    embedded: Sequence[str] = (),
) -> pd.DataFrame:
    """Mean concept F1 per method (rows) and category (columns ``<category>_f1``),
    with the number of concepts of each category (``<category>_n``).  Concepts
    without a category are left out."""
    sub = select(scores, language=language, features=features, negatives=negatives, fraction=fraction)
    sub = sub[sub["category"].notna()]
    present = set(sub["category"].astype(str))
    categories = [c for c in CATEGORIES if c in present] + sorted(present - set(CATEGORIES))
    if not categories:
        categories = list(CATEGORIES)
    rows = []
    for method, dim in _methods(latent_dims, baselines, embedded):
        per = concept_scores(select(sub, method=method, latent_dim=None if pd.isna(dim) else dim))
        row = {"method": method_label(method, dim), "latent_dim": dim}
        for cat in categories:
            f1 = per.loc[per["category"] == cat, "f1"] if len(per) else pd.Series(dtype=float)
            row[f"{cat}_f1"] = float(f1.mean()) if len(f1) else np.nan
            row[f"{cat}_n"] = int(len(f1))
        rows.append(row)
    out = pd.DataFrame(rows)
    out["latent_dim"] = out["latent_dim"].astype("Int16")
    return out


def fraction_table(
    scores: pd.DataFrame,
    *,
    rows: Sequence[str],
    fractions: Sequence[float] | None = None,
    with_category_only: bool = False,
    **filters,
) -> pd.DataFrame:
    """Mean concept F1 with `rows` (columns of scores, e.g. ["language", "method",
    "latent_dim"]) as rows and training fractions as columns ("10%", ...), plus the
    smallest and largest number of concepts behind a cell (n_concepts_min/max).

    `filters` select the slice (see `select`), e.g. ``latent_dim=[50, None]`` keeps
    UDM-50 and the baselines.  If "method" is a row key it is shown as its label
    ("udm-50").  `with_category_only` keeps the concepts that have a category.
    """
    sub = select(scores, **filters)
    if with_category_only:
        sub = sub[sub["category"].notna()]
    if fractions is not None:
        sub = select(sub, fraction=list(fractions))
    group = [c for c in rows if c not in ("method", "latent_dim", "concept")]
    per = concept_scores(sub, by=group + ["fraction"])
    keys = list(rows)
    if per.empty:
        return pd.DataFrame(columns=list(rows) + ["n_concepts_min", "n_concepts_max", "seed_sd_max"])
    cells = (
        per.groupby(keys + ["fraction"], dropna=False, sort=True)
        .agg(f1=("f1", "mean"), n=("concept", "nunique"))
        .reset_index()
    )
    levels = sorted(cells["fraction"].unique())
    spread = _fraction_seed_spread(sub, group, keys)
    out_rows = []
    for key, g in cells.groupby(keys, dropna=False, sort=True):
        row = dict(zip(keys, key))
        by_fraction = dict(zip(g["fraction"], g["f1"]))
        for f in levels:
            row[TrainingFraction.of(f).column] = by_fraction.get(f, np.nan)
        row["n_concepts_min"], row["n_concepts_max"] = int(g["n"].min()), int(g["n"].max())
        row["seed_sd_max"] = spread.get(tuple(key), np.nan)
        out_rows.append(row)
    out = pd.DataFrame(out_rows)
    if "method" in rows:
        dims = out["latent_dim"] if "latent_dim" in rows else pd.Series(pd.NA, index=out.index)
        out["_m"] = [_method_key(m, d) for m, d in zip(out["method"], dims)]
        other = [c for c in rows if c not in ("method", "latent_dim")]
        out = out.sort_values(other + ["_m"], kind="mergesort").drop(columns="_m")
        out["method"] = [method_label(m, d) for m, d in zip(out["method"], dims.loc[out.index])]
    out = out[
        [c for c in rows]
        + [TrainingFraction.of(f).column for f in levels]
        + ["n_concepts_min", "n_concepts_max", "seed_sd_max"]
    ]
    if "latent_dim" in out.columns:
        out["latent_dim"] = out["latent_dim"].astype("Int16")
    return out.reset_index(drop=True)


def _fraction_seed_spread(sub: pd.DataFrame, group: list[str], keys: list[str]) -> dict[tuple, float]:
    """Per row key of a fraction table, the largest (over fractions) standard
    deviation across VAE seeds of the mean concept F1; UDM rows only."""
    if "vae_seed" not in sub.columns:
        return {}
    udm = sub[sub["vae_seed"].notna()]
    if udm["vae_seed"].nunique() < 2:
        return {}
    per = concept_scores(udm, by=group + ["fraction", "vae_seed"])
    means = per.groupby(keys + ["fraction", "vae_seed"], dropna=False, sort=True)["f1"].mean().reset_index()
    sds = means.groupby(keys + ["fraction"], dropna=False, sort=True)["f1"].std(ddof=1).reset_index()
    return {tuple(k): float(g["f1"].max()) for k, g in sds.groupby(keys, dropna=False, sort=True)}


# ---------------------------------------------------------------- writing


def _fmt(value) -> str:
    """Markdown cell: 4 decimals for floats, 'n/a' for missing values."""
    if value is None or value is pd.NA or (isinstance(value, (float, np.floating)) and math.isnan(value)):
        return "n/a"
    if isinstance(value, (float, np.floating)):
        return f"{float(value):.4f}"
    return str(value)


def write_csv_md(
    df: pd.DataFrame,
    csv_path: str | os.PathLike,
    md_path: str | os.PathLike,
    title: str,
    notes: str | Sequence[str] = (),
    html_path: str | os.PathLike | None = None,
) -> None:
    """Write `df` as CSV (floats rounded to 4 decimals, '\\n' line ends, empty cell
    for missing) and as a Markdown document: '# title', a pipe table ('n/a' for
    missing) and the notes as a list; with `html_path` also as the same document
    in HTML (what the HTML report shows: a browser cannot show a CSV inline).
    All written atomically."""
    rounded = df.copy()
    for column in rounded.columns:
        if pd.api.types.is_float_dtype(rounded[column]):
            rounded[column] = rounded[column].round(4)
    csv_text = rounded.to_csv(index=False, lineterminator="\n", float_format="%.4f", na_rep="")
    _write_text(csv_path, csv_text)

    header = [str(c) for c in df.columns]
    lines = [
        f"# {title}",
        "",
        "| " + " | ".join(header) + " |",
        "| " + " | ".join("---:" if pd.api.types.is_numeric_dtype(df[c]) else "---" for c in df.columns) + " |",
    ]
    for record in df.itertuples(index=False):
        cells = [_fmt(v).replace("|", "\\|") for v in record]
        lines.append("| " + " | ".join(cells) + " |")
    notes = [notes] if isinstance(notes, str) else list(notes)
    if notes:
        lines += [""] + [f"- {n}" for n in notes]
    _write_text(md_path, "\n".join(lines) + "\n")
    if html_path is not None:
        _write_text(html_path, table_html(df, title, notes))


HTML_STYLE = (
    "body{font-family:sans-serif;font-size:14px;margin:1em;color:#111}"
    "table{border-collapse:collapse;margin:0.5em 0}"
    "th,td{border:1px solid #bbb;padding:3px 8px}th{background:#eee}"
    "td.num{text-align:right;font-variant-numeric:tabular-nums}li{margin:0.2em 0}"
)


def table_html(df: pd.DataFrame, title: str, notes: Sequence[str] = ()) -> str:
    """The Markdown document's content as a standalone HTML page: the title, the
    table (4 decimals, 'n/a' for missing, numbers right-aligned) and the notes."""
    esc = html.escape
    numeric = [pd.api.types.is_numeric_dtype(df[c]) for c in df.columns]
    head = "".join(f"<th>{esc(str(c))}</th>" for c in df.columns)
    rows = []
    for record in df.itertuples(index=False):
        cells = "".join(
            f'<td class="num">{esc(_fmt(v))}</td>' if num else f"<td>{esc(_fmt(v))}</td>"
            for v, num in zip(record, numeric)
        )
        rows.append(f"<tr>{cells}</tr>")
    listed = "".join(f"<li>{esc(str(n))}</li>" for n in notes)
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{esc(title)}</title><style>{HTML_STYLE}</style></head>\n<body>\n"
        f"<h1>{esc(title)}</h1>\n<table><thead><tr>{head}</tr></thead><tbody>\n"
        + "\n".join(rows)
        + "\n</tbody></table>\n"
        + (f"<ul>{listed}</ul>\n" if notes else "")
        + "</body></html>\n"
    )


def _write_text(path: str | os.PathLike, text: str) -> None:
    write_text_atomic(text, path)
