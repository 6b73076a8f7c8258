"""One way to write a file: through a temporary file in the same folder, fsync'ed, renamed.

A reader (or a killed writer) never sees a half-written log, recording or table: the target
is either the old file or the complete new one.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


def atomic_write(path, write, *, text: bool = False) -> int:
    """Calls `write(f)` on a temporary file beside `path`, then renames it to `path`.

    `f` is binary, or UTF-8 text with `text=True`. Returns the new file's size [bytes].
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with (os.fdopen(fd, "w", newline="", encoding="utf-8") if text else os.fdopen(fd, "wb")) as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return path.stat().st_size
