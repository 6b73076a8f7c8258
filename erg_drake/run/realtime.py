"""`erg-drake serve`, `sim-robot` and `people`: one side of the LCM seam at real-time rate,
with its deadline overruns and step jitter measured on the wall clock.

A tick is a step that ends on a multiple of the plant period (1 ms; every side has 1 kHz
events, and LCM arrivals or half-period events add steps between). After each tick the
simulator's monitor records the wall time; the lag of a tick is its wall time minus its
real-time deadline (start + t / rate). An overrun of period P is a step whose lag exceeds
P: 1 ms (the control and status period) and 10 ms (the ERG period). Jitter is the spread
of the wall intervals between consecutive ticks around the period.
"""

from __future__ import annotations

import dataclasses
import gc
import os
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import EventStatus

from erg_drake.files import atomic_write
from erg_drake.run.diagram import obstacle_layout
from erg_drake.run.lcm import build_lcm_diagram
from erg_drake.run.simulate import LOG_CHUNK_SECONDS, run_scenario
from erg_drake.runlog import collect_log, drain_sinks, merge_chunks
from erg_drake.scenario.load import dump_scenario
from erg_drake.schema import Scenario
from erg_drake.station.lcm import deployed

OVERRUN_PERIODS = (0.001, 0.01)  # [s]
WARM_UP = 0.1  # [s] of a direct run before a controller goes live


@dataclass
class Timing:
    """Wall-clock record of a real-time run: per tick, sim time [s] and wall time [s]."""

    sim_t: list = field(default_factory=list)
    wall_t: list = field(default_factory=list)
    rate: float = 1.0

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(self.sim_t), np.asarray(self.wall_t)

    def lags(self) -> np.ndarray:
        """[s] each step's wall time past its real-time deadline (first step = 0)."""
        t, w = self.arrays()
        if not len(t):
            return np.zeros(0)
        return (w - w[0]) - (t - t[0]) / self.rate

    def overruns(self, period: float) -> int:
        return int(np.sum(self.lags() > period))

    def intervals(self) -> np.ndarray:
        """[s] wall time between consecutive steps."""
        return np.diff(self.arrays()[1])

    def summary(self) -> dict[str, float]:
        dt = self.intervals() * 1e3
        lags = self.lags() * 1e3
        if not len(dt):
            return {}
        out = {"ticks": float(len(dt) + 1), "max_lag_ms": float(lags.max())}
        for p in (50, 90, 99, 99.9):
            out[f"interval_p{p:g}_ms"] = float(np.percentile(dt, p))
        out["interval_max_ms"] = float(dt.max())
        for period in OVERRUN_PERIODS:
            out[f"overruns_{period * 1e3:g}ms"] = float(self.overruns(period))
        return out


def tick_monitor(timing: Timing, period: float):
    """A Simulator monitor recording the wall time of the steps that end on a multiple of
    `period` (the 1 kHz ticks; LCM arrivals and half-period events add other steps)."""

    def monitor(context):
        ticks = context.get_time() / period
        if abs(ticks - round(ticks)) < 1e-6:
            timing.sim_t.append(context.get_time())
            timing.wall_t.append(time.perf_counter())
        return EventStatus.Succeeded()

    return monitor


def start_paced(simulator: Simulator, rate: float, period: float) -> Timing:
    """Initializes `simulator` paced at `rate` × real time, its ticks timed from now."""
    simulator.set_target_realtime_rate(rate)
    timing = Timing(rate=rate)
    simulator.set_monitor(tick_monitor(timing, period))
    simulator.Initialize()
    # Real-time pacing (and the lags) count from here, not from before Initialize's work.
    simulator.ResetStatistics()
    timing.sim_t.append(simulator.get_context().get_time())
    timing.wall_t.append(time.perf_counter())
    return timing


def realtime_scheduling(priority: int | None, stream) -> str:
    """SCHED_FIFO at `priority` for this process (a lab PC's real-time loop; None: the
    normal scheduler): what was set, for the log."""
    if priority is None:
        return "normal"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(priority)))
    except (AttributeError, OSError, ValueError) as e:
        print(f"warning: SCHED_FIFO {priority} not set ({e}); the normal scheduler runs this",
              file=stream)
        return "normal"
    return f"SCHED_FIFO {int(priority)}"


def run_realtime(scenario: Scenario, sides, *, url: str, duration: float | None = None,
                 rate: float = 1.0, log: str | Path | None = None, stream=None,
                 clock: str = "wall", priority: int | None = None) -> tuple[dict, Timing]:
    """Runs `sides` of the scenario (erg_drake.run.lcm.SIDES) on `url` at `rate`
    × real time for `duration` (default the scenario's; Ctrl-C stops early, cleanly), with
    message utimes on the wall clock (`clock`), at real-time `priority` if given.

    Python's collector is kept off the loop: everything allocated by the set-up is frozen
    out of its reach and the collection thresholds are raised (a full collection of a
    Drake process stalled it by milliseconds). Loggers are drained every LOG_CHUNK_SECONDS.
    Returns the loggers' samples {name: (t, data)} and the Timing; with `log`, writes them:
    with the robot side, a run log (erg_drake.runlog, that `erg-drake check` reads) with
    the timing beside it; else the samples, the timing and the scenario.
    """
    stream = sys.stderr if stream is None else stream
    duration = scenario.duration if duration is None else duration
    scenario = deployed(scenario)
    if "controller" in sides:
        # Compile and warm every kernel first (numba, numpy, the IK): a controller's first
        # ticks would otherwise miss their deadlines by tens of ms and trip the robot.
        run_scenario(dataclasses.replace(scenario, duration=WARM_UP), quiet=True)
    diagram = build_lcm_diagram(scenario, DrakeLcm(url), sides=sides, clock=clock)
    simulator = Simulator(diagram)
    scheduling = realtime_scheduling(priority, stream)
    gc.collect()
    gc.freeze()
    thresholds = gc.get_threshold()
    gc.set_threshold(100_000, 50, 1000)
    timing = start_paced(simulator, rate, scenario.plant.time_step)
    chunks = []
    try:
        t = 0.0
        while t < duration - 1e-12:
            t = min(t + LOG_CHUNK_SECONDS, duration)
            simulator.AdvanceTo(t)
            if t < duration - 1e-12:
                chunks.append(drain_sinks(diagram, simulator.get_context()))
                if log is not None and "robot" not in sides:  # a killed process leaves these
                    _write_samples(Path(f"{log}.parts") / f"chunk_{len(chunks):05d}.npz",
                                   chunks[-1])
    except KeyboardInterrupt:
        print(f"stopped at {simulator.get_context().get_time():.3f} s", file=stream)
    finally:
        gc.set_threshold(*thresholds)
        gc.unfreeze()
    context = simulator.get_context()
    diagram.ForcedPublish(context)
    chunks.append(drain_sinks(diagram, context))
    sinks = merge_chunks(chunks)
    if log is not None:
        sim_t, wall_t = timing.arrays()
        record = {"sides": np.array(sorted(sides)), "lcm_url": np.array(url),
                  "scheduling": np.array(scheduling),
                  "timing_sim_t": sim_t, "timing_wall_t": wall_t - (wall_t[0] if len(wall_t) else 0)}
        if "robot" in sides:
            record.update(collect_log(sinks, scenario, obstacle_layout(diagram)))
        else:
            record["scenario_yaml"] = np.array(dump_scenario(scenario))
            for name, (t, x) in sinks.items():
                record[f"{name}_t"], record[name] = t, x
        atomic_write(Path(log), lambda f: np.savez_compressed(f, **record))
        shutil.rmtree(Path(f"{log}.parts"), ignore_errors=True)
    return sinks, timing


def _write_samples(path: Path, chunk: dict) -> None:
    """One drained chunk of a side without the robot, {name_t, name} arrays
    (`samples_of_killed_run` reads them back)."""
    arrays = {}
    for name, (t, x) in chunk.items():
        arrays[f"{name}_t"], arrays[name] = t, x
    atomic_write(path, lambda f: np.savez(f, **arrays))


def samples_of_killed_run(log) -> dict[str, np.ndarray] | None:
    """The samples a side without the robot wrote before it was killed (LOG.parts/), merged
    ({name_t, name} as its log would hold them, no timing), or None."""
    parts = sorted(Path(f"{log}.parts").glob("chunk_*.npz"))
    if not parts:
        return None
    chunks = []
    for path in parts:
        with np.load(path) as data:
            chunks.append({k[:-2]: (data[k], data[k[:-2]]) for k in data.files if k.endswith("_t")})
    out = {}
    for name, (t, x) in merge_chunks(chunks).items():
        out[f"{name}_t"], out[name] = t, x
    return out


def print_timing(label: str, timing: Timing, stream=None) -> None:
    stream = sys.stdout if stream is None else stream
    s = timing.summary()
    if not s:
        print(f"{label}: no ticks", file=stream)
        return
    print(f"{label}: {s['ticks']:.0f} ticks; tick interval p50 {s['interval_p50_ms']:.3f} ms, "
          f"p90 {s['interval_p90_ms']:.3f}, p99 {s['interval_p99_ms']:.3f}, "
          f"p99.9 {s['interval_p99.9_ms']:.3f}, max {s['interval_max_ms']:.3f} ms; "
          f"overruns > 1 ms: {s['overruns_1ms']:.0f}, > 10 ms: {s['overruns_10ms']:.0f} "
          f"(largest lag {s['max_lag_ms']:.2f} ms)", file=stream)
