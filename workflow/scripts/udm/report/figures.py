"""The paper's figures, drawn with matplotlib's Agg backend.

Every function takes DataFrames (the "scores", "predictions", "vae_loss" artifacts)
and writes one PNG and one PDF, atomically and reproducibly (no timestamps or
software strings in the files, fixed hash salt, seeded jitter).  Each figure names
how many concepts it covers.
"""

from __future__ import annotations

import functools
import os
import re
from collections.abc import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.patches import Patch, Rectangle  # noqa: E402
from scipy.stats import gaussian_kde  # noqa: E402

from udm.core.artifacts import atomic_write  # noqa: E402
from udm.core.errors import InputError  # noqa: E402
from udm.core.seeds import rng  # noqa: E402
from udm.core.vocab import BASELINES, CATEGORIES, fraction_column  # noqa: E402
from udm.report.tables import concept_scores, select  # noqa: E402

STYLE = {
    "svg.hashsalt": "udm",
    "figure.dpi": 100,
    "font.size": 9,
    "axes.titlesize": 10,
    "pdf.compression": 6,
    "path.simplify": True,
}
DPI = 150
COLOURS = {"predefined": "#7f7f7f", "lr": "#d62728", "udm": "#1f77b4"}
UDM_SHADES = ("#9ecae1", "#1f77b4", "#08306b", "#6a51a3")


def styled(func):
    """Run a plotting function under the module's fixed rcParams."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with plt.rc_context(STYLE):
            return func(*args, **kwargs)

    return wrapper


def method_name(method: str, latent_dim=None) -> str:
    if method == "udm":
        return f"UDM-{int(latent_dim)}" if latent_dim is not None and not pd.isna(latent_dim) else "UDM"
    return {"lr": "category-free LR", "predefined": "predefined category"}.get(method, method)


def save(fig: plt.Figure, png_path: str | os.PathLike, pdf_path: str | os.PathLike) -> None:
    """Write PNG and PDF atomically, without creation dates or version strings."""
    for path, fmt, meta in (
        (png_path, "png", {"Software": None}),
        (pdf_path, "pdf", {"CreationDate": None, "Producer": None, "Creator": None}),
    ):
        with atomic_write(path) as tmp:
            fig.savefig(tmp, format=fmt, dpi=DPI, metadata=meta)
    plt.close(fig)


def _need(df: pd.DataFrame, columns: Sequence[str], name: str) -> None:
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise InputError(name, f"missing columns {missing}")


def _density(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Gaussian KDE at each point, or ones where a KDE cannot be fitted."""
    if len(x) < 3:
        return np.ones(len(x))
    try:
        return gaussian_kde(np.vstack([x, y]))(np.vstack([x, y]))
    except (np.linalg.LinAlgError, ValueError):
        return np.ones(len(x))


def _use_log(values: np.ndarray) -> bool:
    return len(values) > 0 and values.min() > 0 and values.max() / values.min() > 20


# ---------------------------------------------------------------- F1 vs data


@styled
def plot_f1_vs_labelled_examples(
    scores: pd.DataFrame,
    png_path: str | os.PathLike,
    pdf_path: str | os.PathLike,
    *,
    language: str,
    features: str,
    negatives: str,
    fraction: float = 1.0,
    latent_dim: int = 50,
    baseline: str = "lr",
    examples: str = "positive",
    f1_threshold: float = 0.7,
) -> None:
    """Concept F1 against the number of labelled training examples (mean over folds;
    `examples` = "positive" counts n_train_pos, "all" adds n_train_neg), one panel
    per method, points coloured by density.  The shaded quadrant is "few examples
    (below the median), F1 >= f1_threshold"; its concept count is in the legend."""
    _need(scores, ["n_train_pos", "n_train_neg"], "scores")
    sub = select(scores, language=language, features=features, negatives=negatives, fraction=fraction)
    panels = [(baseline, None), ("udm", latent_dim)]
    per = {m: concept_scores(select(sub, method=m, latent_dim=d)) for m, d in panels}
    xs = {
        m: (p["n_train_pos"] + (p["n_train_neg"] if examples == "all" else 0)).to_numpy(float) for m, p in per.items()
    }
    pooled = np.concatenate(list(xs.values())) if xs else np.array([])
    median = float(np.median(pooled)) if len(pooled) else 0.0
    log = _use_log(pooled)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), sharey=True, sharex=True)
    for ax, (method, dim) in zip(axes, panels):
        x, y = xs[method], per[method]["f1"].to_numpy(float)
        dens = _density(np.log10(x) if log else x, y)
        order = np.argsort(dens, kind="stable")  # densest points drawn last
        ax.scatter(
            x[order],
            y[order],
            c=dens[order],
            cmap="viridis",
            s=18,
            edgecolors="none",
            label=f"concepts (n = {len(x)}), colour = density",
        )
        if log:
            ax.set_xscale("log")
        lo = (pooled.min() / 1.5 if log else min(0.0, pooled.min() - 1)) if len(pooled) else 0
        ax.add_patch(
            Rectangle((lo, f1_threshold), median - lo, 1.05 - f1_threshold, color="orange", alpha=0.2, zorder=0)
        )
        k = int(((x < median) & (y >= f1_threshold)).sum())
        handles, labels = ax.get_legend_handles_labels()
        handles.append(Patch(color="orange", alpha=0.3))
        labels.append(f"< median examples, F1 >= {f1_threshold}: {k} concepts")
        ax.legend(handles, labels, loc="lower right", fontsize=7)
        ax.set_ylim(-0.05, 1.05)
        ax.set_title(f"{method_name(method, dim)} (n = {len(x)} concepts)")
        what = "positive" if examples == "positive" else "labelled (pos. + neg.)"
        ax.set_xlabel(f"{what} training examples per concept (mean over folds)")
    axes[0].set_ylabel("F1 (mean over folds and trials)")
    fig.suptitle(
        f"F1 vs labelled examples - {language}, {features} features, {negatives} negatives, "
        f"{fraction_column(fraction)} data"
    )
    fig.tight_layout()
    save(fig, png_path, pdf_path)


@styled
def plot_low_resource_curves(
    scores: pd.DataFrame,
    png_path: str | os.PathLike,
    pdf_path: str | os.PathLike,
    *,
    languages: Sequence[str],
    latent_dim: int = 50,
    baseline: str = "lr",
) -> None:
    """Mean concept F1 against the training fraction, one panel per language: a
    solid line per UDM variant (features x negatives) and a dashed line per
    baseline setting."""
    fig, axes = plt.subplots(1, len(languages), figsize=(6.5 * len(languages) + 2.5, 4.2), squeeze=False)
    palette = plt.get_cmap("tab10")
    for ax, language in zip(axes[0], languages):
        sub = select(scores, language=language)
        udm = select(sub, method="udm", latent_dim=latent_dim)
        base = select(sub, method=baseline, latent_dim=None)
        per = pd.concat(
            [
                concept_scores(udm, by=["features", "negatives", "fraction"]),
                concept_scores(base, by=["features", "negatives", "fraction"]),
            ],
            ignore_index=True,
        )
        variants = per[["features", "negatives"]].drop_duplicates().sort_values(["features", "negatives"])
        n_concepts = []
        for i, (feats, negs) in enumerate(variants.itertuples(index=False)):
            for method, dim, style in (("udm", latent_dim, "-"), (baseline, None, "--")):
                part = select(per, features=feats, negatives=negs, method=method)
                if part.empty:
                    continue
                curve = part.groupby("fraction").agg(f1=("f1", "mean"), n=("concept", "nunique"))
                n_concepts += list(curve["n"])
                ax.plot(
                    curve.index * 100,
                    curve["f1"],
                    style,
                    marker="o",
                    ms=4,
                    color=palette(i % 10),
                    label=f"{method_name(method, dim)}, {feats} features, {negs} negatives",
                )
        ax.set_xlabel("training data (% of the training folds)")
        ax.set_ylabel("mean F1 over concepts")
        ax.set_ylim(0, 1)
        ax.set_title(f"{language} (n = {_n_range(n_concepts)} concepts at each fraction)")
    handles, labels = axes[0][-1].get_legend_handles_labels()
    axes[0][-1].legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.suptitle("Low-resource learning curves: mean F1 vs training fraction")
    fig.tight_layout()
    save(fig, png_path, pdf_path)


def _n_range(values: Sequence[int]) -> str:
    if not len(values):
        return "0"
    lo, hi = int(min(values)), int(max(values))
    return str(lo) if lo == hi else f"{lo}-{hi}"


@styled
def plot_f1_vs_annotation_frequency(
    scores: pd.DataFrame,
    png_path: str | os.PathLike,
    pdf_path: str | os.PathLike,
    *,
    language: str,
    negatives: str,
    fractions: Sequence[float] = (0.1, 0.2),
    features: str = "cnn",
    latent_dim: int = 50,
    baseline: str = "lr",
) -> None:
    """Concept F1 against how often the word was used in the training descriptions
    (n_train_mentions, mean over folds), baseline vs UDM, one panel per fraction."""
    _need(scores, ["n_train_mentions"], "scores")
    sub = select(scores, language=language, features=features, negatives=negatives)
    fig, axes = plt.subplots(1, len(fractions), figsize=(4.5 * len(fractions), 3.8), sharey=True, squeeze=False)
    for ax, fraction in zip(axes[0], fractions):
        part = select(sub, fraction=fraction)
        n = part["concept"].nunique()
        all_x = []
        for method, dim, marker in ((baseline, None, "s"), ("udm", latent_dim, "o")):
            per = concept_scores(select(part, method=method, latent_dim=dim))
            x = per["n_train_mentions"].to_numpy(float)
            all_x.append(x)
            ax.scatter(
                x,
                per["f1"],
                marker=marker,
                s=16,
                alpha=0.6,
                color=COLOURS.get(method, "k"),
                edgecolors="none",
                label=f"{method_name(method, dim)} (n = {len(per)} concepts)",
            )
        if _use_log(np.concatenate(all_x)):
            ax.set_xscale("log")
        ax.set_title(f"{fraction_column(fraction)} training data (n = {n} concepts)")
        ax.set_xlabel("annotation frequency: training descriptions using the word")
        ax.set_ylim(-0.05, 1.05)
        ax.legend(fontsize=7, loc="lower right")
    axes[0][0].set_ylabel("F1 (mean over folds and trials)")
    fig.suptitle(f"F1 vs annotation frequency - {language}, {features} features, {negatives} negatives")
    fig.tight_layout()
    save(fig, png_path, pdf_path)


@styled
def plot_f1_by_category(
    scores: pd.DataFrame,
    png_path: str | os.PathLike,
    pdf_path: str | os.PathLike,
    *,
    language: str,
    features: str,
    negatives: str,
    fraction: float = 1.0,
    latent_dims: Sequence[int] = (12, 50, 100),
    baselines: Sequence[str] = BASELINES,
    seed: int = 0,
) -> None:
    """Per-concept F1 grouped by category (colour / shape / object, and "none" for
    concepts without one), a box plus jittered points per method."""
    sub = select(scores, language=language, features=features, negatives=negatives, fraction=fraction)
    methods = [(m, None) for m in baselines] + [("udm", d) for d in latent_dims]
    per = {md: concept_scores(select(sub, method=md[0], latent_dim=md[1])) for md in methods}
    methods = [md for md in methods if len(per[md])]
    cats_present = set(sub["category"].dropna().astype(str))
    cats = [c for c in CATEGORIES if c in cats_present] + sorted(cats_present - set(CATEGORIES))
    if sub["category"].isna().any():
        cats.append("none")
    colours = {
        md: (COLOURS.get(md[0], "k") if md[0] != "udm" else UDM_SHADES[i % len(UDM_SHADES)])
        for i, md in enumerate(md for md in methods if md[0] == "udm")
    }
    colours.update({md: COLOURS.get(md[0], "k") for md in methods if md[0] != "udm"})
    width = 0.8 / max(len(methods), 1)
    jitter = rng(seed, "figure", "f1_by_category")
    fig, ax = plt.subplots(figsize=(max(6.0, 0.45 * len(cats) * max(len(methods), 1) + 1.5), 4.2))
    for j, md in enumerate(methods):
        p = per[md]
        cat = p["category"].astype("object").where(p["category"].notna(), "none")
        for i, c in enumerate(cats):
            y = p.loc[cat == c, "f1"].to_numpy(float)
            if not len(y):
                continue
            pos = i - 0.4 + width * (j + 0.5)
            ax.boxplot(
                y,
                positions=[pos],
                widths=width * 0.8,
                showfliers=False,
                patch_artist=True,
                boxprops={"facecolor": colours[md], "alpha": 0.35},
                medianprops={"color": "k"},
            )
            ax.scatter(
                pos + jitter.uniform(-width / 4, width / 4, len(y)),
                y,
                s=8,
                color=colours[md],
                zorder=3,
                edgecolors="none",
            )
    counts = (
        sub.assign(c=sub["category"].astype("object").where(sub["category"].notna(), "none"))
        .groupby("c")["concept"]
        .nunique()
    )
    ax.set_xticks(range(len(cats)), [f"{c}\n(n = {int(counts.get(c, 0))})" for c in cats])
    ax.set_xlim(-0.5, len(cats) - 0.5)
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel("concept category")
    ax.set_ylabel("F1 per concept (mean over folds)")
    ax.set_title(f"F1 by category - {language}, {features}, {negatives} (n = {sub['concept'].nunique()} concepts)")
    ax.legend(
        [Patch(facecolor=colours[md], alpha=0.6) for md in methods],
        [method_name(*md) for md in methods],
        fontsize=7,
        loc="lower left",
    )
    fig.tight_layout()
    save(fig, png_path, pdf_path)


# ---------------------------------------------------------------- classifiers x objects


def _natural_key(text: str) -> list:
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", str(text))]


def choose_concepts(
    positives: pd.Series,
    n: int,
    categories: Mapping[str, str | None] | None = None,
) -> list[str]:
    """The `n` concepts with the most test-positive objects (ties by name), taking
    categories in turn (round-robin) when they are known so the choice mixes
    colours, shapes and objects."""
    ranked = sorted(positives.items(), key=lambda kv: (-kv[1], kv[0]))
    if not categories:
        return [c for c, _ in ranked[:n]]
    queues: dict[str, list[str]] = {}
    for concept, _ in ranked:
        queues.setdefault(categories.get(concept) or "none", []).append(concept)
    order = [c for c in CATEGORIES if c in queues] + sorted(set(queues) - set(CATEGORIES))
    chosen: list[str] = []
    while len(chosen) < n and any(queues[c] for c in order):
        for c in order:
            if queues[c] and len(chosen) < n:
                chosen.append(queues[c].pop(0))
    return chosen


@styled
def plot_probability_matrix(
    predictions: pd.DataFrame,
    images: pd.DataFrame,
    labels: pd.DataFrame,
    png_path: str | os.PathLike,
    pdf_path: str | os.PathLike,
    *,
    concepts: Sequence[str] | None = None,
    language: str,
    features: str,
    negatives: str,
    fraction: float = 1.0,
    method: str = "udm",
    latent_dim: int | None = 50,
    fold: int | None = None,
    n_concepts: int = 12,
    categories: Mapping[str, str | None] | None = None,
) -> None:
    """Concept classifiers (rows) against held-out test objects (columns): the
    probability averaged over the object's test images, from the fold in which the
    object was held out (one fold, or all folds when `fold` is None).  Dots mark
    ground-truth positives (label 1 of the test labels for `language`)."""
    pred = select(
        predictions,
        language=language,
        features=features,
        negatives=negatives,
        fraction=fraction,
        method=method,
        latent_dim=latent_dim,
    )
    if fold is not None:
        pred = pred[pred["fold"] == fold]
    pred = pred.merge(images[["image_id", "instance_id"]], on="image_id", how="inner")
    cells = pred.groupby(["fold", "concept", "instance_id"], sort=True)["probability"].mean().reset_index()
    test = labels[(labels["split"] == "test") & labels["fold"].isin(cells["fold"].unique())]
    if concepts is None:
        pos = test[(test["label"] == 1) & test["concept"].isin(cells["concept"].unique())]
        concepts = choose_concepts(pos.groupby("concept")["instance_id"].nunique(), n_concepts, categories)
    concepts = list(concepts)
    cells = cells[cells["concept"].isin(concepts)]
    matrix = cells.pivot_table(index="concept", columns="instance_id", values="probability", aggfunc="mean")
    instances = sorted(cells["instance_id"].unique(), key=_natural_key)
    matrix = matrix.reindex(index=concepts, columns=instances)
    truth = test[test["label"] == 1].merge(
        cells[["fold", "concept", "instance_id"]], on=["fold", "concept", "instance_id"]
    )
    width = min(max(6.5, 0.18 * len(instances) + 3.0), 40.0)
    fig, ax = plt.subplots(figsize=(width, max(2.5, 0.32 * len(concepts) + 1.6)))
    im = ax.imshow(matrix.to_numpy(float), aspect="auto", cmap="viridis", vmin=0, vmax=1, interpolation="nearest")
    col = {x: i for i, x in enumerate(instances)}
    row = {c: i for i, c in enumerate(concepts)}
    ax.scatter(
        [col[x] for x in truth["instance_id"]],
        [row[c] for c in truth["concept"]],
        s=10,
        color="white",
        edgecolors="black",
        linewidths=0.5,
        label="ground-truth positive (label 1)",
    )
    ax.set_yticks(range(len(concepts)), concepts)
    ax.set_xticks(range(len(instances)), instances, rotation=90, fontsize=max(3, min(7, 400 // max(len(instances), 1))))
    ax.set_xlabel("held-out test object")
    ax.set_ylabel("concept classifier")
    folds = "all folds" if fold is None else f"fold {fold}"
    ax.set_title(
        f"{method_name(method, latent_dim)} probabilities on held-out objects ({folds})\n"
        f"n = {len(concepts)} concepts x {len(instances)} objects"
    )
    fig.colorbar(im, ax=ax, label="mean probability (object's images)", fraction=0.04)
    fig.legend(loc="lower left", fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    save(fig, png_path, pdf_path)


@styled
def plot_vae_loss(
    losses: pd.DataFrame,
    png_path: str | os.PathLike,
    pdf_path: str | os.PathLike,
) -> None:
    """VAE training loss per epoch: one panel per latent size, one colour per
    fold, one line per VAE seed."""
    _need(losses, ["fold", "latent_dim", "vae_seed", "epoch", "loss"], "vae_loss")
    dims = sorted(int(d) for d in losses["latent_dim"].unique())
    fig, axes = plt.subplots(1, max(len(dims), 1), figsize=(3.8 * max(len(dims), 1), 3.4), squeeze=False)
    for ax, dim in zip(axes[0], dims):
        part = losses[losses["latent_dim"] == dim]
        for i, (fold, g) in enumerate(part.groupby("fold", sort=True)):
            for j, (_, s) in enumerate(g.groupby("vae_seed", sort=True)):
                s = s.sort_values("epoch")
                ax.plot(s["epoch"], s["loss"], color=f"C{i}", lw=1, label=f"fold {fold}" if j == 0 else None)
        n_seeds = part["vae_seed"].nunique()
        ax.set_title(f"latent size {dim} ({part['fold'].nunique()} folds x {n_seeds} seeds)")
        ax.set_xlabel("epoch")
        ax.legend(fontsize=7)
    axes[0][0].set_ylabel("training loss (negative ELBO per image)")
    fig.suptitle("VAE pretraining loss (unsupervised; no concepts involved)")
    fig.tight_layout()
    save(fig, png_path, pdf_path)
