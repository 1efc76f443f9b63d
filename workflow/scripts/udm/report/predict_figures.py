"""Figures of a prediction run (matplotlib, Agg): a contact sheet of the new
objects - each image's RGB view with its top words and their probabilities -
and the retrieval figure, the most probable new images of a few words."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import cv2  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from udm.core.artifacts import atomic_write  # noqa: E402
from udm.core.errors import InputError  # noqa: E402

STYLE = {"svg.hashsalt": "udm", "figure.dpi": 100, "font.size": 7, "axes.titlesize": 8}
DPI = 120
TILE = 96  # pixels of a thumbnail
MAX_IMAGES = 96  # the contact sheet shows at most this many images


RANK_LABELS = {
    "probability": "raw probability",
    "calibrated": "calibrated probability",
    "lift": "lift over the base rate",
    "log_odds": "log-odds against the base rate",
}


def score_text(value: float, rank_by: str) -> str:
    """A ranking score as the contact sheet prints it."""
    if rank_by == "lift":
        return f"x{value:.1f}"
    if rank_by == "log_odds":
        return f"{value:+.1f}"
    return f"{value:.3f}"


def model_label(method: str, latent_dim) -> str:
    if method == "udm":
        return f"UDM-{int(latent_dim)}" if latent_dim is not None and not pd.isna(latent_dim) else "UDM"
    names = {"lr": "category-free LR", "predefined": "predefined category", "svm": "linear SVM", "mlp": "MLP"}
    return names.get(method, method)


def thumbnail(path: str) -> np.ndarray:
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise InputError(path, "cannot read the RGB image")
    h, w = bgr.shape[:2]
    s = TILE / max(h, w)
    bgr = cv2.resize(bgr, (max(1, round(w * s)), max(1, round(h * s))), interpolation=cv2.INTER_AREA)
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def _save(fig: plt.Figure, path: str | os.PathLike) -> None:
    with atomic_write(path) as tmp:
        fig.savefig(tmp, format="png", dpi=DPI, metadata={"Software": None})
    plt.close(fig)


def _blank(ax) -> None:
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)


def contact_sheet(
    top: pd.DataFrame,
    rgb_paths: Mapping[str, str],
    path: str | os.PathLike,
    *,
    title: str,
    columns: int = 8,
) -> None:
    """One tile per new image (image id order, at most MAX_IMAGES): its RGB
    view, its top words with the score they are ranked by (``*``: a common
    word) and, where concepts have categories, its best colour, shape and
    object word (`top`: the top-words rows of one language and method)."""
    ids = sorted(top["image_id"].astype(str).unique())
    if not ids:
        raise InputError(None, "contact sheet: no predictions to show")
    shown = ids[:MAX_IMAGES]
    categories = [c for c in top.columns if c.startswith("top_")]
    rank_by = str(top["rank_by"].iloc[0]) if "rank_by" in top.columns else "probability"
    k = int(top.groupby("image_id").size().max()) + len(categories)
    columns = min(columns, len(shown))
    rows = math.ceil(len(shown) / columns)
    words = {i: g.sort_values("rank") for i, g in top.groupby("image_id")}
    # inches: a tile is its title, the image and k lines of words
    tile_w, image_h, title_h, line_h, head = 1.3, 1.1, 0.16, 0.115, 0.55
    tile_h = title_h + image_h + line_h * k + 0.08
    width, height = columns * tile_w + 0.1, rows * tile_h + head
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(width, height))
        for n, image_id in enumerate(shown):
            r, c = divmod(n, columns)
            x = 0.05 + c * tile_w
            y = height - head - r * tile_h - title_h - image_h
            ax = fig.add_axes((x / width, y / height, (tile_w - 0.1) / width, image_h / height))
            ax.imshow(thumbnail(rgb_paths[image_id]))
            ax.set_axis_off()
            ax.set_title(image_id, fontsize=6, pad=2)
            picked = words[image_id]
            common = picked["common"] if "common" in picked.columns else [False] * len(picked)
            score = picked["score"] if "score" in picked.columns else picked["probability"]
            lines = [
                f"{w}{'*' if c else ''} {score_text(v, rank_by)}" for w, c, v in zip(picked["concept"], common, score)
            ]
            first = picked.iloc[0]
            lines += [f"{c[4:]}: {first[c]}" for c in categories if isinstance(first[c], str)]
            fig.text(x / width, (y - 0.03) / height, "\n".join(lines), va="top", ha="left", fontsize=6.5)
        more = f" (the first {len(shown)} of {len(ids)} images)" if len(ids) > len(shown) else ""
        n_top = k - len(categories)
        heading = f"{title}: top {n_top} words per image by {RANK_LABELS.get(rank_by, rank_by)}{more}"
        if "common" in top.columns and top["common"].any():
            heading += "\n* common: positive for most training objects"
        fig.suptitle(heading, fontsize=9, y=1 - 0.08 / height, va="top")
        _save(fig, path)


def retrieval_figure(
    ranked: pd.DataFrame,
    rgb_paths: Mapping[str, str],
    words: Sequence[str],
    k: int,
    path: str | os.PathLike,
    *,
    title: str,
) -> None:
    """One row per word: its k most probable new images, with the probability
    (`ranked`: the retrieval table of one language and method)."""
    if not words:
        raise InputError(None, "retrieval figure: no words to show")
    n_images = ranked["image_id"].nunique()
    k = min(k, n_images)
    # inches: a word's label, then k tiles of a two-line title over the image
    label_w, tile_w, image_h, title_h, head = 0.9, 1.2, 1.0, 0.3, 0.4
    row_h = title_h + image_h + 0.1
    width, height = label_w + k * tile_w + 0.1, len(words) * row_h + head
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(width, height))
        for r, word in enumerate(words):
            y = height - head - r * row_h - title_h - image_h
            fig.text((label_w - 0.1) / width, (y + image_h / 2) / height, word, ha="right", va="center", fontsize=8)
            rows = ranked[ranked["concept"] == word].sort_values("image_rank").head(k)
            for c, row in enumerate(rows.itertuples(index=False)):
                x = label_w + c * tile_w
                ax = fig.add_axes((x / width, y / height, (tile_w - 0.1) / width, image_h / height))
                ax.imshow(thumbnail(rgb_paths[str(row.image_id)]))
                ax.set_axis_off()
                ax.set_title(f"{row.image_id}\np = {row.probability:.3f}", fontsize=5.5, pad=2)
        fig.suptitle(
            f"{title}:\nthe {k} most probable of {n_images} new images per word",
            fontsize=8,
            y=1 - 0.05 / height,
            va="top",
        )
        _save(fig, path)
