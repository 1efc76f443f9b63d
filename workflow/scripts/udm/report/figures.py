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
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.patches import Patch, Rectangle  # noqa: E402

from udm.core.artifacts import atomic_write  # noqa: E402
from udm.core.errors import InputError  # noqa: E402
from udm.core.seeds import rng  # noqa: E402
from udm.core.vocab import BASELINES, CATEGORIES, TrainingFraction  # noqa: E402
from udm.evaluation.scores import concept_scores, select  # noqa: E402

STYLE = {
    "svg.hashsalt": "udm",
    "figure.dpi": 100,
    "font.size": 9,
    "axes.titlesize": 10,
    "pdf.compression": 6,
    "path.simplify": True,
}
DPI = 150
COLOURS = {"predefined": "#7f7f7f", "lr": "#d62728", "udm": "#1f77b4", "svm": "#2ca02c", "mlp": "#ff7f0e"}
# plug-in methods, in the order they come
OTHER_COLOURS = ("#8c564b", "#e377c2", "#17becf", "#bcbd22", "#9467bd")
UDM_SHADES = ("#9ecae1", "#1f77b4", "#08306b", "#6a51a3")
# (marker, line style, the line style in words) of the built-in methods; the
# plug-ins take PLUGIN_LINES in the order they come
LINES = {
    "udm": ("o", "-", "solid"),
    "lr": ("s", "--", "dashed"),
    "predefined": ("^", "-.", "dash-dot"),
    "svm": ("D", ":", "dotted"),
    "mlp": ("v", (0, (3, 1, 1, 1, 1, 1)), "dash-dot-dot"),
}
PLUGIN_LINES = (
    ("P", (0, (10, 3)), "long dashes"),
    ("X", (0, (1, 1)), "dense dots"),
    ("*", (0, (10, 3, 1, 3)), "long dash-dot"),
    ("h", (0, (1, 4)), "sparse dots"),
    ("<", (0, (10, 3, 1, 3, 1, 3)), "long dash-dot-dot"),
)

# a method the figures draw: its name and latent size (None: not on the embedding)
Drawn = tuple[str, int | None]


@dataclass(frozen=True)
class Style:
    colour: str
    marker: str
    linestyle: object
    dash: str  # the line style in words, for a title
    label: str


def method_styles(methods: Sequence[Drawn]) -> dict[Drawn, Style]:
    """Colour, marker, line style and label of each drawn (method, latent
    size). The built-ins keep their own; each plug-in takes the next of
    OTHER_COLOURS / PLUGIN_LINES in the order the plug-ins come, so a method
    beyond the paper never changes how the paper's are drawn. A method at
    several latent sizes gets shades of its colour, light to dark in the order
    given (UDM: UDM_SHADES); at one latent size, its own colour."""
    plugins = list(dict.fromkeys(m for m, _ in methods if m not in LINES))
    out = {}
    for method in dict.fromkeys(m for m, _ in methods):
        k = plugins.index(method) if method in plugins else None
        base = COLOURS[method] if k is None else OTHER_COLOURS[k % len(OTHER_COLOURS)]
        marker, linestyle, dash = LINES[method] if k is None else PLUGIN_LINES[k % len(PLUGIN_LINES)]
        dims = [d for m, d in methods if m == method]
        for i, dim in enumerate(dims):
            colour = base
            if len(dims) > 1:
                colour = UDM_SHADES[i % len(UDM_SHADES)] if method == "udm" else _shade(base, i)
            out[(method, dim)] = Style(colour, marker, linestyle, dash, method_name(method, dim))
    return out


def _shade(colour: str, i: int) -> str:
    """The i-th shade of `colour`, as UDM_SHADES runs: lighter, itself, darker, darker still."""
    rgb = np.array(matplotlib.colors.to_rgb(colour))
    if i == 0:
        rgb = rgb + (1 - rgb) * 0.5
    elif i > 1:
        rgb = rgb * max(0.25, 1 - 0.35 * (i - 1))
    return matplotlib.colors.to_hex(rgb)


def styled(func):
    """Run a plotting function under the module's fixed rcParams."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with plt.rc_context(STYLE):
            return func(*args, **kwargs)

    return wrapper


def method_name(method: str, latent_dim=None) -> str:
    """'UDM-50', 'category-free LR', ...; a plug-in by its name (on the embedding: 'name-50')."""
    names = {
        "udm": "UDM",
        "lr": "category-free LR",
        "predefined": "predefined category",
        "svm": "linear SVM",
        "mlp": "MLP",
    }
    name = names.get(method, method)
    return f"{name}-{int(latent_dim)}" if latent_dim is not None and not pd.isna(latent_dim) else name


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
    # imported here: scipy.stats takes ~1 s to import and only this figure needs it
    from scipy.stats import gaussian_kde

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
    methods: Sequence[Drawn] | None = None,
    examples: str = "positive",
    f1_threshold: float = 0.7,
) -> None:
    """Concept F1 against the number of labelled training examples (mean over folds;
    `examples` = "positive" counts n_train_pos, "all" adds n_train_neg), one panel
    per method (`methods`, default category-free LR and UDM at `latent_dim`),
    points coloured by density.  The shaded quadrant is "few examples (below the
    median over the concepts shown, each once), F1 >= f1_threshold"; its concept
    count is in the legend."""
    _need(scores, ["n_train_pos", "n_train_neg"], "scores")
    sub = select(scores, language=language, features=features, negatives=negatives, fraction=fraction)
    panels = list(methods) if methods is not None else [("lr", None), ("udm", latent_dim)]
    per = {md: concept_scores(select(sub, method=md[0], latent_dim=md[1])) for md in panels}
    xs = {
        md: (p["n_train_pos"] + (p["n_train_neg"] if examples == "all" else 0)).to_numpy(float) for md, p in per.items()
    }
    # one value per concept: every method of a setting trains on the same labels,
    # so a method drawn beside the others does not move the median
    by_concept = (
        pd.concat([pd.Series(xs[md], index=per[md]["concept"].to_numpy()) for md in panels]) if panels else None
    )
    pooled = by_concept[~by_concept.index.duplicated()].to_numpy(float) if by_concept is not None else np.array([])
    median = float(np.median(pooled)) if len(pooled) else 0.0
    log = _use_log(pooled)
    ncols = min(len(panels), 3) or 1
    nrows = -(-len(panels) // ncols) or 1
    fig, grid = plt.subplots(
        nrows,
        ncols,
        figsize=(5 * ncols, 3.9 * nrows),
        sharey=True,
        sharex=True,
        layout="constrained",
        squeeze=False,
    )
    axes = list(grid.flat)
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    points = None
    for ax, md in zip(axes, panels):
        x, y = xs[md], per[md]["f1"].to_numpy(float)
        dens = _density(np.log10(x) if log else x, y)
        dens = dens / dens.max() if len(dens) and dens.max() > 0 else dens  # 1 = the panel's densest point
        order = np.argsort(dens, kind="stable")  # densest points drawn last
        points = ax.scatter(
            x[order],
            y[order],
            c=dens[order],
            cmap="viridis",
            vmin=0,
            vmax=1,
            s=18,
            edgecolors="none",
            label=f"concepts (n = {len(x)})",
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
        ax.set_title(f"{method_name(*md)} (n = {len(x)} concepts)")
        what = "positive" if examples == "positive" else "labelled (pos. + neg.)"
        ax.set_xlabel(f"{what} training examples per concept (mean over folds)")
    for row in grid:
        row[0].set_ylabel("F1 (mean over folds and trials)")
    if points is not None:
        fig.colorbar(
            points, ax=axes[: len(panels)], label="density of concepts (1 = the panel's densest point)", shrink=0.9
        )
    fig.suptitle(
        f"F1 vs labelled examples - {language}, {features} features, {negatives} negatives, "
        f"{TrainingFraction.of(fraction).column} data"
    )
    save(fig, png_path, pdf_path)


@styled
def plot_low_resource_curves(
    scores: pd.DataFrame,
    png_path: str | os.PathLike,
    pdf_path: str | os.PathLike,
    *,
    languages: Sequence[str],
    latent_dim: int = 50,
    methods: Sequence[Drawn] | None = None,
) -> None:
    """Mean concept F1 against the training fraction: one panel per language
    and setting (features x negatives), a line per method (`methods`, default
    UDM at `latent_dim` and category-free LR) in the method's own colour, line
    style and marker, so every panel compares the methods on one setting."""
    methods = list(methods) if methods is not None else [("udm", latent_dim), ("lr", None)]
    styles = method_styles(methods)
    by = ["features", "negatives", "fraction"]
    per = {
        language: pd.concat(
            [concept_scores(select(scores, language=language, method=m, latent_dim=d), by=by) for m, d in methods],
            ignore_index=True,
        )
        for language in languages
    }
    panels = [
        (language, feats, negs)
        for language in languages
        for negs in sorted(per[language]["negatives"].unique())
        for feats in sorted(per[language]["features"].unique())
        if not select(per[language], features=feats, negatives=negs).empty
    ]
    n_features = max([per[lang]["features"].nunique() for lang in languages] or [1])
    # a row per (language, negatives) with a column per feature set; one setting per language: a row of languages
    n_cols = max(1, n_features if len(panels) > len(languages) else len(panels))
    n_rows = -(-max(len(panels), 1) // n_cols)
    fig, axes = plt.subplots(
        n_rows, n_cols, figsize=(5.2 * n_cols + 0.8, 3.6 * n_rows + 0.9), squeeze=False, sharey=True
    )
    handles: dict[str, object] = {}  # legend: one entry per method
    for ax, (language, feats, negs) in zip(axes.flat, panels):
        n_concepts = []
        for md in methods:
            part = select(per[language], features=feats, negatives=negs, method=md[0], latent_dim=md[1])
            if part.empty:
                continue
            style = styles[md]
            curve = part.groupby("fraction").agg(f1=("f1", "mean"), n=("concept", "nunique"))
            n_concepts += list(curve["n"])
            (line,) = ax.plot(
                curve.index * 100,
                curve["f1"],
                linestyle=style.linestyle,
                marker=style.marker,
                ms=4,
                lw=1.6,
                color=style.colour,
                label=style.label,
            )
            handles.setdefault(style.label, line)
        ax.set_xlabel("training data (% of the training folds)")
        ax.set_ylim(0, 1)
        ax.set_title(f"{language}, {feats} features, {negs} negatives (n = {_n_range(n_concepts)})", fontsize=9)
    for ax in axes.flat[len(panels) :]:
        ax.set_visible(False)
    for row in axes:
        row[0].set_ylabel("mean F1 over concepts")
    fig.legend(
        list(handles.values()),
        list(handles),
        loc="lower center",
        ncol=max(len(handles), 1),
        fontsize=9,
        frameon=False,
        handlelength=3.2,  # long enough to show the dashes
    )
    fig.suptitle("Low-resource learning curves: mean F1 over concepts vs training fraction (n: concepts per fraction)")
    fig.tight_layout(rect=(0, 0.5 / fig.get_figheight(), 1, 1))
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
    methods: Sequence[Drawn] | None = None,
) -> None:
    """Concept F1 against how often the word was used in the training descriptions
    (n_train_mentions, mean over folds), one series per method (`methods`,
    default category-free LR and UDM at `latent_dim`), one panel per fraction."""
    _need(scores, ["n_train_mentions"], "scores")
    methods = list(methods) if methods is not None else [("lr", None), ("udm", latent_dim)]
    styles = method_styles(methods)
    sub = select(scores, language=language, features=features, negatives=negatives)
    fig, axes = plt.subplots(1, len(fractions), figsize=(4.5 * len(fractions), 3.8), sharey=True, squeeze=False)
    for ax, fraction in zip(axes[0], fractions):
        part = select(sub, fraction=fraction)
        n = part["concept"].nunique()
        all_x = []
        for md in methods:
            per = concept_scores(select(part, method=md[0], latent_dim=md[1]))
            x = per["n_train_mentions"].to_numpy(float)
            all_x.append(x)
            ax.scatter(
                x,
                per["f1"],
                marker=styles[md].marker,
                s=16,
                alpha=0.6,
                color=styles[md].colour,
                edgecolors="none",
                label=f"{styles[md].label} (n = {len(per)} concepts)",
            )
        if _use_log(np.concatenate(all_x)):
            ax.set_xscale("log")
        ax.set_title(f"{TrainingFraction.of(fraction).column} training data (n = {n} concepts)")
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
    methods: Sequence[Drawn] | None = None,
    seed: int = 0,
) -> None:
    """Per-concept F1 grouped by category (colour / shape / object, and "none" for
    concepts without one), a box plus jittered points per method (`methods`,
    default the paper's baselines and UDM at each of `latent_dims`)."""
    sub = select(scores, language=language, features=features, negatives=negatives, fraction=fraction)
    if methods is None:
        methods = [(m, None) for m in BASELINES] + [("udm", d) for d in latent_dims]
    styles = method_styles(methods)  # before dropping the empty ones: the same colours in every figure
    per = {md: concept_scores(select(sub, method=md[0], latent_dim=md[1])) for md in methods}
    methods = [md for md in methods if len(per[md])]
    colours = {md: styles[md].colour for md in methods}
    cats_present = set(sub["category"].dropna().astype(str))
    cats = [c for c in CATEGORIES if c in cats_present] + sorted(cats_present - set(CATEGORIES))
    if sub["category"].isna().any():
        cats.append("none")
    width = 0.8 / max(len(methods), 1)
    fig, ax = plt.subplots(figsize=(max(6.0, 0.45 * len(cats) * max(len(methods), 1) + 1.5), 4.2))
    for j, md in enumerate(methods):
        p = per[md]
        # each method its own jitter: a method drawn beside it does not move its points
        jitter = rng(seed, "figure", "f1_by_category", styles[md].label)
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
        [styles[md].label for md in methods],
        fontsize=7,
        loc="lower left",
    )
    fig.tight_layout()
    save(fig, png_path, pdf_path)


# ---------------------------------------------------------------- classifiers x objects


def _natural_key(text: str) -> list:
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", str(text))]


# the probability matrix leaves out words positive for more than this share of
# the objects shown ("image", "object"): they tell no object from another
MAX_POSITIVE_SHARE = 0.8


def choose_concepts(
    positives: pd.Series,
    n: int,
    categories: Mapping[str, str | None] | None = None,
    n_objects: int | None = None,
    max_share: float = MAX_POSITIVE_SHARE,
) -> list[str]:
    """The `n` concepts with the most test-positive objects (ties by name), taking
    categories in turn (round-robin) when they are known so the choice mixes
    colours, shapes and objects. With `n_objects`, concepts positive for more
    than `max_share` of them are left out."""
    if n_objects:
        positives = positives[positives <= max_share * n_objects]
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
    instances: pd.DataFrame | None = None,
    max_positive_share: float = MAX_POSITIVE_SHARE,
) -> None:
    """Concept classifiers (rows) against held-out test objects (columns): the
    probability averaged over the object's test images, from the fold in which the
    object was held out (one fold, or all folds when `fold` is None).  Dots mark
    ground-truth positives (label 1 of the test labels for `language`).

    With `instances` (instance_id, class) the objects are grouped by class and
    labelled with the class name.  Chosen concepts (`concepts` None) leave out
    words positive for more than `max_positive_share` of the objects; the title
    names them."""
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
    n_objects = cells["instance_id"].nunique()
    too_common: list[str] = []
    if concepts is None:
        pos = test[(test["label"] == 1) & test["concept"].isin(cells["concept"].unique())]
        positives = pos.groupby("concept")["instance_id"].nunique()
        too_common = sorted(positives[positives > max_positive_share * n_objects].index)
        concepts = choose_concepts(positives, n_concepts, categories, n_objects, max_positive_share)
    concepts = list(concepts)
    cells = cells[cells["concept"].isin(concepts)]
    matrix = cells.pivot_table(index="concept", columns="instance_id", values="probability", aggfunc="mean")
    class_of = {} if instances is None else dict(zip(instances["instance_id"], instances["class"]))
    instances_shown = sorted(cells["instance_id"].unique(), key=lambda x: (str(class_of.get(x, "")), _natural_key(x)))
    matrix = matrix.reindex(index=concepts, columns=instances_shown)
    truth = test[test["label"] == 1].merge(
        cells[["fold", "concept", "instance_id"]], on=["fold", "concept", "instance_id"]
    )
    width = min(max(6.5, 0.18 * len(instances_shown) + 3.5), 40.0)
    fig, ax = plt.subplots(figsize=(width, max(2.8, 0.32 * len(concepts) + 2.2)))
    im = ax.imshow(matrix.to_numpy(float), aspect="auto", cmap="viridis", vmin=0, vmax=1, interpolation="nearest")
    col = {x: i for i, x in enumerate(instances_shown)}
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
    names = [f"{c} ({categories[c]})" if categories and categories.get(c) else c for c in concepts]
    ax.set_yticks(range(len(concepts)), names)
    if class_of:
        # one label per class, at the middle of its objects, and a line between classes
        groups = pd.Series([str(class_of.get(x, "?")) for x in instances_shown])
        starts = np.flatnonzero(groups.ne(groups.shift()).to_numpy())
        ends = np.append(starts[1:], len(groups))
        ax.set_xticks((starts + ends - 1) / 2, groups.iloc[starts], rotation=90, fontsize=8)
        ax.set_xticks(range(len(instances_shown)), minor=True)
        ax.tick_params(axis="x", which="minor", length=2)
        for boundary in starts[1:]:
            ax.axvline(boundary - 0.5, color="white", lw=1.2)
        ax.set_xlabel(f"held-out test objects, grouped by class ({len(starts)} classes)")
    else:
        size = max(3, min(7, 400 // max(len(instances_shown), 1)))
        ax.set_xticks(range(len(instances_shown)), instances_shown, rotation=90, fontsize=size)
        ax.set_xlabel("held-out test object")
    ax.set_ylabel("concept classifier (category)")
    folds = "all folds" if fold is None else f"fold {fold}"
    title = (
        f"{method_name(method, latent_dim)} probabilities on held-out objects ({folds})\n"
        f"n = {len(concepts)} concepts x {len(instances_shown)} objects"
    )
    if too_common:
        shown = ", ".join(too_common[:6]) + (", ..." if len(too_common) > 6 else "")
        title += f"; left out, positive for > {max_positive_share:.0%} of the objects: {shown}"
    ax.set_title(title)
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
    fold, one line per VAE seed.  Training runs a fixed number of epochs (no
    convergence criterion); each panel's title gives how much the loss still
    fell over the last tenth of the epochs (mean over its VAEs)."""
    _need(losses, ["fold", "latent_dim", "vae_seed", "epoch", "loss"], "vae_loss")
    dims = sorted(int(d) for d in losses["latent_dim"].unique())
    fig, axes = plt.subplots(1, max(len(dims), 1), figsize=(3.9 * max(len(dims), 1), 3.6), squeeze=False)
    for ax, dim in zip(axes[0], dims):
        part = losses[losses["latent_dim"] == dim]
        falls = []
        for i, (fold, g) in enumerate(part.groupby("fold", sort=True)):
            for j, (_, s) in enumerate(g.groupby("vae_seed", sort=True)):
                s = s.sort_values("epoch")
                ax.plot(s["epoch"], s["loss"], color=f"C{i}", lw=1, label=f"fold {fold}" if j == 0 else None)
                falls.append(last_epochs_fall(s["loss"].to_numpy(float)))
        n_seeds = part["vae_seed"].nunique()
        n_epochs = int(part["epoch"].max())
        tail = max(1, n_epochs // 10)
        ax.set_title(
            f"latent size {dim} ({part['fold'].nunique()} folds x {n_seeds} seeds)\n"
            f"last {tail} of {n_epochs} epochs: loss fell {np.mean(falls):.1%}",
            fontsize=9,
        )
        ax.set_xlabel("epoch")
        ax.legend(fontsize=7)
    axes[0][0].set_ylabel("training loss (negative ELBO per image)")
    fig.suptitle("VAE pretraining loss on the training images (a fixed number of epochs, not trained to a plateau)")
    fig.tight_layout()
    save(fig, png_path, pdf_path)


def last_epochs_fall(loss: np.ndarray) -> float:
    """Relative fall of a loss curve over its last tenth of epochs (at least one):
    (loss at the start of that stretch - last loss) / |last loss|."""
    if len(loss) < 2:
        return 0.0
    tail = max(1, len(loss) // 10)
    return float((loss[-1 - tail] - loss[-1]) / max(abs(loss[-1]), 1e-12))
