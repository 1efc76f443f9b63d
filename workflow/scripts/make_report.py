"""Rule make_report: `snakemake --report` of this workflow with this job's config."""

import logging
import subprocess
import sys
import tempfile

import yaml

from udm.rulelog import run


def make_report(config: dict, snakefile: str, output: str) -> None:
    with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as fh:
        yaml.safe_dump(config, fh, sort_keys=True)
        configfile = fh.name
    # --nolock: the running workflow holds the lock; the report only reads records
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", snakefile, "--configfile", configfile,
           "--report", output, "--nolock", "--quiet", "all"]
    result = subprocess.run(cmd, capture_output=True, text=True)
    logging.info("snakemake --report output:\n%s%s", result.stdout, result.stderr)
    if result.returncode != 0:
        raise RuntimeError(f"snakemake --report failed:\n{result.stderr[-3000:]}")


run(snakemake, make_report, config=snakemake.params.config, snakefile=snakemake.params.snakefile,
    output=snakemake.output[0])
