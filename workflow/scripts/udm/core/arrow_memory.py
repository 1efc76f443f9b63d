"""Arrow's memory pool for the pipeline's jobs.

pyarrow's default pool (mimalloc, in the Linux wheels) hands freed pages back to
the system eagerly.  Jobs that build and drop multi-million-row string columns
(the predictions, the evaluation) then spend much of that work faulting pages
in again; jemalloc keeps freed memory for reuse (docs/performance.md,
"Classifiers").  The values are the same with either pool.
"""

from __future__ import annotations

import os


def use_retaining_pool() -> str:
    """Make jemalloc the process's Arrow pool, unless the user chose one with
    ARROW_DEFAULT_MEMORY_POOL or pyarrow was built without it; returns the
    pool in use."""
    import pyarrow as pa

    if "ARROW_DEFAULT_MEMORY_POOL" not in os.environ:
        try:
            pa.set_memory_pool(pa.jemalloc_memory_pool())
        except NotImplementedError:  # a pyarrow without jemalloc keeps its default
            pass
    return pa.default_memory_pool().backend_name
