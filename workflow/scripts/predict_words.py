"""Rule predict_words: see udm.stages.predict_words."""

from udm.core.rulelog import run_stage
from udm.stages import predict_words

run_stage(snakemake, predict_words.main)
