"""Glue between a rule's thin script and the library: logging to the rule's log
file, threads, and errors that say what is wrong."""

from __future__ import annotations

import json
import logging
import sys
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

from udm.core.arrow_memory import use_retaining_pool


def setup_logging(log_path: str | None) -> None:
    handlers: list[logging.Handler] = [logging.StreamHandler(sys.stderr)]
    if log_path:
        handlers.append(logging.FileHandler(log_path, mode="w", encoding="utf-8"))
    logging.basicConfig(
        level=logging.INFO,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        handlers=handlers,
        force=True,
    )
    logging.captureWarnings(True)


def run(smk: Any, main: Callable[..., Any], **kwargs: Any) -> Any:
    """Call `main(**kwargs)` with logging routed to the rule's log.

    A bad-input error, a broken artifact (naming the rule to rerun) or a full
    disk is logged as one clear line (and printed to stderr, which Snakemake
    shows) instead of a long traceback; other errors keep theirs.
    """
    log = smk.log[0] if len(smk.log) else None
    setup_logging(log)
    use_retaining_pool()
    logger = logging.getLogger(smk.rule)
    from udm.core.artifacts import ArtifactError
    from udm.core.errors import DiskFullError, InputError, NotWritableError

    start = time.perf_counter()
    try:
        result = main(**kwargs)
    except InputError as err:
        logger.error("bad input: %s", err)
        print(f"\nERROR (rule {smk.rule}): {err}\n", file=sys.stderr)
        sys.exit(1)
    except (DiskFullError, NotWritableError, ArtifactError) as err:
        logger.error("%s", err)
        print(f"\nERROR (rule {smk.rule}): {err}\n", file=sys.stderr)
        sys.exit(1)
    except Exception:
        logger.error("failed:\n%s", traceback.format_exc())
        raise
    seconds = time.perf_counter() - start
    logger.info("done in %.2f s", seconds)
    if log:
        write_timings(log, smk.rule, seconds, result)
    return result


def timings_path(log_path: str | Path) -> Path:
    """The job's timings record, beside its log: `<log>.timings.json`."""
    return Path(f"{log_path}.timings.json")


def write_timings(log_path: str | Path, rule: str, seconds: float, parts: Any = None) -> None:
    """The job's timings as a record perf/ reads (no log line to parse):
    the rule, the seconds the library worked, and the named parts of them a
    stage returns (a mapping of seconds; e.g. train_classifiers' solver time)."""
    record = {"rule": rule, "work_seconds": round(seconds, 6)}
    if isinstance(parts, dict):
        record.update({str(k): round(float(v), 6) for k, v in parts.items()})
    timings_path(log_path).write_text(json.dumps(record, indent=1, sort_keys=True) + "\n", encoding="utf-8")


def run_stage(smk: Any, stage: Callable[..., Any]) -> Any:
    """Run a `udm.stages` entry point with the rule's inputs, outputs, params,
    wildcards and threads (only named inputs/outputs are passed)."""
    return run(
        smk,
        stage,
        inputs=dict(smk.input.items()),
        outputs=dict(smk.output.items()),
        params=dict(smk.params.items()),
        wildcards=dict(smk.wildcards.items()),
        threads=smk.threads,
    )
