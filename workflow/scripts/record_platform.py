"""Rule record_platform: see udm.stages.record_platform."""

from udm.core.rulelog import run_stage
from udm.stages import record_platform

run_stage(snakemake, record_platform.main)
