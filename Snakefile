# UDM: grounded word classifiers on a VAE embedding of RGB-D features.
# `snakemake --cores 2` runs every experiment in config/config.yaml on the
# embedded synthetic dataset and writes the paper's tables and figures.

import os
import sys

from snakemake.utils import min_version

min_version("9.11")


# the library lives next to the rule scripts
sys.path.insert(0, os.path.join(workflow.basedir, "workflow", "scripts"))

from udm.core.yaml_syntax import check_yaml_syntax  # noqa: E402

# the defaults, found beside this Snakefile whatever the working directory
# (--directory elsewhere); --configfile files are merged over them. Checked
# first: Snakemake's loader would not say where a syntax error is.
DEFAULT_CONFIG = os.path.join(workflow.basedir, "config", "config.yaml")
check_yaml_syntax(DEFAULT_CONFIG)


configfile: DEFAULT_CONFIG


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/dataset.smk"
include: "workflow/rules/tokens.smk"
include: "workflow/rules/negatives.smk"
include: "workflow/rules/features.smk"
include: "workflow/rules/embeddings.smk"
include: "workflow/rules/predictions.smk"
include: "workflow/rules/metrics.smk"
include: "workflow/rules/tables.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/studies.smk"
include: "workflow/rules/claims.smk"
include: "workflow/rules/platform.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/models.smk"
include: "workflow/rules/predict.smk"
include: "workflow/rules/cluster.smk"


rule all:
    default_target: True
    input:
        rules.dataset.input,
        rules.tables.input,
        rules.figures.input,
        rules.studies.input,
        rules.claims.input,
        rules.platform.input,
