"""Running the workflow from a test, and reading which rules a dry run plans."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path


def run_snakemake(snakefile: Path, workdir: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    """`snakemake ARGS --cores 2` with the given Snakefile, in `workdir`."""
    cmd = [sys.executable, "-m", "snakemake", *args, "--cores", "2", "--snakefile", str(snakefile)]
    cmd += ["--directory", str(workdir)]
    result = subprocess.run(cmd, capture_output=True, text=True, cwd=workdir)
    if check and result.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}")
    return result


def planned_rules(text: str, targets: set[str] = frozenset()) -> set[str]:
    """The rules of a dry run's 'Job stats' table, the named targets left out."""
    if "Nothing to be done" in text:
        return set()
    rules = set()
    for line in text.split("Job stats:")[1].splitlines()[3:]:
        m = re.match(r"^(\w+)\s+(\d+)$", line.strip())
        if not m:
            break
        rules.add(m.group(1))
    return rules - {"total"} - set(targets)
