"""The one error type for bad user input: it names the file, the place, the problem."""

from __future__ import annotations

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
