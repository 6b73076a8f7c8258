"""Where the compiled kernels' cache lives: a per-user folder, never inside the package.

numba's default (`cache=True`) writes `*.nbi`/`*.nbc` files into `__pycache__/` beside the
source. In an installed package that is wrong twice: a read-only install cannot be written,
and a later `pip install -e` leaves those folders behind, where the leftover
`site-packages/erg_drake/` then imports as a namespace package ahead of the editable one.

The folder is one per version of the package's sources (`sources_fingerprint`): numba checks
only the timestamp of the file that defines a kernel, so a kernel that calls one from another
file (the DSM's margins call the capsule distances) would otherwise keep running the old
callee's code after that file changed.
"""

from __future__ import annotations

import functools
import hashlib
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


@functools.cache
def sources_fingerprint() -> str:
    """A digest of every Python source of the package (names and contents)."""
    package = Path(__file__).resolve().parent
    digest = hashlib.sha1()
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def numba_cache_dir() -> Path:
    """`NUMBA_CACHE_DIR` when the user set one; else, per `sources_fingerprint`, a folder in
    the user cache folder, or (unwritable home) in a per-user temporary folder."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    folder = user_cache_dir() / "numba" / sources_fingerprint()
    if _writable(folder):
        return folder
    uid = os.getuid() if hasattr(os, "getuid") else os.getpid()
    return Path(tempfile.gettempdir()) / f"erg_drake-{uid}" / "numba" / sources_fingerprint()


KEEP_DAYS = 30  # other versions' cache folders unused this long are removed


def prune_other_versions(folder: Path, keep_days: float = KEEP_DAYS) -> None:
    """Removes the sibling cache folders of other source versions not used for `keep_days`
    (configure_numba_cache touches its version's folder at every import; best effort)."""
    import shutil
    import time

    if not folder.parent.is_dir():
        return
    cutoff = time.time() - keep_days * 86400
    for other in folder.parent.iterdir():
        try:
            if other != folder and other.is_dir() and other.stat().st_mtime < cutoff:
                shutil.rmtree(other, ignore_errors=True)
        except OSError:
            pass


def configure_numba_cache() -> Path:
    """Points numba's cache at `numba_cache_dir()`; works before and after numba's import
    (its cache locator reads `numba.core.config.CACHE_DIR` when a kernel is compiled)."""
    user_set = bool(os.environ.get("NUMBA_CACHE_DIR"))
    folder = numba_cache_dir()
    if not user_set:
        try:
            os.utime(folder)  # this version's folder is in use
        except OSError:
            pass
        prune_other_versions(folder)
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    config = sys.modules.get("numba.core.config")
    if config is not None:
        config.CACHE_DIR = str(folder)
    return folder
