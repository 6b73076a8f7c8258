"""Runs a scenario headless, collects the run log (.npz) and the Meshcat recording (.html).

Run log fields (DESIGN.md contract): t, q, v, tau (plant rate; tau is the torque the
controller commanded, before the plant clamps it), q_applied; erg_t, q_v, q_r, dsm,
dsm_terms, dsm_names, erg_compute_s (when the ERG runs); walls [Nw,4], spheres [K,Ns,4],
cylinders [K,Nc,7] sampled at obstacle_t; segment_frames, segment_radii; scenario_yaml.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator

from erg_drake import diagram as names
from erg_drake.diagram import build_diagram
from erg_drake.robot import NUM_JOINTS, default_segments
from erg_drake.scenario import Scenario, dump_scenario

HTML_MARKER = "data:application/octet-binary;base64"
PROGRESS_MIN_DURATION = 3.0  # [s] of simulated time before a progress line is shown


class ReflexError(RuntimeError):
    """The simulated robot stopped as the real one would: a hardware limit was exceeded."""


def _reflex_monitor(diagram, scenario, trips: list):
    """A Simulator monitor that ends the run at the first limit a Franka would refuse."""
    from pydrake.systems.framework import EventStatus

    from erg_drake.erg.predictor import ChainModel, trajectory_points
    from erg_drake.robot import make_panda_plant, panda_limits

    limits = panda_limits(make_panda_plant())
    chain = ChainModel.from_plant(make_panda_plant(), default_segments().frames)
    state_port = diagram.GetOutputPort("state")
    actuation_port = diagram.GetOutputPort("actuation")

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

    @property
    def realtime_factor(self) -> float:
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else float("inf")


def _sink_data(diagram, context, name):
    sink = diagram.GetSubsystemByName(name)
    log = sink.FindLog(context)
    return log.sample_times().copy(), log.data().T.copy()


def collect_log(diagram, context, scenario: Scenario) -> dict[str, np.ndarray]:
    """The run log of a simulated diagram built by build_diagram."""
    t, x = _sink_data(diagram, context, names.LOG_STATE)
    _, tau = _sink_data(diagram, context, names.LOG_ACTUATION)
    n = NUM_JOINTS
    segments = default_segments(scenario.robot.segment_radii)
    out = {
        "t": t, "q": x[:, :n], "v": x[:, n:], "tau": tau,
        "segment_frames": np.array(segments.frames),
        "segment_radii": np.array(segments.radii),
        "scenario_yaml": np.array(dump_scenario(scenario)),
    }
    if diagram.HasSubsystemNamed(names.LOG_Q_APPLIED):
        out["q_applied"] = _sink_data(diagram, context, names.LOG_Q_APPLIED)[1]
    out.update(_obstacle_log(diagram, context, scenario))
    if diagram.HasSubsystemNamed(names.GOVERNOR):
        out.update(_erg_log(diagram, context))
    if diagram.HasSubsystemNamed(names.LOG_OBSTACLE_AGE):
        age_t, age = _sink_data(diagram, context, names.LOG_OBSTACLE_AGE)
        out.update({"obstacle_age_t": age_t, "obstacle_age": age[:, 0]})
    if diagram.HasSubsystemNamed(names.LOG_IK_DIAGNOSTICS):
        from erg_drake.ik import DIAGNOSTIC_NAMES as IK_NAMES

        ik_t, target = _sink_data(diagram, context, names.LOG_EE_TARGET)
        out.update({"ik_t": ik_t, "ee_target": target,
                    "ik_diagnostics": _sink_data(diagram, context, names.LOG_IK_DIAGNOSTICS)[1],
                    "ik_diagnostic_names": np.array(IK_NAMES)})
    if diagram.HasSubsystemNamed(names.BRAKING):
        out.update(_braking_log(diagram, context))
    return out


def _braking_log(diagram, context):
    from erg_drake.braking.systems import DIAGNOSTIC_NAMES

    braking_t, command = _sink_data(diagram, context, names.LOG_BRAKING_COMMAND)
    _, diag = _sink_data(diagram, context, names.LOG_BRAKING_DIAGNOSTICS)
    _, measured = _sink_data(diagram, context, names.LOG_SEPARATION)
    column = {name: i for i, name in enumerate(DIAGNOSTIC_NAMES)}
    return {
        # separation_now: the sensor's newest sample (the true d_s, before its delay).
        "braking_t": braking_t, "qd_command": command, "braking_diagnostics": diag,
        "separation_now": measured[:, 0],
        "braking_diagnostic_names": np.array(DIAGNOSTIC_NAMES),
        "braking_compute_s": diag[:, column["compute_s"]],
    }


def _erg_log(diagram, context):
    from erg_drake.erg.governor import DIAGNOSTIC_NAMES
    from erg_drake.erg.safety_margin import TERMS

    erg_t, q_v = _sink_data(diagram, context, names.LOG_ERG_Q_APPLIED)
    _, q_r = _sink_data(diagram, context, names.LOG_ERG_Q_TARGET)
    _, diag = _sink_data(diagram, context, names.LOG_ERG_DIAGNOSTICS)
    column = {name: i for i, name in enumerate(DIAGNOSTIC_NAMES)}
    terms = [column[f"dsm_{t}"] for t in TERMS]
    return {
        "erg_t": erg_t, "q_v": q_v, "q_r": q_r, "dsm": diag[:, column["dsm"]],
        "dsm_terms": diag[:, terms], "dsm_names": np.array(TERMS),
        "erg_diagnostics": diag, "erg_diagnostic_names": np.array(DIAGNOSTIC_NAMES),
        "erg_compute_s": diag[:, column["compute_s"]],
    }


def _obstacle_log(diagram, context, scenario):
    nw, ns, nc = names.obstacle_counts(diagram.GetSubsystemByName(names.OBSTACLES))
    if diagram.HasSubsystemNamed(names.LOG_OBSTACLES):
        obstacle_t, flat = _sink_data(diagram, context, names.LOG_OBSTACLES)
    else:
        obstacle_t, flat = np.zeros(1), np.zeros((1, 0))
    k = len(obstacle_t)
    walls = flat[:, : 4 * nw].reshape(k, nw, 4)
    spheres = flat[:, 4 * nw: 4 * (nw + ns)].reshape(k, ns, 4)
    cylinders = flat[:, 4 * (nw + ns):].reshape(k, nc, 7)
    return {"obstacle_t": obstacle_t, "walls": walls[0], "spheres": spheres, "cylinders": cylinders}


def _atomic_write(path: Path, write) -> int:
    """Writes through a temporary file in the same folder, so no partial file is left."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
    return path.stat().st_size


def save_log(path: Path, log: dict[str, np.ndarray]) -> None:
    _atomic_write(Path(path), lambda f: np.savez_compressed(f, **log))


def run_scenario(
    scenario: Scenario,
    *,
    duration: float | None = None,
    html: str | Path | None = None,
    log: str | Path | None = None,
    quiet: bool = False,
    stream: TextIO = sys.stderr,
) -> RunResult:
    """Simulates the scenario; writes the log and the HTML recording only on success."""
    duration = scenario.duration if duration is None else duration
    meshcat = Meshcat() if html is not None else None
    diagram = build_diagram(scenario, meshcat=meshcat)
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(0.0)
    trips: list[str] = []
    if scenario.plant.reflex:
        simulator.set_monitor(_reflex_monitor(diagram, scenario, trips))
    visualizer = None
    if meshcat is not None:
        visualizer = diagram.GetSubsystemByName(names.VISUALIZER)
        visualizer.StartRecording(set_transforms_while_recording=False)
    start = time.perf_counter()
    simulator.Initialize()
    show_progress = not quiet and duration >= PROGRESS_MIN_DURATION
    chunk = max(duration / 20, 0.1)
    t = 0.0
    while t < duration - 1e-12 and not trips:
        t = min(t + chunk, duration)
        simulator.AdvanceTo(t)
        if show_progress:
            wall = time.perf_counter() - start
            print(f"\r{scenario.name}: simulated {t:6.2f} / {duration:.2f} s "
                  f"(real-time factor {t / wall:5.2f})", end="", file=stream, flush=True)
    wall = time.perf_counter() - start
    if show_progress:
        print(file=stream)
    context = simulator.get_context()
    diagram.ForcedPublish(context)  # the loggers' sample at t = duration
    result = RunResult(log=collect_log(diagram, context, scenario), wall_time_s=wall,
                       sim_time_s=context.get_time())
    if log is not None:
        result.log_path = Path(log)
        save_log(result.log_path, result.log)
    if visualizer is not None:
        visualizer.StopRecording()
        visualizer.PublishRecording()
        text = meshcat.StaticHtml().encode()
        result.html_path = Path(html)
        result.html_bytes = _atomic_write(result.html_path, lambda f: f.write(text))
    if trips:
        result.log["reflex"] = np.array(trips[0])
        if result.log_path is not None:
            save_log(result.log_path, result.log)
        raise ReflexError(trips[0])
    return result
