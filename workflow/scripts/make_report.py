"""Rule make_report: `snakemake --report` of this workflow with this job's config."""

import subprocess
import sys
import tempfile

import yaml

from udm.rulelog import run


def make_report(config: dict, snakefile: str, output: str, log: str) -> None:
    with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as fh:
        yaml.safe_dump(config, fh, sort_keys=True)
        configfile = fh.name
    # --nolock: the running workflow holds the lock; the report only reads records
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", snakefile, "--configfile", configfile,
           "--report", output, "--nolock", "--quiet", "all"]
    with open(log, "a") as fh:
        subprocess.run(cmd, check=True, stdout=fh, stderr=subprocess.STDOUT)


run(snakemake, make_report, config=snakemake.params.config, snakefile=snakemake.params.snakefile,
    output=snakemake.output[0], log=snakemake.log[0])
