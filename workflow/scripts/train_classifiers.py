"""Rule train_classifiers: see udm.stages.train_classifiers."""

from udm import stages
from udm.rulelog import run_stage

run_stage(snakemake, stages.train_classifiers)
