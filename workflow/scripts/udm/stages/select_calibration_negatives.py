"""Rule select_calibration_negatives: one language's concept labels and
negatives per cross-validation fold under the final models' label rule, for
the cross-validation their calibration is fit on (cross_validate_final_models)."""

from __future__ import annotations

import logging

from udm.core.artifacts import read_table, write_table

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.text.final_labels import FinalLabelRule, cv_labels_and_negatives

    language = wildcards["lang"]
    labels, negatives = cv_labels_and_negatives(
        read_table(inputs["tokens"], "tokens"),
        read_table(inputs["folds"], "folds"),
        language,
        params["seed"],
        FinalLabelRule.from_params(params),
    )
    log.info(
        "%s: concepts per fold %s (%s negatives; label rule %s)",
        language,
        labels.groupby("fold")["concept"].nunique().to_dict(),
        params["strategy"],
        params.get("deploy_labels"),
    )
    write_table(labels, outputs["labels"], "labels")
    write_table(negatives, outputs["negatives"], "negatives")
