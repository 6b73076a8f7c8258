"""The headless simulation loop: a scenario's diagram simulated to its duration, its loggers
drained in chunks, the run log and the Meshcat recording written only on success.
"""

from __future__ import annotations

import logging
import math
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import EventStatus

from erg_drake import names
from erg_drake.files import atomic_write
from erg_drake.model.body import paper_body
from erg_drake.model.chain import ChainModel, trajectory_points
from erg_drake.model.robot import NUM_JOINTS, arm_limits, first_outside_range, make_panda_plant
from erg_drake.run.diagram import build_diagram, obstacle_layout
from erg_drake.run.lcm import build_lcm_diagram
from erg_drake.run.live import STOP_BUTTON, StopWatch
from erg_drake.runlog import (collect_log, drain_sinks, merge_chunks, read_chunks, save_log,
                              truncate_sinks, write_chunk)
from erg_drake.schema import Scenario
from erg_drake.station.lcm import deployed

LOG_CHUNK_SECONDS = 5.0  # [s] of simulated time between drains of the loggers
PROGRESS_MIN_DURATION = 3.0  # [s] of simulated time before a progress line is shown


class ReflexError(RuntimeError):
    """The simulated robot stopped as the real one would: a hardware limit was exceeded."""


class WallTimeout(RuntimeError):
    """A run took longer than its wall-clock limit (checked between simulation chunks)."""


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a run with a log path: the simulated part was written to `log_path`."""

    def __init__(self, sim_time: float, log_path: Path):
        super().__init__(f"interrupted at t = {sim_time:.3f} s")
        self.sim_time = sim_time
        self.log_path = log_path


def recording_meshcat() -> Meshcat:
    """A Meshcat used only to record a headless run: its "listening at URL" line is not
    printed, since nobody is meant to open a page that vanishes with the run."""
    drake_logger = logging.getLogger("drake")
    level = drake_logger.level
    drake_logger.setLevel(logging.WARNING)
    try:
        return Meshcat()
    finally:
        drake_logger.setLevel(level)


def _first_of(monitors):
    """One Simulator monitor running `monitors` in order; the first that does not succeed
    (or do nothing) decides."""

    def monitor(context):
        for m in monitors:
            status = m(context)
            if status.severity() not in (EventStatus.Severity.kDidNothing,
                                         EventStatus.Severity.kSucceeded):
                return status
        return EventStatus.DidNothing()

    return monitor


def reflex_monitor(diagram, trips: list):
    """A Simulator monitor that ends the run at the first limit a Franka would refuse."""
    limits = arm_limits()
    chain = ChainModel.from_body(make_panda_plant(), paper_body())  # its last point: the flange
    state_port = diagram.GetOutputPort(names.STATE_PORT)
    actuation_port = diagram.GetOutputPort(names.ACTUATION_PORT)

    def monitor(context):
        x = state_port.Eval(context)
        tau = actuation_port.Eval(context)
        v = x[NUM_JOINTS:]
        _, ee = trajectory_points(chain, x[None, :NUM_JOINTS], v[None])
        checks = [("torque", np.abs(tau), limits.tau_max, "N·m"),
                  ("speed", np.abs(v), limits.qd_max, "rad/s")]
        for what, values, bound, unit in checks:
            over = values > bound
            if np.any(over):
                j = int(np.argmax(values / bound))
                trips.append(f"reflex at t = {context.get_time():.3f} s: joint {j + 1} {what} "
                             f"{values[j]:.4g} {unit} exceeds {bound[j]:.4g} {unit}")
                return EventStatus.ReachedTermination(diagram, trips[-1])
        for k, (name, bound, unit) in enumerate((("linear", limits.ee_linear_speed, "m/s"),
                                                 ("angular", limits.ee_angular_speed, "rad/s"))):
            if ee[0, k] > bound:
                trips.append(f"reflex at t = {context.get_time():.3f} s: end-effector {name} speed "
                             f"{ee[0, k]:.4g} {unit} exceeds {bound:.4g} {unit}")
                return EventStatus.ReachedTermination(diagram, trips[-1])
        return EventStatus.DidNothing()

    return monitor


@dataclass
class RunResult:
    log: dict[str, np.ndarray]
    wall_time_s: float
    sim_time_s: float
    html_path: Path | None = None
    log_path: Path | None = None
    html_bytes: int = 0
    extra: dict = field(default_factory=dict)
    # Simulator.Initialize() [s]: initialization events (the governor loads its compiled
    # kernels there, erg_drake.erg.systems); not in wall_time_s.
    startup_s: float = 0.0

    @property
    def realtime_factor(self) -> float:
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else float("inf")


def save_recording(meshcat: Meshcat, visualizer, path: str | Path) -> int:
    """Ends `visualizer`'s recording (a MeshcatVisualizer on `meshcat`, StartRecording()
    called before the simulation), publishes it as Meshcat's animation and writes the
    page, animation included, as one self-contained HTML file (atomically: a half-written
    file is never left). Returns its size [bytes]. This is `erg-drake run --html`; a
    diagram built by hand records the same way."""
    visualizer.StopRecording()
    visualizer.PublishRecording()
    text = meshcat.StaticHtml().encode()
    return atomic_write(Path(path), lambda f: f.write(text))


def reference_warnings(scenario: Scenario, log) -> list[str]:
    """A payload the paper body leaves out (with obstacles); joint references outside the
    joint range (a governor keeps the arm within it, short
    of them: a warning, not an error — an inadmissible reference is what a governor is
    for) and pose references the IK could not attain (out of reach), one line each:
    "scenario: field: out of reach from t0 to t1 s (closest x m, y rad away) ..."."""
    out = []
    robot = scenario.robot
    has_obstacles = any([scenario.obstacles.walls, scenario.obstacles.spheres,
                         scenario.obstacles.cylinders, scenario.humans])
    # The paper's own experiments carry a 6 cm flange mass and their `check` rows say the
    # hulls are reported; a hand (fingers 10 cm past the flange) gets a line of its own.
    if robot.body == "paper" and robot.payload.startswith("franka_hand") and has_obstacles:
        out.append(f"{scenario.name}: robot.body: the paper chain ends at the flange, so the "
                   f"payload ({robot.payload}) is not kept off obstacles: `check` reports its "
                   f"clearance, nothing promises it (robot.body franka keeps it)")
    limits = arm_limits()
    for i, ref in enumerate(scenario.references):
        if ref.q is None:
            continue
        q = np.asarray(ref.q, float)
        j = first_outside_range(q, limits)
        if j is not None:
            out.append(f"{scenario.name}: references[{i}].q: joint {j + 1} = {q[j]:.4g} rad is "
                       f"outside the joint range [{limits.q_min[j]:.4g}, {limits.q_max[j]:.4g}]; "
                       f"the controller holds the arm within it, short of the reference")
    if "ik_diagnostics" not in log:
        return out
    columns = [str(n) for n in log["ik_diagnostic_names"]]
    diag, t = log["ik_diagnostics"], log["ik_t"]
    # The sample at t = 0 is the IK's initial state, logged before its first solve.
    unreachable = (diag[:, columns.index("reachable")] < 0.5) & (t > 0)
    if scenario.plate is not None:
        fields = [("plate", 0.0, np.inf)]
    else:
        starts = [ref.t for ref in scenario.references]
        fields = [(f"references[{i}].pose", start, starts[i + 1] if i + 1 < len(starts) else np.inf)
                  for i, start in enumerate(starts)]
    for name, start, end in fields:
        # IK ticks that solved this reference (a tick at t solves the pose in force at t).
        ticks = unreachable & (t >= start - 1e-9) & (t < end - 1e-9)
        if not np.any(ticks):
            continue
        position = diag[ticks, columns.index("position_error")]
        angle = diag[ticks, columns.index("orientation_error")]
        out.append(f"{scenario.name}: {name}: out of reach from t = {t[ticks][0]:.2f} s to "
                   f"{t[ticks][-1]:.2f} s (the nearest reachable pose is up to {position.max():.3f} m "
                   f"and {angle.max():.3f} rad away); the robot follows that pose")
    return out


def run_scenario(
    scenario: Scenario,
    *,
    duration: float | None = None,
    html: str | Path | None = None,
    log: str | Path | None = None,
    quiet: bool = False,
    stream: TextIO | None = None,
    wall_timeout: float | None = None,
    lcm_url: str | None = None,
    live: Meshcat | None = None,
    live_wall_limit: float | None = None,
) -> RunResult:
    """Simulates the scenario; writes the log and the HTML recording only on success.

    With `lcm_url` (e.g. memq://), the controller, the robot and the people are three
    parts of the diagram joined only by LCM messages (erg_drake.run.lcm). With `live` (a
    Meshcat), it runs at real-time rate under the page's controls until Stop or `duration`.

    With `wall_timeout` [s], raises WallTimeout once the simulation has taken longer (it
    is checked after each chunk of at most 5 simulated seconds; nothing is written).
    """
    stream = sys.stderr if stream is None else stream
    if live is not None:  # until Stop (or `duration`), at real-time rate
        duration = math.inf if duration is None else duration
        meshcat = live
        meshcat.AddButton(STOP_BUTTON)
        diagram = build_diagram(scenario, meshcat=meshcat, live=True)
    else:
        duration = scenario.duration if duration is None else duration
        meshcat = recording_meshcat() if html is not None else None
        if lcm_url is None:
            diagram = build_diagram(scenario, meshcat=meshcat)
        else:  # controller, robot and people joined only by LCM messages
            scenario = deployed(scenario)  # the log records the controller as it ran
            diagram = build_lcm_diagram(scenario, DrakeLcm(lcm_url), meshcat=meshcat)
    layout = obstacle_layout(diagram)
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    trips: list[str] = []
    monitors = []
    if scenario.robot.reflex:
        monitors.append(reflex_monitor(diagram, trips))
    stop = None
    if live is not None:
        simulator.set_target_realtime_rate(1.0)
        stop = StopWatch(meshcat=meshcat, wall_limit=live_wall_limit)
        monitors.append(stop.monitor)
    if monitors:
        simulator.set_monitor(_first_of(monitors))
    visualizer = None
    if meshcat is not None and html is not None:
        visualizer = names.find_system(diagram, names.VISUALIZER)
        # Live, the page keeps following the run while it is recorded.
        visualizer.StartRecording(set_transforms_while_recording=live is not None)
    initializing = time.perf_counter()
    if stop is not None:
        stop.started = initializing
    simulator.Initialize()
    start = time.perf_counter()  # the simulation's own wall time starts here
    startup = start - initializing
    show_progress = not quiet and duration >= PROGRESS_MIN_DURATION and live is None
    chunk = 0.1 if live is not None else min(max(duration / 20, 0.1), LOG_CHUNK_SECONDS)
    # Long runs drain their loggers every LOG_CHUNK_SECONDS: with a log path each chunk is
    # written at once to LOG.parts/ (a killed run leaves a readable log, runlog.load_log),
    # and memory stays flat; without one the chunks stay in memory.
    parts = Path(f"{log}.parts") if log is not None else None
    chunks: list = []
    last_drain = 0.0
    t = 0.0
    interrupted = False
    try:
        while t < duration - 1e-12 and not trips:
            t = min(t + chunk, duration)
            simulator.AdvanceTo(t)
            if stop is not None and stop.stopped_by:
                break
            if wall_timeout is not None and time.perf_counter() - start > wall_timeout:
                if parts is not None and parts.exists():
                    shutil.rmtree(parts)
                raise WallTimeout(f"{scenario.name}: stopped at {t:.2f} of {duration:.2f} s simulated, "
                                  f"over the wall-clock limit of {wall_timeout:g} s")
            if t - last_drain >= LOG_CHUNK_SECONDS - 1e-9 and t < duration - 1e-12:
                drained = drain_sinks(diagram, simulator.get_context())
                if parts is None:
                    chunks.append(drained)
                else:
                    write_chunk(parts, drained, scenario, layout)
                last_drain = t
            if show_progress:
                wall = time.perf_counter() - start
                print(f"\r{scenario.name}: simulated {t:6.2f} / {duration:.2f} s "
                      f"(real-time factor {t / wall:5.2f})", end="", file=stream, flush=True)
    except KeyboardInterrupt:
        # Ctrl-C: without a log nothing is written; with one, what was simulated is kept
        # (the loggers hold every sample up to the last completed step).
        if show_progress:
            print(file=stream)  # the message goes on a line of its own
            show_progress = False
        if log is None or live is not None:
            if parts is not None and parts.exists():
                shutil.rmtree(parts)
            raise
        interrupted = True
    wall = time.perf_counter() - start
    if show_progress:
        print(file=stream)
    context = simulator.get_context()
    if not interrupted:  # (an interrupted step may have left the context half-updated)
        diagram.ForcedPublish(context)  # the loggers' sample at t = duration
    chunks.append(drain_sinks(diagram, context))
    sinks = merge_chunks(read_chunks(parts) + chunks if parts is not None else chunks)
    if interrupted:
        sinks = truncate_sinks(sinks)
    result = RunResult(log=collect_log(sinks, scenario, layout), wall_time_s=wall,
                       sim_time_s=context.get_time(), startup_s=startup)
    if stop is not None:
        result.extra["stopped_by"] = stop.stopped_by or "the duration"
    warnings = reference_warnings(scenario, result.log)
    if warnings:
        result.log["warnings"] = np.array(warnings)
        for line in warnings:
            print(f"warning: {line}", file=stream)
    if interrupted:
        result.log["interrupted_at"] = result.log["t"][-1]
    if log is not None:
        result.log_path = Path(log)
        save_log(result.log_path, result.log)
        if parts is not None and parts.exists():
            shutil.rmtree(parts)
    if interrupted:  # the recording is not written: only the log was asked to keep a part
        raise Interrupted(float(result.log["t"][-1]), result.log_path)
    if visualizer is not None:
        result.html_path = Path(html)
        result.html_bytes = save_recording(meshcat, visualizer, result.html_path)
    if trips:
        result.log["reflex"] = np.array(trips[0])
        if result.log_path is not None:
            save_log(result.log_path, result.log)
        raise ReflexError(trips[0])
    return result
