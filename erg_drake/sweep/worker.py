"""One sweep run in a worker process: the case's scenario text in, one flat row of metrics out."""

from __future__ import annotations

import io
import logging
import math
import os
import socket
import tempfile
import time
import traceback
import typing
from pathlib import Path

import numpy as np

from erg_drake.judge.metrics import braking_metrics, promised_depths, run_metrics
from erg_drake.judge.promises import promise_columns
from erg_drake.scenario.load import load_scenario_text, scenario_from_log
from erg_drake.run.simulate import run_scenario


# Row columns that depend on the machine and its load, not on the case.
TIMING_COLUMNS = ("wall_time_s", "realtime_factor", "erg_compute_median_s",
                  "erg_compute_p99_s", "worker", "warm")


def error_summary(error: BaseException) -> str:
    """One line: exception type, first line of its message, innermost frame."""
    message = str(error).strip().splitlines()
    text = f"{type(error).__name__}: {message[0] if message else ''}".rstrip(": ")
    frames = traceback.extract_tb(error.__traceback__)
    if frames:
        frame = frames[-1]
        text += f" (at {Path(frame.filename).name}:{frame.lineno} in {frame.name})"
    return text


def violation_depth(metrics: dict) -> float:
    """The largest amount by which a usage ratio exceeds 1 or a margin/clearance is < 0.

    Zero when nothing is violated; mixed units (ratio, rad, m) as run_metrics reports them.
    The controller's own body clearances (model_*) are not the judge's and do not count.
    """
    excess = [metrics[k] - 1.0 for k in metrics if k.endswith("_usage")]
    excess += [-metrics[k] for k in metrics
               if k.endswith(("_margin", "_clearance")) and not k.startswith("model_")]
    return max([0.0] + [float(x) for x in excess if math.isfinite(x)])


def _constraint_of(column: str) -> str:
    """run_metrics column -> constraint name (torque_usage -> torque, wall_clearance -> wall)."""
    for suffix in ("_usage", "_margin", "_clearance"):
        if column.endswith(suffix):
            return column[: -len(suffix)]
    return ""


def metrics_row(log: dict) -> dict:
    """run_metrics flattened into row columns, plus violation depth and ERG compute time."""

    metrics = run_metrics(log)
    violations = metrics.pop("violations")
    row = {k: v if isinstance(v, str) else float(v) for k, v in metrics.items()}
    row["violations"] = ";".join(violations)
    row["violation_count"] = len(violations)
    row["violation_depth"] = violation_depth(row)
    # The same over the constraints the controller promises (what a robustness table counts).
    scenario = scenario_from_log(log)
    depths = promised_depths({**metrics, "violations": violations}, scenario)
    promised = [c for c, depth in depths.items() if depth > 0]
    row["enforced_violations"] = ";".join(promised)
    row["enforced_violation_count"] = len(promised)
    row["enforced_violation_depth"] = max([0.0] + [d for d in depths.values() if math.isfinite(d)])
    usage = [row[k] for k in row if k.endswith("_usage") and _constraint_of(k) in depths]
    row["enforced_usage"] = max(usage) if usage else math.nan
    row.update(promise_columns({**metrics, "violations": violations}, scenario))
    if "braking_diagnostics" in log:  # Joseph et al.'s promises, as braking_* columns

        row.update({f"braking_{k}": float(v) for k, v in braking_metrics(log).items()})
    compute = np.asarray(log.get("erg_compute_s", []), float)[1:]
    row["erg_compute_median_s"] = float(np.median(compute)) if compute.size else math.nan
    row["erg_compute_p99_s"] = float(np.percentile(compute, 99)) if compute.size else math.nan
    return row


_RUNS_IN_PROCESS = [0]


def _worker_name() -> str:

    return f"{socket.gethostname()}:{os.getpid()}"


def run_case(text: str, run_id: str, timeout: typing.Optional[float] = None) -> dict:
    """Builds and runs one resolved scenario; never raises: failures (a wall-clock
    `timeout` [s] too) become a row."""

    logging.getLogger("drake").setLevel(logging.WARNING)
    warm = _RUNS_IN_PROCESS[0] > 0
    _RUNS_IN_PROCESS[0] += 1
    start = time.perf_counter()
    try:
        # Warnings (references out of range or reach) stay in the log, not on the sweep's
        # stderr: thousands of runs would bury the sweep's own messages.
        result = run_scenario(load_scenario_text(text, source=run_id), quiet=True,
                              wall_timeout=timeout, stream=io.StringIO())
        measured = {"sim_time_s": result.sim_time_s, "realtime_factor": result.realtime_factor,
                    **metrics_row(result.log)}
        status, error = "ok", ""
    except Exception as e:
        measured, status, error = {}, "failed", error_summary(e)
    return {"status": status, "error": error, "wall_time_s": time.perf_counter() - start,
            **measured, "worker": _worker_name(), "warm": warm}


def rerun_case(text: str, run_id: str, html: bool = True) -> dict:
    """Runs a case again with logging on: its log, metrics and HTML recording (bytes)."""

    logging.getLogger("drake").setLevel(logging.WARNING)
    scenario = load_scenario_text(text, source=run_id)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"{run_id}.html" if html else None
        result = run_scenario(scenario, quiet=True, html=path)
        recording = path.read_bytes() if html else None
    return {"log": result.log, "html": recording, "metrics": metrics_row(result.log)}
