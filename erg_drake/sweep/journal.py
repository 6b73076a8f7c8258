"""The sweep journal (results.jsonl, one fsync'ed row per finished run) and its table (results.csv)."""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import typing
from pathlib import Path

from erg_drake.errors import InputError
from erg_drake.files import atomic_write


JOURNAL = "results.jsonl"

TABLE = "results.csv"

META = "sweep.json"

RUNS = "runs"


def _fsync_dir(folder: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


class Journal:
    """Append-only JSON lines, one row per finished run, fsync'ed per row.

    Reading keeps one row per run id: the first, unless it failed and a later row exists
    (a retry)."""

    def __init__(self, path):
        self.path = Path(path)

    def read(self, repair: bool = False) -> list[dict]:
        """The rows, one per run id. A torn last line (a killed writer) is ignored, and
        cut off the file when `repair`."""
        if not self.path.exists():
            return []
        data = self.path.read_bytes()
        rows, seen, good_end, offset = [], {}, 0, 0
        for number, line in enumerate(data.splitlines(keepends=True), start=1):
            end = offset + len(line)
            complete = line.endswith(b"\n")
            try:
                row = json.loads(line) if line.strip() else None
                if row is not None and not isinstance(row, dict):
                    raise ValueError(line)
            except ValueError:
                row = None
                if complete and end < len(data):
                    raise InputError(str(self.path), f"line {number}",
                                        "not a JSON row (the journal is damaged)") from None
            if row is not None and complete:
                position = seen.get(row.get("id"))
                if position is None:
                    seen[row.get("id")] = len(rows)
                    rows.append(row)
                elif rows[position].get("status") != "ok":  # a retry of a failed run
                    rows[position] = row
                good_end = end
            elif not line.strip() and complete:
                good_end = end
            offset = end
        if repair and good_end < len(data):
            with open(self.path, "r+b") as f:
                f.truncate(good_end)
                f.flush()
                os.fsync(f.fileno())
        return rows

    def append(self, row: dict) -> None:
        line = json.dumps(row, allow_nan=True) + "\n"
        new = not self.path.exists()
        with open(self.path, "a", encoding="utf-8") as f:
            f.write(line)
            f.flush()
            os.fsync(f.fileno())
        if new:
            _fsync_dir(self.path.parent)


def read_results(out_dir) -> list[dict]:
    """The rows of a sweep folder, in case order."""
    rows = Journal(Path(out_dir) / JOURNAL).read()
    return sorted(rows, key=lambda r: (r.get("case", math.inf), r.get("id", "")))


def column_names(rows: list[dict]) -> list[str]:
    names = {}
    for row in rows:
        names.update(dict.fromkeys(row))
    return list(names)


def write_table(path, rows: list[dict]) -> None:
    """The rows as CSV (booleans as true/false, missing values empty)."""
    columns = column_names(rows)

    def cell(value):
        if isinstance(value, bool):
            return "true" if value else "false"
        return "" if value is None else value

    def write(f):
        writer = csv.writer(f)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([cell(row.get(c)) for c in columns])

    atomic_write(Path(path), text=True, write=write)


def current_results(out_dir, rows: typing.Optional[list[dict]] = None) -> list[dict]:
    """read_results (or the given rows of it), without rows of cases that are not in the
    sweep's last finished invocation (the journal keeps rows of cases a changed sweep file
    no longer has)."""
    rows = read_results(out_dir) if rows is None else rows
    try:
        ids = json.loads((Path(out_dir) / META).read_text()).get("ids")
    except (OSError, ValueError):
        ids = None
    if ids is None:
        return rows
    keep = set(ids)
    return [r for r in rows if r.get("id") in keep]
