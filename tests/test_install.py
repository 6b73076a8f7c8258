"""The installed package: nothing writes into it (numba's cache lives in the user's cache)."""

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import erg_drake
from erg_drake._cache import numba_cache_dir, sources_fingerprint


def _erg_drake():
    exe = shutil.which("erg-drake")
    return [exe] if exe else [sys.executable, "-m", "erg_drake.cli"]


def test_compiled_kernels_are_cached_in_the_user_cache_not_in_the_package(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path / "cache")  # empty: every kernel compiles and is saved
    start = time.time() - 1.0
    for args in (["run", "pd_steps", "--duration", "0.05", "--log", "r.npz", "--quiet"],
                 ["check", "r.npz"]):
        done = subprocess.run(_erg_drake() + args, cwd=tmp_path, env=env, capture_output=True,
                              text=True)
        assert done.returncode == 0, done.stderr
    package = Path(erg_drake.__file__).resolve().parent
    written = [p for p in package.rglob("*.nb[ic]") if p.stat().st_mtime >= start]
    assert written == [], written
    assert list((tmp_path / "cache" / "erg_drake" / "numba").rglob("*.nbi"))  # it did compile


def test_numba_cache_dir_honours_the_user_setting(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    assert numba_cache_dir() == tmp_path / "mine"
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert numba_cache_dir() == tmp_path / "xdg" / "erg_drake" / "numba" / sources_fingerprint()


def test_the_cache_folder_changes_with_the_sources(monkeypatch, tmp_path):
    """A kernel's cache entry is checked against its own file only; a change anywhere in the
    package must give a fresh folder, so no kernel runs a changed callee's old code."""
    import shutil

    import erg_drake._cache as cache

    copy = tmp_path / "erg_drake"
    shutil.copytree(Path(erg_drake.__file__).resolve().parent, copy,
                    ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(cache, "__file__", str(copy / "_cache.py"))
    cache.sources_fingerprint.cache_clear()
    before = cache.sources_fingerprint()
    geometry = copy / "obstacles" / "geometry.py"
    geometry.write_text(geometry.read_text() + "\n# changed\n")
    cache.sources_fingerprint.cache_clear()
    assert cache.sources_fingerprint() != before
    cache.sources_fingerprint.cache_clear()


def test_old_versions_cache_folders_are_pruned(tmp_path):
    import os
    import time

    from erg_drake._cache import KEEP_DAYS, prune_other_versions

    current, recent, old = (tmp_path / name for name in ("current", "recent", "old"))
    for folder in (current, recent, old):
        folder.mkdir()
        (folder / "kernel.nbi").write_bytes(b"")
    stale = time.time() - (KEEP_DAYS + 1) * 86400
    os.utime(old, (stale, stale))
    os.utime(current, (stale, stale))  # the folder in use is kept whatever its age
    prune_other_versions(current)
    assert current.is_dir() and recent.is_dir() and not old.exists()
