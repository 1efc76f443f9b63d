"""Rule train_classifiers: see udm.stages.train_classifiers."""

from udm.core.rulelog import run_stage
from udm.stages import train_classifiers

run_stage(snakemake, train_classifiers.main)
