"""The error types a user acts on: bad input (naming the file, the place, the
problem) and a full disk (naming the file being written)."""

from __future__ import annotations

import errno
import os


class InputError(ValueError):
    """Bad input data or config, found before expensive work starts.

    The message always reads ``<file>[:<line or row>]: <what is wrong>`` so a user
    can jump straight to the offending place.
    """

    def __init__(self, path: str | os.PathLike | None, problem: str, where: str | int | None = None):
        self.path = None if path is None else str(path)
        self.where = where
        self.problem = problem
        location = self.path or "<config>"
        if where is not None:
            location += f":{where}"
        super().__init__(f"{location}: {problem}")

    def __reduce__(self):
        # rebuilt from its parts (the default passes the message alone to
        # __init__ and fails): an error in a worker process reaches the job as is
        return type(self), (self.path, self.problem, self.where)


class DiskFullError(OSError):
    """No space left on the device while writing `filename` (see
    `udm.core.artifacts.atomic_write`, which removes the partial file)."""

    def __init__(self, path: str | os.PathLike):
        super().__init__(errno.ENOSPC, "No space left on device", str(path))

    def __reduce__(self):
        return type(self), (self.filename,)

    def __str__(self) -> str:
        return f"{self.filename}: No space left on device (nothing half-written was kept; free space and rerun)"


class NotWritableError(OSError):
    """The results folder (or a file in it) cannot be written: read-only, or
    owned by someone else. Names the file and what to do."""

    def __init__(self, path: str | os.PathLike, reason: str = "Permission denied"):
        super().__init__(errno.EACCES, reason, str(path))

    def __str__(self) -> str:
        return (
            f"{self.filename}: cannot write ({self.strerror}): the results folder must be writable "
            "(a read-only copy or mount? run in a writable --directory, or fix its permissions)"
        )

    def __reduce__(self):
        return type(self), (self.filename, self.strerror)


# errno values that mean "this place cannot be written", whatever the disk space
NOT_WRITABLE = (errno.EACCES, errno.EPERM, errno.EROFS)
