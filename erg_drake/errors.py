"""The one error type for bad input, whatever reads it (scenario, sweep, log, motion files).

`str(error)` is the house one-line message ``file: field: problem`` (``file: problem`` when
no field applies); the CLI prints it after ``error:`` and exits with status 2.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad input: `source` (a file or stream name), `field` (may be empty), `problem`."""

    def __init__(self, source: str, field: str, problem: str):
        self.source, self.field, self.problem = str(source), field, problem
        super().__init__(f"{source}: {field}: {problem}" if field else f"{source}: {problem}")
