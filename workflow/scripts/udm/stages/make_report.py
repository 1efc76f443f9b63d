"""Rule make_report: `snakemake --report` of this workflow with this job's config
(a report is built from Snakemake's own records of the finished jobs)."""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import tempfile

import yaml

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as fh:
        yaml.safe_dump(params["config"], fh, sort_keys=True)
        configfile = fh.name
    # --nolock: the running workflow holds the lock; the report only reads records
    cmd = [
        sys.executable, "-m", "snakemake", "--snakefile", params["snakefile"], "--configfile", configfile,
        "--report", outputs["report"], "--nolock", "--quiet", "all",
    ]  # fmt: skip
    try:
        result = subprocess.run(cmd, capture_output=True, text=True)
    finally:
        os.unlink(configfile)
    log.info("snakemake --report output:\n%s%s", result.stdout, result.stderr)
    if result.returncode != 0:
        raise RuntimeError(f"snakemake --report failed:\n{result.stderr[-3000:]}")
