"""Rule measure_embedding_scale: see udm.stages.measure_embedding_scale."""

from udm.core.rulelog import run_stage
from udm.stages import measure_embedding_scale

run_stage(snakemake, measure_embedding_scale.main)
