"""Sweeps on real Dask clusters: a local one, a scheduler and worker started as separate
processes, and a sweep killed with SIGKILL and resumed. All traffic stays on 127.0.0.1."""

import contextlib
import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

from erg_drake.scenario.load import load_scenario
from erg_drake.sweep.cases import Sweep
from erg_drake.sweep.journal import JOURNAL, Journal, read_results
from erg_drake.sweep.runner import run_sweep
from erg_drake.sweep.worker import TIMING_COLUMNS

DATA = Path(__file__).parent / "data" / "sweep"
GRID = DATA / "exp3_grid_short.yaml"        # 4 runs of 1 s
RANDOM = DATA / "static_short.yaml"         # 16 runs of 1.5 s
SWEEP_COMMAND = [sys.executable, "-m", "erg_drake.sweep"]
TIMEOUT = 240  # [s] bound of every subprocess and wait


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(condition, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return
        time.sleep(0.05)
    raise TimeoutError(f"timed out after {timeout} s waiting for {what}")


def accepts(port) -> bool:
    with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), timeout=0.5):
        return True
    return False


def stop(process: subprocess.Popen) -> None:
    """Ends a process we started, its own process group, and any child left over."""
    try:
        children = psutil.Process(process.pid).children(recursive=True)
    except psutil.NoSuchProcess:
        children = []
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGTERM)
    try:
        process.wait(timeout=15)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        process.wait(timeout=15)
    _, alive = psutil.wait_procs(children, timeout=15)
    for child in alive:
        with contextlib.suppress(psutil.NoSuchProcess):
            child.kill()


def case_columns(row):
    return {k: v for k, v in row.items() if k not in TIMING_COLUMNS}


def assert_same_rows(a, b):
    assert [r["id"] for r in a] == [r["id"] for r in b]
    for x, y in zip(a, b):
        x, y = case_columns(x), case_columns(y)
        assert x.keys() == y.keys()
        for key in x:
            if isinstance(x[key], float) and not isinstance(x[key], bool):
                assert x[key] == pytest.approx(y[key], rel=1e-9, abs=1e-12, nan_ok=True) or (
                    math.isinf(x[key]) and x[key] == y[key]), key
            else:
                assert x[key] == y[key], key


@pytest.mark.slow
def test_static_safety_slice_on_two_local_workers_violates_nothing(tmp_path):
    rows = run_sweep("static_safety", tmp_path, workers=2, limit=20, progress=False,
                     save_logs_for=(1, "torque_usage"))
    expected = [c.run_id for c in Sweep("static_safety").cases(limit=20)]
    assert [r["id"] for r in rows] == expected
    failures = [(r["id"], r.get("error")) for r in rows if r["status"] != "ok"]
    assert failures == []
    assert [(r["id"], r["violations"]) for r in rows if r["violation_count"]] == []
    assert max(r["violation_depth"] for r in rows) == 0.0
    assert len({r["worker"] for r in rows}) == 2
    table = (tmp_path / "results.csv").read_text().splitlines()
    assert len(table) == 21 and table[0].startswith("id,case,name,random.seed,status")
    # The worst run by torque usage, re-run with its log and recording.
    worst = max(rows, key=lambda r: r["torque_usage"])["id"]
    log = np.load(tmp_path / "runs" / f"{worst}.npz")
    assert np.max(np.abs(log["tau"]) / [87, 87, 87, 87, 12, 12, 12]) == pytest.approx(
        max(r["torque_usage"] for r in rows), rel=1e-9)
    assert (tmp_path / "runs" / f"{worst}.html").stat().st_size > 100_000
    load_scenario(tmp_path / "runs" / f"{worst}.yaml")


@pytest.fixture
def scheduler(tmp_path):
    """A `dask scheduler` and one single-threaded `dask worker`, as processes of their own."""
    port = free_port()
    logs = tmp_path / "dask_logs"
    logs.mkdir()
    processes = []
    try:
        processes.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
             "--port", str(port), "--no-dashboard", "--dashboard-address", "127.0.0.1:0"],
            stdout=open(logs / "scheduler.out", "w"), stderr=subprocess.STDOUT,
            start_new_session=True, cwd=tmp_path))
        wait_until(lambda: accepts(port), 60, "the scheduler")
        processes.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", f"tcp://127.0.0.1:{port}",
             "--nthreads", "1", "--nworkers", "1", "--no-dashboard", "--host", "127.0.0.1"],
            stdout=open(logs / "worker.out", "w"), stderr=subprocess.STDOUT,
            start_new_session=True, cwd=tmp_path))
        yield f"tcp://127.0.0.1:{port}"
    finally:
        for process in reversed(processes):
            stop(process)


@pytest.mark.slow
def test_sweep_through_an_external_scheduler_gives_the_local_rows(tmp_path, scheduler):
    remote = tmp_path / "remote"
    done = subprocess.run(SWEEP_COMMAND + [str(GRID), "--out", str(remote), "--scheduler", scheduler,
                                           "--no-progress"],
                          capture_output=True, text=True, timeout=TIMEOUT, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "4 runs" in done.stdout
    local = run_sweep(GRID, tmp_path / "local", workers=1, progress=False)
    remote_rows = read_results(remote)
    assert len(remote_rows) == 4 and all(r["status"] == "ok" for r in remote_rows)
    assert_same_rows(local, remote_rows)


@pytest.mark.slow
def test_killed_sweep_resumes_with_every_run_exactly_once(tmp_path):
    out = tmp_path / "out"
    journal = out / JOURNAL
    command = SWEEP_COMMAND + [str(RANDOM), "--out", str(out), "--workers", "1", "--no-progress"]
    expected = [c.run_id for c in Sweep(RANDOM).cases()]
    sweep = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True, cwd=tmp_path)
    try:
        wait_until(lambda: journal.exists() and journal.read_bytes().count(b"\n") >= 2,
                   TIMEOUT, "two finished runs")
        children = psutil.Process(sweep.pid).children(recursive=True)
        os.killpg(sweep.pid, signal.SIGKILL)
        sweep.wait(timeout=30)
        _, alive = psutil.wait_procs(children, timeout=30)
        assert alive == []
    finally:
        if sweep.poll() is None:
            stop(sweep)
    before = journal.read_bytes()
    kept = before[: before.rfind(b"\n") + 1]
    assert 2 <= kept.count(b"\n") < len(expected), "the sweep was not killed mid-way"

    done = subprocess.run(command, capture_output=True, text=True, timeout=TIMEOUT, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    after = journal.read_bytes()
    assert after.startswith(kept)  # no finished row lost or rewritten
    ids = [row["id"] for row in Journal(journal).read()]
    assert after.count(b"\n") == len(ids)  # no duplicate line
    assert sorted(ids) == sorted(expected) and len(set(ids)) == len(expected)
    assert [r["id"] for r in read_results(out)] == expected

    again = subprocess.run(command, capture_output=True, text=True, timeout=TIMEOUT, cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert journal.read_bytes() == after  # a finished sweep runs nothing


@pytest.mark.slow
def test_timed_out_runs_fail_and_retry_failed_runs_them_again(tmp_path):
    out = tmp_path / "grid"
    rows = run_sweep(GRID, out, workers=2, progress=False, timeout=1e-3)
    assert len(rows) == 4 and all(r["status"] == "failed" for r in rows)
    assert all(r["error"].startswith("WallTimeout: ") and "wall-clock limit of 0.001 s" in r["error"]
               for r in rows)
    again = run_sweep(GRID, out, workers=2, progress=False)  # a plain resume keeps them
    assert all(r["status"] == "failed" for r in again)
    retried = run_sweep(GRID, out, workers=2, progress=False, retry_failed=True)
    assert [r["id"] for r in retried] == [r["id"] for r in rows]
    assert all(r["status"] == "ok" for r in retried)
    assert len((out / JOURNAL).read_text().splitlines()) == 8  # the journal keeps both
