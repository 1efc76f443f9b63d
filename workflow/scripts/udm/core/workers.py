"""A job's independent units of work (one VAE; one fold's labels and PV-DM) on its cores.

`unit_map(workers)` gives a map over units: in this process for one worker (no
pool, nothing to start), otherwise over `workers` spawned worker processes. The
results come back in the units' order either way (an iterator: the first unit's
result is there while later units still run), and each worker runs its
units single-threaded as the in-process path does, so a job's outputs do not
depend on how many workers it had. What workers log reaches this process's
loggers (the rule's log file), each line prefixed with "worker <n>:"; an error
raised in a worker is raised here as the same exception.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import pickle
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from contextlib import contextmanager
from functools import partial
from itertools import count
from logging.handlers import QueueHandler, QueueListener
from typing import Any, TypeVar

Unit = TypeVar("Unit")
Result = TypeVar("Result")
UnitMap = Callable[[Callable[[Unit], Result], Iterable[Unit]], Iterator[Result]]

log = logging.getLogger(__name__)

_map_numbers = count(1)
# in a worker: the function of the map it is working for, by the map's key
_functions_here: dict[str, Callable] = {}

# set in each worker before it imports numpy or torch (the libraries read them
# when they load): one thread each, as in a one-thread job, whatever the job's
# threads (Snakemake sets these variables to the job's threads)
ONE_THREAD_ENV = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "GOTO_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)


def in_process(function: Callable[[Unit], Result], units: Iterable[Unit]) -> Iterator[Result]:
    """The units one after another in this process, each when its result is asked for."""
    return map(function, units)


@contextmanager
def unit_map(workers: int) -> Iterator[UnitMap]:
    """A map over independent units for a job with `workers` cores: in-process
    for 1, else a pool of that many worker processes (shut down on leaving)."""
    if workers <= 1:
        yield in_process
        return
    with _worker_pool(workers) as pool:
        yield partial(_pooled_map, pool)


def _pooled_map(
    pool: ProcessPoolExecutor, function: Callable[[Unit], Result], units: Iterable[Unit]
) -> Iterator[Result]:
    # pickled once, not once per unit: a partial's bound inputs (whole tables)
    # would otherwise cost more than a small unit
    pickled = pickle.dumps(function, protocol=pickle.HIGHEST_PROTOCOL)
    key = f"{os.getpid()}-{next(_map_numbers)}"
    with _main_script_hidden():  # the pool starts its workers while units are submitted
        futures = [pool.submit(_run_unit, key, pickled, unit) for unit in units]
    return _in_order(futures)


def _run_unit(key: str, pickled: bytes, unit: Unit) -> Result:
    """In a worker: the unit's function, unpickled once per worker and map."""
    function = _functions_here.get(key)
    if function is None:
        _functions_here.clear()  # keep one map's inputs: maps come one after another
        function = _functions_here[key] = pickle.loads(pickled)
    return function(unit)


def _in_order(futures: list[Future]) -> Iterator[Result]:
    # the first failing unit's error is the first raised, as in-process
    for future in futures:
        yield future.result()


@contextmanager
def _worker_pool(workers: int) -> Iterator[ProcessPoolExecutor]:
    # spawn, not fork: a forked child of a process that has used torch's or
    # OpenMP's thread pools can hang
    context = multiprocessing.get_context("spawn")
    records = context.Queue()
    numbers = context.Value("i", 0)
    listener = QueueListener(records, _ToSameNamedLogger())
    listener.start()
    start = time.perf_counter()
    pool = ProcessPoolExecutor(
        workers,
        mp_context=context,
        initializer=_start_worker,
        initargs=(records, numbers, logging.getLogger().getEffectiveLevel()),
    )
    log.info("%d worker processes (spawn), one thread each", workers)
    try:
        yield pool
    finally:
        # an error leaves the queued units cancelled; the running ones finish
        pool.shutdown(wait=True, cancel_futures=True)
        listener.stop()  # after the workers have exited: every record of theirs is in
        records.close()
        log.info("worker processes stopped after %.1f s", time.perf_counter() - start)


@contextmanager
def _main_script_hidden() -> Iterator[None]:
    """Spawned workers would re-run this process's main script to find what it
    defines (for a Snakemake rule, its top level: the whole job again). The
    units' functions live in importable modules, so the workers are told of no
    main script while they start."""
    main = sys.modules["__main__"]
    saved = {name: main.__dict__[name] for name in ("__file__", "__spec__") if name in main.__dict__}
    main.__dict__.pop("__file__", None)
    main.__spec__ = None
    try:
        yield
    finally:
        main.__dict__.pop("__spec__", None)
        main.__dict__.update(saved)


def _start_worker(records: Any, numbers: Any, level: int) -> None:
    """Each worker: one thread, its log records sent to the job's process."""
    for name in ONE_THREAD_ENV:
        os.environ[name] = "1"
    with numbers.get_lock():
        numbers.value += 1
        number = numbers.value
    handler = QueueHandler(records)
    handler.setFormatter(logging.Formatter(f"worker {number}: %(message)s"))
    logging.basicConfig(level=level, handlers=[handler], force=True)
    logging.captureWarnings(True)


class _ToSameNamedLogger(logging.Handler):
    """Hands a worker's record to this process's logger of the same name, so it
    goes where that logger's records go (the rule's log file, stderr)."""

    def emit(self, record: logging.LogRecord) -> None:
        logging.getLogger(record.name).handle(record)
