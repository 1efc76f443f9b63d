"""Shards of a dataset's images: contiguous runs of the images table's rows
(sorted by image_id), each extracted by its own job and merged in order.

A shard is named by its rows, ``<start>-<stop>`` (rows start .. stop-1) or
``<start>-end`` for the last, which takes every row from `start` on: the DAG is
built before the images table exists, from an upper bound of its length, so
the last shard takes whatever the bound missed and a shard past the table's end
is empty. The names carry the rows, so a new shard size makes new files and
never reuses a shard of other rows. Light on purpose: the DAG parse uses it.
"""

from __future__ import annotations

import re

_NAME = re.compile(r"^(?P<start>[0-9]+)-(?P<stop>[0-9]+|end)$")
# the wildcard constraint of a shard name
SHARD_PATTERN = r"[0-9]+-([0-9]+|end)"


def shard_size(shard_images: int, batch: int = 1) -> int:
    """`shard_images` rounded up to a whole number of batches: a CNN shard then
    holds the batches one job over every image would hold, image for image."""
    return -(-int(shard_images) // batch) * batch


def shard_names(n_images: int, size: int) -> list[str]:
    """The shards of at most `n_images` rows, `size` each (at least one)."""
    starts = list(range(0, max(int(n_images), 1), int(size)))
    return [f"{a}-{b}" for a, b in zip(starts, starts[1:])] + [f"{starts[-1]}-end"]


def shard_rows(name: str) -> slice:
    """The rows of the sorted images table a shard takes."""
    m = _NAME.match(name)
    if m is None:
        raise ValueError(f"not a shard name: {name!r} (expected <start>-<stop> or <start>-end)")
    stop = None if m["stop"] == "end" else int(m["stop"])
    return slice(int(m["start"]), stop)
