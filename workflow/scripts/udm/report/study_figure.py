"""The figure of a one-factor-at-a-time study: a forest plot of UDM - LR."""

from __future__ import annotations

import os

import numpy as np
import pandas as pd

from udm.report.figures import plt, save, styled

FEATURE_MARKERS = ("o", "s", "^", "D")


@styled
def plot_study_forest(
    table: pd.DataFrame, png_path: str | os.PathLike, pdf_path: str | os.PathLike, title: str
) -> None:
    """One row per (factor, value), one panel per training fraction: the mean
    paired difference UDM - LR in concept F1 with its 95% bootstrap interval, a
    marker per feature set; the default setting's rows in bold, zero dashed."""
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
        ax.set_xlabel("UDM - LR, mean concept F1 (95% CI)")
    axes[0][0].set_yticks(range(len(settings)))
    axes[0][0].set_yticklabels(labels[::-1], fontsize=7)
    for tick, (_, _, default) in zip(axes[0][0].get_yticklabels(), settings[::-1].itertuples(index=False)):
        if default:
            tick.set_fontweight("bold")
    axes[0][-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save(fig, png_path, pdf_path)
