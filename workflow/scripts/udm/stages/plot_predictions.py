"""Rule plot_predictions: the contact sheet of the new objects (RGB view and
top words) and the retrieval figure (the most probable new images per word)."""

from __future__ import annotations

import pandas as pd

from udm.core.artifacts import read_table


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.report.predict_figures import contact_sheet, model_label, retrieval_figure
    from udm.report.predict_tables import select_model, top_words

    spec = params["predict"]
    language, method = spec["language"], spec["method"]
    probabilities = select_model(read_table(inputs["probabilities"], "word_probabilities"), language, method)
    images = read_table(inputs["images"], "images")
    rgb = dict(zip(images["image_id"].astype(str), images["rgb_path"].astype(str)))
    latent = probabilities["latent_dim"].iloc[0]
    title = f"{spec['name']} ({language}, {model_label(method, latent)}, {spec['feature_set']} features)"
    contact_sheet(top_words(probabilities, spec["top_k"]), rgb, outputs["contact_sheet"], title=title)
    ranked = pd.read_csv(inputs["retrieval"], dtype={"image_id": str, "concept": str})
    words = list(dict.fromkeys(ranked["concept"]))
    retrieval_figure(ranked, rgb, words, spec["retrieval_k"], outputs["retrieval"], title=title)
