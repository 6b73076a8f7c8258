"""Where the compiled kernels' cache lives: a per-user folder, never inside the package.

numba's default (`cache=True`) writes `*.nbi`/`*.nbc` files into `__pycache__/` beside the
source. In an installed package that is wrong twice: a read-only install cannot be written,
and a later `pip install -e` leaves those folders behind, where the leftover
`site-packages/erg_drake/` then imports as a namespace package ahead of the editable one.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path


def user_cache_dir() -> Path:
    """`$XDG_CACHE_HOME/erg_drake` (default `~/.cache/erg_drake`)."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "erg_drake"


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
        return True
    except OSError:
        return False


def numba_cache_dir() -> Path:
    """`NUMBA_CACHE_DIR` when the user set one; else the user cache folder, or (unwritable
    home) a per-user folder in the temporary directory."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    folder = user_cache_dir() / "numba"
    if _writable(folder):
        return folder
    uid = os.getuid() if hasattr(os, "getuid") else os.getpid()
    return Path(tempfile.gettempdir()) / f"erg_drake-{uid}" / "numba"


def configure_numba_cache() -> Path:
    """Points numba's cache at `numba_cache_dir()`; works before and after numba's import
    (its cache locator reads `numba.core.config.CACHE_DIR` when a kernel is compiled)."""
    folder = numba_cache_dir()
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    config = sys.modules.get("numba.core.config")
    if config is not None:
        config.CACHE_DIR = str(folder)
    return folder
