# Local defaults, picked up automatically because the Snakefile is top level.
cores: 2
show-failed-logs: true
printshellcmds: true
rerun-incomplete: true
# code changes rerun jobs through their params' code digests (workflow/rules/
# common.smk, code_digest), by content; Snakemake's own code trigger would
# rerun every script rule after a touch or a fresh clone (script mtimes)
rerun-triggers: [mtime, params, input, software-env]
# machine resources of a small workstation; rules declare their own needs
resources:
  mem_mb: 20000
