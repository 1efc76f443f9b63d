"""The figure of a one-factor-at-a-time study: a forest plot of UDM - LR."""

from __future__ import annotations

import os

import numpy as np
import pandas as pd

from udm.report.figures import plt, save, styled

FEATURE_MARKERS = ("o", "s", "^", "D")


@styled
def plot_study_forest(
    table: pd.DataFrame, png_path: str | os.PathLike, pdf_path: str | os.PathLike, title: str, method: str = "UDM"
) -> None:
    """One row per (factor, value), one panel per training fraction: the mean
    paired difference `method` - LR in concept F1 with its 95% bootstrap
    interval, a marker per feature set; the default setting's rows in bold,
    zero dashed."""
    fractions = sorted(table["fraction"].unique())
    settings = table[["factor", "value", "default"]].drop_duplicates(["factor", "value"])
    labels = [f"{f} = {v}" + (" (default)" if d else "") for f, v, d in settings.itertuples(index=False)]
    features = list(dict.fromkeys(table["features"]))
    height = 0.32 * len(settings) + 1.6
    fig, axes = plt.subplots(
        1, len(fractions), figsize=(4.2 * len(fractions) + 2.4, height), sharey=True, squeeze=False
    )
    y_of = {(f, v): len(settings) - 1 - i for i, (f, v) in enumerate(zip(settings["factor"], settings["value"]))}
    offsets = np.linspace(-0.18, 0.18, len(features)) if len(features) > 1 else [0.0]
    lo = np.nanmin(table["ci_low"]) if len(table) else -0.1
    hi = np.nanmax(table["ci_high"]) if len(table) else 0.1
    for ax, fraction in zip(axes[0], fractions):
        part = table[np.isclose(table["fraction"], fraction)]
        # alternate bands mark the factors
        for k, (factor, group) in enumerate(settings.groupby("factor", sort=False)):
            if k % 2 == 0:
                ys = [y_of[(factor, v)] for v in group["value"]]
                ax.axhspan(min(ys) - 0.5, max(ys) + 0.5, color="#f2f2f2", zorder=0)
        for j, feats in enumerate(features):
            rows = part[part["features"] == feats]
            y = np.array([y_of[(f, v)] for f, v in zip(rows["factor"], rows["value"])]) + offsets[j]
            x = rows["difference"].to_numpy(float)
            err = np.vstack([x - rows["ci_low"].to_numpy(float), rows["ci_high"].to_numpy(float) - x])
            ax.errorbar(
                x, y, xerr=err, fmt=FEATURE_MARKERS[j % len(FEATURE_MARKERS)], ms=4, lw=1, capsize=2,
                color=f"C{j}", label=f"{feats} features",
            )  # fmt: skip
        ax.axvline(0, color="k", ls="--", lw=0.8)
        ax.set_xlim(min(lo, -0.05) - 0.02, max(hi, 0.05) + 0.02)
        ax.set_title(f"{int(round(fraction * 100))}% training data")
        ax.set_xlabel(f"{method} - LR, mean concept F1 (95% CI)")
    axes[0][0].set_yticks(range(len(settings)))
    axes[0][0].set_yticklabels(labels[::-1], fontsize=7)
    for tick, (_, _, default) in zip(axes[0][0].get_yticklabels(), settings[::-1].itertuples(index=False)):
        if default:
            tick.set_fontweight("bold")
    axes[0][-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save(fig, png_path, pdf_path)


def _short(key: str) -> str:
    return key.split(".")[-1]


def heatmap_layout(keys: list[str]) -> tuple[str, str | None, list[str]]:
    """How a crossed study's factors map onto the heat map: the column factor
    (classifier.C when crossed, else the last factor), the panel factor
    (latent_dim when crossed) and the factors whose combinations are the rows."""
    column = "classifier.C" if "classifier.C" in keys else keys[-1]
    panel = "latent_dim" if "latent_dim" in keys and column != "latent_dim" else None
    return column, panel, [k for k in keys if k not in (column, panel)]


@styled
def plot_study_heatmap(
    table: pd.DataFrame,
    keys: list[str],
    png_path: str | os.PathLike,
    pdf_path: str | os.PathLike,
    title: str,
    method: str = "UDM",
) -> None:
    """A crossed study's cells: `method` - LR (mean concept F1) coloured on a diverging
    scale, each cell with its 95% bootstrap interval; bold where the interval
    excludes zero, the default cell outlined. One panel per (feature set,
    fraction) and value of the panel factor."""
    from matplotlib.patches import Rectangle

    column, panel, row_keys = heatmap_layout(keys)
    table = table.astype({k: str for k in keys})
    col_values = list(dict.fromkeys(table[column]))
    panel_values = list(dict.fromkeys(table[panel])) if panel else [None]
    row_values = list(dict.fromkeys(map(tuple, table[row_keys].to_numpy()))) if row_keys else [()]
    slices = list(dict.fromkeys(zip(table["features"], table["fraction"])))
    limit = max(0.02, float(np.nanmax(np.abs(table["difference"].to_numpy(float)))) if len(table) else 0.05)
    fig, axes = plt.subplots(
        len(slices),
        len(panel_values),
        figsize=(1.05 * len(col_values) * len(panel_values) + 3.2, 0.6 * len(row_values) * len(slices) + 1.6),
        squeeze=False,
        constrained_layout=True,
    )
    image = None
    for i, (features, fraction) in enumerate(slices):
        for j, pv in enumerate(panel_values):
            ax = axes[i][j]
            part = table[(table["features"] == features) & np.isclose(table["fraction"], fraction)]
            if panel:
                part = part[part[panel] == pv]
            grid = np.full((len(row_values), len(col_values)), np.nan)
            for r, rv in enumerate(row_values):
                for c, cv in enumerate(col_values):
                    cell = part[(part[column] == cv) & np.all(part[row_keys].to_numpy() == np.array(rv), axis=1)]
                    if cell.empty:
                        continue
                    row = cell.iloc[0]
                    grid[r, c] = row["difference"]
                    excludes_zero = row["ci_low"] > 0 or row["ci_high"] < 0
                    ax.text(
                        c, r, f"{row['difference']:+.3f}\n[{row['ci_low']:+.2f}, {row['ci_high']:+.2f}]",
                        ha="center", va="center", fontsize=5.5, fontweight="bold" if excludes_zero else "normal",
                    )  # fmt: skip
                    if row["default"]:
                        ax.add_patch(Rectangle((c - 0.5, r - 0.5), 1, 1, fill=False, lw=1.6, ec="k"))
            image = ax.imshow(grid, cmap="RdBu", vmin=-limit, vmax=limit, aspect="auto")
            ax.set_xticks(range(len(col_values)))
            ax.set_xticklabels(col_values, fontsize=6)
            if i == len(slices) - 1:
                ax.set_xlabel(_short(column), fontsize=7)
            ax.set_yticks(range(len(row_values)))
            ax.set_yticklabels(
                [", ".join(f"{_short(k)}={v}" for k, v in zip(row_keys, rv)) for rv in row_values] if j == 0 else [],
                fontsize=6,
            )
            heading = f"{features}, {int(round(fraction * 100))}% data"
            ax.set_title(heading + (f", {_short(panel)} {pv}" if panel else ""), fontsize=7)
    if image is not None:
        bar = fig.colorbar(image, ax=axes, shrink=0.6)
        bar.set_label(f"{method} - LR, mean concept F1", fontsize=7)
    fig.suptitle(title + "\n(bold: 95% interval excludes zero; outlined: the default settings)", fontsize=9)
    save(fig, png_path, pdf_path)
