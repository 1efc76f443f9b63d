"""Rule predict_words: a dataset's final models applied to new objects (config
`predict`): features with the training extractor, standardized with the
training statistics; every concept's probability per new image, the top words
per image and the new images ranked for the chosen words."""

from __future__ import annotations

import logging
import re
import time

import pandas as pd

from udm.core.artifacts import read_table, unreadable, write_table, write_text_atomic
from udm.core.errors import InputError
from udm.core.vocab import feature_set_bases

log = logging.getLogger(__name__)


def new_features(spec: dict, inputs: dict, params: dict, standardization: pd.DataFrame, threads: int):
    """(feature table of the new objects, their images table)."""
    from udm.data.ingest.images import assign_views
    from udm.data.new_objects import find_new_images, read_new_feature_table, table_header

    fs = spec["feature_set"]
    bases = feature_set_bases(fs)
    if spec.get("images"):
        # the shards (rule extract_new_features) checked and extracted the images, in image_id order
        shards = [read_table(path, "feature_table") for path in inputs["new_feature_shards"]]
        features = pd.concat(shards, ignore_index=True)
        return features, assign_views(find_new_images(spec))
    if bases == ["external"]:
        train = params["dataset_features"]
        header = table_header(inputs["train_feature_table"], train.get("format"))
        expected = [c for c in header if c != train["id_column"]]
        reference = f"the training feature table {inputs['train_feature_table']}"
        features, _ = read_new_feature_table(spec, train["groups"], expected, reference)
    elif "external" in bases:
        raise InputError(None, f"config key 'predict.features': feature set '{fs}' mixes an external table with others")
    else:
        row = standardization[standardization["input"] == "features"].iloc[0]
        expected = list(row["columns"])
        groups = {}
        for c in expected:
            groups.setdefault(c.split("__")[0], f"^{re.escape(c.split('__')[0])}__\\d+$")
        # the pipeline's own column names: their order within a group is what counts
        features, _ = read_new_feature_table(spec, groups, expected, f"the '{fs}' training features", ordered=False)
    images = features[["image_id", "instance_id"]].assign(view=0, rgb_path=None, depth_path=None)
    return features, images


def ranked_words(probabilities: pd.DataFrame, calibration: pd.DataFrame, spec: dict, inputs) -> pd.DataFrame:
    """The probabilities calibrated and ranked as config `predict` says
    (rank_by, common_base_rate, leave_out, leave_out_common)."""
    from udm.models.deploy.word_ranking import rank_words, with_calibration

    out = with_calibration(probabilities, calibration, source=inputs["calibration"])
    unknown = sorted(set(spec["leave_out"]) - set(out["concept"]))
    if unknown:
        raise InputError(None, f"config key 'predict.leave_out': {unknown[0]!r} has no final classifier")
    out = rank_words(
        out,
        spec["rank_by"],
        common_base_rate=spec["common_base_rate"],
        leave_out=spec["leave_out"],
        leave_out_common=spec["leave_out_common"],
    )
    common = sorted(set(out.loc[out["common"], "concept"]))
    left = sorted(set(out.loc[out["left_out"], "concept"]))
    log.info("ranked by %s; common words (base rate >= %s): %s", spec["rank_by"], spec["common_base_rate"], common)
    log.info("left out of the top words: %s", left or "none")
    return out


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    import torch

    from udm.models.deploy.apply import word_probabilities
    from udm.models.methods.interface import from_job_params
    from udm.report.predict_tables import default_words, retrieval, top_words

    spec = params["predict"]
    start = time.perf_counter()
    classifiers = read_table(inputs["classifiers"], "classifiers")
    standardization = read_table(inputs["standardization"], "standardization")
    try:
        states = torch.load(inputs["vae"], map_location="cpu", weights_only=True)
    except (RuntimeError, EOFError, OSError) as exc:  # a truncated zip archive
        if isinstance(exc, FileNotFoundError):
            raise
        raise unreadable(inputs["vae"], exc, "a torch model file") from None
    loaded = time.perf_counter()
    features, images = new_features(spec, inputs, params, standardization, threads)
    extracted = time.perf_counter()
    torch.set_num_threads(max(1, int(threads)))
    methods = from_job_params(params.get("methods"))
    probabilities = word_probabilities(
        features, classifiers, standardization, states, source=inputs["classifiers"], methods=methods
    )
    probabilities = ranked_words(probabilities, read_table(inputs["calibration"], "calibration"), spec, inputs)
    scored = time.perf_counter()
    log.info(
        "%d new images, %d classifiers: models read in %.2f s, features in %.2f s, probabilities in %.2f s",
        len(features),
        len(classifiers),
        loaded - start,
        extracted - loaded,
        scored - extracted,
    )
    write_table(
        probabilities,
        outputs["probabilities"],
        "word_probabilities",
        metadata={"dataset": wildcards["dataset"], "feature_set": spec["feature_set"]},
    )
    write_text_atomic(top_words(probabilities, spec["top_k"]).to_csv(index=False), outputs["top_words"])
    language, method = spec["language"], spec["method"]
    words = list(spec["words"]) or default_words(read_table(inputs["summary"], "classifier_summary"), language)
    ranked = retrieval(probabilities, words, language, method)
    write_text_atomic(ranked.to_csv(index=False), outputs["retrieval"])
    write_table(images, outputs["images"], "images")
