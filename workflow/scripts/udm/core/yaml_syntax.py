"""A YAML syntax error told as file:line:column. Snakemake's own loader says only
"not valid JSON or YAML"; the Snakefile checks the default config with this
first, so an edit that breaks config/config.yaml points at the broken line."""

from __future__ import annotations

import os

import yaml

from udm.core.errors import InputError


def check_yaml_syntax(path: str | os.PathLike) -> None:
    """Raise InputError naming `path`, the line and the column where YAML parsing fails."""
    with open(path, encoding="utf-8") as handle:
        text = handle.read()
    try:
        yaml.safe_load(text)
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        where = None if mark is None else f"{mark.line + 1}:{mark.column + 1}"
        problem = error.problem or ""
        if error.context and error.context_mark is not None:
            # e.g. a bracket opened here and never closed
            problem = f"{problem} ({error.context} from line {error.context_mark.line + 1})"
        raise InputError(path, f"not valid YAML: {problem}", where) from None
    except yaml.YAMLError as error:
        raise InputError(path, f"not valid YAML: {error}") from None


if __name__ == "__main__":
    # for a --configfile file, which Snakemake parses before the workflow starts
    import sys

    for name in sys.argv[1:]:
        try:
            check_yaml_syntax(name)
        except InputError as error:
            sys.exit(str(error))
        print(f"{name}: valid YAML")
