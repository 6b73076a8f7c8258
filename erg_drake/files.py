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


def _nearest_existing(path: Path) -> Path:
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _try_write(folder: Path, path: Path, option: str) -> None:
    """A file made and removed in `folder` (os.access says yes to root on a read-only
    file system)."""
    from erg_drake.errors import InputError
    try:
        fd, tmp = tempfile.mkstemp(prefix=".erg_drake_write_test.", dir=folder)
        os.close(fd)
        os.unlink(tmp)
    except OSError as e:
        raise InputError(str(path), option, f"cannot write in {folder} ({e.strerror})") from None


def check_output_file(path, option: str) -> None:
    """Before a run: `path` can be written by atomic_write (not a folder; its folder exists
    or can be made, and is writable). InputError (path, option, problem) otherwise."""
    from erg_drake.errors import InputError
    if path is None:
        return
    path = Path(path)
    if path.is_dir():
        raise InputError(str(path), option, "is a folder, not a file name")
    base = _nearest_existing(path.parent.absolute())
    if not base.is_dir():
        raise InputError(str(path), option, f"{base} is a file, not a folder")
    _try_write(base, path, option)


def check_output_dir(path, option: str) -> None:
    """Before a run: `path` is a folder, or can be made, and is writable. InputError."""
    from erg_drake.errors import InputError
    if path is None:
        return
    path = Path(path)
    base = _nearest_existing(path.absolute())
    if not base.is_dir():
        raise InputError(str(path), option, f"{base} is a file, not a folder")
    _try_write(base, path, option)
