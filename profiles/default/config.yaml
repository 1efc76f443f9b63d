# Local defaults, picked up automatically because the Snakefile is top level.
cores: 2
show-failed-logs: true
printshellcmds: true
rerun-incomplete: true
# machine resources of a small workstation; rules declare their own needs
resources:
  mem_mb: 20000
