"""Rule select_final_negatives: one language's concept labels and negatives on
every instance of the dataset (no held-out fold), for the final models."""

from __future__ import annotations

import logging

from udm.core.artifacts import read_table, write_table

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.text.final_labels import FinalLabelRule, final_labels_and_negatives

    language = wildcards["lang"]
    labels, negatives = final_labels_and_negatives(
        read_table(inputs["tokens"], "tokens"),
        language,
        params["seed"],
        FinalLabelRule.from_params(params),
    )
    log.info(
        "%s: %d concepts on %d instances (%s negatives; label rule %s)",
        language,
        labels["concept"].nunique(),
        labels["instance_id"].nunique(),
        params["strategy"],
        params.get("deploy_labels"),
    )
    write_table(labels, outputs["labels"], "labels")
    write_table(negatives, outputs["negatives"], "negatives")
