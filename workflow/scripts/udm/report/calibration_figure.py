"""The reliability figure of the final models' calibration: per language
(rows) and method (columns), the observed share of positives against the mean
probability per bin, raw and calibrated, on held-out folds."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from udm.report.figures import STYLE, method_name, save  # noqa: E402

LINES = {"raw": ("#d62728", "raw"), "calibrated": ("#1f77b4", "calibrated")}


def plot_reliability(bins: pd.DataFrame, scores: pd.DataFrame, png_path, pdf_path, *, title: str) -> None:
    """One panel per (features, language) x (method): a curve per kind of
    probability, marker area proportional to the bin's share of predictions,
    ECE in the legend."""
    if bins.empty:  # e.g. final models of a dataset no experiment cross-validates: say so, do not fail
        with plt.rc_context(STYLE):
            fig = plt.figure(figsize=(6, 1.5))
            fig.text(
                0.5,
                0.5,
                "no out-of-fold predictions of the final models' setting:\nnothing was calibrated",
                ha="center",
                va="center",
            )
            fig.suptitle(title, fontsize=10)
            save(fig, png_path, pdf_path)
        return
    rows = sorted(bins[["features", "language"]].drop_duplicates().itertuples(index=False, name=None))
    methods = sorted(
        bins[["method", "latent_dim"]].drop_duplicates().itertuples(index=False, name=None),
        key=lambda m: (m[0] != "udm", m[0]),
    )
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(len(rows), len(methods), figsize=(3.0 * len(methods), 2.9 * len(rows)), squeeze=False)
        for i, (fs, language) in enumerate(rows):
            for j, (method, latent) in enumerate(methods):
                ax = axes[i][j]
                ax.plot([0, 1], [0, 1], color="#999999", lw=0.8, ls=":")
                sel = (bins["features"] == fs) & (bins["language"] == language) & (bins["method"] == method)
                score = scores[(scores["features"] == fs) & (scores["language"] == language)]
                score = score[score["method"] == method]
                for kind, (colour, label) in LINES.items():
                    b = bins[sel & (bins["probabilities"] == kind)].sort_values("bin")
                    if b.empty:
                        continue
                    share = b["weight"] / b["weight"].sum()
                    ece = float(score[f"ece_{kind}"].iloc[0]) if len(score) else float("nan")
                    ax.plot(b["confidence"], b["frequency"], color=colour, lw=1.2, label=f"{label}, ECE {ece:.3f}")
                    ax.scatter(b["confidence"], b["frequency"], s=8 + 300 * np.sqrt(share), color=colour, alpha=0.6)
                ax.set_xlim(0, 1)
                ax.set_ylim(0, 1)
                ax.set_aspect("equal")
                ax.set_title(f"{method_name(method, latent)} ({language}, {fs})", fontsize=9)
                ax.set_xlabel("mean probability in bin")
                if j == 0:
                    ax.set_ylabel("share of positives")
                ax.legend(loc="upper left", fontsize=7, frameon=False)
        fig.suptitle(title, fontsize=10)
        fig.tight_layout()
        save(fig, png_path, pdf_path)
