"""Rule merge_classifier_folds: see udm.stages.merge_classifier_folds."""

from udm.core.rulelog import run_stage
from udm.stages import merge_classifier_folds

run_stage(snakemake, merge_classifier_folds.main)
