#!/usr/bin/env bash
# Lint and format checks: ruff (lint + format), snakefmt, snakemake --lint.
set -euo pipefail
cd "$(dirname "$0")/.."

ruff check .
ruff format --check .
snakefmt --check .

# snakemake --lint: every rule gets "Specify a conda environment or container",
# which this project declines on purpose (plain pip, one environment for the
# whole workflow: README "Quick start"); any other finding fails.
lint=$(python -m snakemake --lint 2>&1) && status=0 || status=$?
if ! grep -q "^Lints for rule" <<<"$lint" && [ "$status" -ne 0 ]; then
  printf '%s\n' "$lint" >&2
  echo "snakemake --lint failed before linting (see above)" >&2
  exit 1
fi
others=$(grep '^    \* ' <<<"$lint" | grep -v 'Specify a conda environment or container' || true)
snakefile_lints=$(grep -A3 '^Lints for snakefile' <<<"$lint" || true)
if [ -n "$others" ] || [ -n "$snakefile_lints" ]; then
  printf '%s\n' "$lint" >&2
  echo "snakemake --lint: findings other than the deliberate no-conda one" >&2
  exit 1
fi
echo "lint: ruff, ruff format, snakefmt and snakemake --lint clean (no-conda lint excepted)"
