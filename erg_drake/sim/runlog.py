"""Runs a scenario headless, collects the run log (.npz) and the Meshcat recording (.html).

Run log fields (DESIGN.md contract): t, q, v, tau (plant rate; tau is the torque the
controller commanded, before the plant clamps it), q_applied; erg_t, q_v, q_r, dsm,
dsm_terms, dsm_names, erg_compute_s (when the ERG runs); walls [Nw,4], spheres [K,Ns,4],
cylinders [K,Nc,7] sampled at obstacle_t, sphere_regions [Ns], cylinder_regions [Nc]
("static" or the human's head, upper_arm, ...); the controller's body: body_point_frames
[P], body_point_offsets [P,3], body_capsules [C,2] (point indices), body_radii [C],
body_names [C] (and, for robot.body: paper, segment_frames and segment_radii: the chain's
frames, whose origins are the segment end points); scenario_yaml.
"""

from __future__ import annotations

import math
import shutil
import sys
import time
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import EventStatus

from erg_drake.braking.systems import BRAKING_COMPUTE_TIMES, BRAKING_DIAGNOSTICS
from erg_drake.erg.core import GOVERNOR_DIAGNOSTICS
from erg_drake.erg.safety_margin import TERMS
from erg_drake.obstacles.geometry import ObstacleSet
from erg_drake.errors import InputError
from erg_drake.files import atomic_write
from erg_drake.lcm_io.diagram import build_lcm_diagram
from erg_drake.lcm_io.systems import FRANKA_ARM_DIAGNOSTICS, INBOX_COUNTS
from erg_drake.model.chain import ChainModel, trajectory_points
from erg_drake.model.body import paper_body, robot_body
from erg_drake.model.robot import NUM_JOINTS, make_panda_plant, panda_limits
from erg_drake.references.ik import IK_DIAGNOSTICS
from erg_drake.scenario.load import dump_scenario, load_scenario_text
from erg_drake.scenario.schema import Scenario
from erg_drake.sim import names
from erg_drake.sim.diagram import build_diagram
from erg_drake.sim.live import STOP_BUTTON, StopWatch

LOG_CHUNK_SECONDS = 5.0  # [s] of simulated time between drains of the loggers
PROGRESS_MIN_DURATION = 3.0  # [s] of simulated time before a progress line is shown


class ReflexError(RuntimeError):
    """The simulated robot stopped as the real one would: a hardware limit was exceeded."""


class WallTimeout(RuntimeError):
    """A run took longer than its wall-clock limit (checked between simulation chunks)."""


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


def _reflex_monitor(diagram, scenario, trips: list):
    """A Simulator monitor that ends the run at the first limit a Franka would refuse."""
    limits = panda_limits(make_panda_plant())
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


def drain_sinks(diagram, context, clear: bool = True) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Every logger's samples so far, {name: (times (K,), data (K, m))}; cleared if asked,
    so that a long run's loggers do not grow (the caller keeps or writes the chunk)."""
    out = {}
    for name in names.LOGGERS:
        if not diagram.HasSubsystemNamed(name):
            continue
        log = diagram.GetSubsystemByName(name).FindMutableLog(context)
        out[name] = (log.sample_times().copy(), log.data().T.copy())
        if clear:
            log.Clear()
    return out


def merge_chunks(chunks) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Concatenates drained chunks in order; a sample logged twice at one time (the final
    forced publish after a periodic one) is kept once, the later."""
    merged: dict[str, list] = {}
    for chunk in chunks:
        for name, (t, x) in chunk.items():
            merged.setdefault(name, []).append((t, x))
    out = {}
    for name, parts in merged.items():
        t = np.concatenate([t for t, _ in parts])
        x = np.concatenate([x for _, x in parts]).reshape(len(t), -1)
        keep = np.append(t[1:] > t[:-1], True) if len(t) else np.zeros(0, dtype=bool)
        out[name] = (t[keep], x[keep])
    return out


def collect_log(diagram, context, scenario: Scenario, sinks=None) -> dict[str, np.ndarray]:
    """The run log of a simulated diagram built by build_diagram (from `sinks`, the
    merged logger data, or the loggers themselves)."""
    sinks = drain_sinks(diagram, context, clear=False) if sinks is None else sinks
    t, x = sinks[names.LOG_STATE]
    _, tau = sinks[names.LOG_ACTUATION]
    n = NUM_JOINTS
    body = robot_body(scenario.robot)
    out = {
        "t": t, "q": x[:, :n], "v": x[:, n:], "tau": tau,
        "body_point_frames": np.array(body.point_frames),
        "body_point_offsets": body.point_offsets.copy(),
        "body_capsules": np.column_stack([body.capsule_a, body.capsule_b]),
        "body_radii": body.radii.copy(),
        "body_names": np.array(body.names),
        "scenario_yaml": np.array(dump_scenario(scenario)),
    }
    if scenario.robot.body == "paper":  # the paper chain's segments, as the contract names them
        out["segment_frames"] = np.array(body.point_frames)
        out["segment_radii"] = body.radii.copy()
    if names.LOG_Q_APPLIED in sinks:
        out["q_applied"] = sinks[names.LOG_Q_APPLIED][1]
    out.update(_obstacle_log(diagram, sinks))
    if names.LOG_ERG_DIAGNOSTICS in sinks:
        out.update(_erg_log(sinks))
    if names.LOG_OBSTACLE_AGE in sinks:
        age_t, age = sinks[names.LOG_OBSTACLE_AGE]
        out.update({"obstacle_age_t": age_t, "obstacle_age": age[:, 0]})
    if names.LOG_IK_DIAGNOSTICS in sinks:
        ik_t, target = sinks[names.LOG_EE_TARGET]
        out.update({"ik_t": ik_t, "ee_target": target,
                    "ik_diagnostics": sinks[names.LOG_IK_DIAGNOSTICS][1],
                    "ik_diagnostic_names": np.array(IK_DIAGNOSTICS)})
    if names.LOG_BRAKING_DIAGNOSTICS in sinks:
        out.update(_braking_log(sinks))
    out.update(_lcm_log(sinks))
    return out


def _lcm_log(sinks) -> dict[str, np.ndarray]:
    """The LCM seam's records (run --lcm): ages [s] and cumulative message counts."""
    out = {}
    if names.LOG_LCM_ROBOT in sinks:
        t, d = sinks[names.LOG_LCM_ROBOT]
        out.update({"lcm_t": t, "lcm_robot": d,
                    "lcm_robot_names": np.array(FRANKA_ARM_DIAGNOSTICS),
                    "lcm_command_counts": sinks[names.LOG_LCM_COMMAND_COUNTS][1]})
    if names.LOG_LCM_STATUS in sinks:
        t, d = sinks[names.LOG_LCM_STATUS]
        out.update({"lcm_controller_t": t, "lcm_status_age": d[:, 0],
                    "lcm_status_counts": d[:, 1:],
                    "lcm_outbox_counts": sinks[names.LOG_LCM_OUTBOX][1],
                    "lcm_count_names": np.array(INBOX_COUNTS),
                    "lcm_outbox_count_names": np.array(("sent", "withheld_nonfinite",
                                                        "withheld_stale"))})
    if names.LOG_LCM_OBSTACLES in sinks:
        out["lcm_obstacle_counts"] = sinks[names.LOG_LCM_OBSTACLES][1]
    return out


def _braking_log(sinks):
    braking_t, command = sinks[names.LOG_BRAKING_COMMAND]
    _, diag = sinks[names.LOG_BRAKING_DIAGNOSTICS]
    _, compute = sinks[names.LOG_BRAKING_COMPUTE_TIME]
    _, measured = sinks[names.LOG_SEPARATION]
    # separation_now: the sensor's newest sample, before its delay: the d_s the controller
    # will see. It is the true d_s unless obstacle sensing is faulty; then the true one is
    # true_separation_now.
    truth = sinks[names.LOG_TRUE_SEPARATION][1][:, 0] if names.LOG_TRUE_SEPARATION in sinks \
        else measured[:, 0]
    return {
        "braking_t": braking_t, "qd_command": command, "braking_diagnostics": diag,
        "separation_now": measured[:, 0], "true_separation_now": truth,
        "braking_diagnostic_names": np.array(BRAKING_DIAGNOSTICS),
        "braking_compute_s": compute[:, BRAKING_COMPUTE_TIMES.index("compute_s")],
        "braking_core_s": compute[:, BRAKING_COMPUTE_TIMES.index("core_s")],
    }


def _erg_log(sinks):
    erg_t, q_v = sinks[names.LOG_ERG_Q_APPLIED]
    _, q_r = sinks[names.LOG_ERG_Q_TARGET]
    _, diag = sinks[names.LOG_ERG_DIAGNOSTICS]
    _, compute = sinks[names.LOG_ERG_COMPUTE_TIME]
    column = {name: i for i, name in enumerate(GOVERNOR_DIAGNOSTICS)}
    terms = [column[f"dsm_{t}"] for t in TERMS]
    return {
        "erg_t": erg_t, "q_v": q_v, "q_r": q_r, "dsm": diag[:, column["dsm"]],
        "dsm_terms": diag[:, terms], "dsm_names": np.array(TERMS),
        "erg_diagnostics": diag, "erg_diagnostic_names": np.array(GOVERNOR_DIAGNOSTICS),
        "erg_compute_s": compute[:, 0],
    }


def _obstacle_log(diagram, sinks):
    nw, ns, nc = diagram.GetSubsystemByName(names.OBSTACLES).obstacle_counts
    if names.LOG_OBSTACLES in sinks:
        obstacle_t, flat = sinks[names.LOG_OBSTACLES]
    else:
        obstacle_t, flat = np.zeros(1), np.zeros((1, 0))
    k = len(obstacle_t)
    walls = flat[:, : 4 * nw].reshape(k, nw, 4)
    spheres = flat[:, 4 * nw: 4 * (nw + ns)].reshape(k, ns, 4)
    cylinders = flat[:, 4 * (nw + ns):].reshape(k, nc, 7)
    source = diagram.GetSubsystemByName(names.OBSTACLES)
    sphere_regions, cylinder_regions = source.obstacle_regions
    sphere_people, cylinder_people = source.obstacle_people
    return {"obstacle_t": obstacle_t, "walls": walls[0], "spheres": spheres, "cylinders": cylinders,
            "sphere_regions": np.array(sphere_regions, dtype=str),
            "cylinder_regions": np.array(cylinder_regions, dtype=str),
            "sphere_people": np.array(sphere_people, dtype=np.int64),
            "cylinder_people": np.array(cylinder_people, dtype=np.int64)}


def logged_obstacles(log, t: float) -> ObstacleSet:
    """The obstacle source's output (the true obstacles) logged at or before time t [s]."""
    k = max(int(np.searchsorted(log["obstacle_t"], t + 1e-9, side="right")) - 1, 0)
    return ObstacleSet(log["walls"], log["spheres"][k], log["cylinders"][k],
                       tuple(str(r) for r in log["sphere_regions"]),
                       tuple(str(r) for r in log["cylinder_regions"]))


def reference_warnings(scenario: Scenario, log) -> list[str]:
    """Pose references the IK could not attain (out of reach), one line each:
    "scenario: field: out of reach from t0 to t1 s (closest x m, y rad away) ..."."""
    if "ik_diagnostics" not in log:
        return []
    names = [str(n) for n in log["ik_diagnostic_names"]]
    diag, t = log["ik_diagnostics"], log["ik_t"]
    # The sample at t = 0 is the IK's initial state, logged before its first solve.
    unreachable = (diag[:, names.index("reachable")] < 0.5) & (t > 0)
    if scenario.plate is not None:
        fields = [("plate", 0.0, np.inf)]
    else:
        starts = [ref.t for ref in scenario.references]
        fields = [(f"references[{i}].pose", start, starts[i + 1] if i + 1 < len(starts) else np.inf)
                  for i, start in enumerate(starts)]
    out = []
    for name, start, end in fields:
        # IK ticks that solved this reference (a tick at t solves the pose in force at t).
        ticks = unreachable & (t >= start - 1e-9) & (t < end - 1e-9)
        if not np.any(ticks):
            continue
        position = diag[ticks, names.index("position_error")]
        angle = diag[ticks, names.index("orientation_error")]
        out.append(f"{scenario.name}: {name}: out of reach from t = {t[ticks][0]:.2f} s to "
                   f"{t[ticks][-1]:.2f} s (the nearest reachable pose is up to {position.max():.3f} m "
                   f"and {angle.max():.3f} rad away); the robot follows that pose")
    return out


def _keep_chunk(chunk, chunks: list, parts: Path | None, scenario: Scenario) -> None:
    if parts is None:
        chunks.append(chunk)
        return
    parts.mkdir(parents=True, exist_ok=True)
    index = len(list(parts.glob("chunk_*.npz")))
    arrays = {f"{name}__t": t for name, (t, _) in chunk.items()}
    arrays.update({f"{name}__x": x for name, (_, x) in chunk.items()})
    arrays["scenario_yaml"] = np.array(dump_scenario(scenario))
    atomic_write(parts / f"chunk_{index:05d}.npz", lambda f: np.savez(f, **arrays))


def _read_parts(parts: Path) -> list:
    chunks = []
    for path in sorted(parts.glob("chunk_*.npz")):
        with np.load(path) as data:
            names_ = {k[:-3] for k in data.files if k.endswith("__t")}
            chunks.append({n: (data[f"{n}__t"], data[f"{n}__x"]) for n in names_})
    return chunks


# Fields every run log has (DESIGN.md's run-log contract); a file without them is not one.
REQUIRED_FIELDS = ("t", "q", "v", "tau", "body_point_frames", "body_capsules", "body_radii",
                   "scenario_yaml")


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    """The arrays of an .npz file; InputError if it is not one (or is damaged)."""
    try:
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise InputError(path, "", "not a run log (a single .npy array, not an .npz archive)")
        with data:
            return {k: data[k] for k in data.files}
    except InputError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError) as e:
        raise InputError(path, "", f"not a run log (a damaged or truncated .npz archive: {e})") from None
    except ValueError:  # numpy's "pickled data" message: the file is not an array file at all
        raise InputError(path, "", "not a run log (not an .npz archive of arrays)") from None
    except OSError as e:
        raise InputError(path, "", f"cannot read: {e.strerror or e}") from None


def _check_fields(path, log: dict) -> dict:
    missing = [name for name in REQUIRED_FIELDS if name not in log]
    if missing:
        raise InputError(path, "", f"not a run log (no field {', '.join(missing)}; "
                                   "write one with erg-drake run --log)")
    n = len(log["t"])
    if n == 0 or log["q"].shape[0] != n or log["v"].shape[0] != n or log["tau"].shape[0] != n:
        raise InputError(path, "q", "not a run log (t, q, v, tau differ in length or are empty)")
    return log


def load_log(path) -> dict[str, np.ndarray]:
    """A run log; if the run was killed before it finished, rebuilt from LOG.parts/.
    Raises InputError naming the file when it is missing or not a run log."""
    path = Path(path)
    if path.is_dir():
        raise InputError(path, "", "is a folder, not a run log")
    if path.exists():
        return _check_fields(path, _read_npz(path))
    parts = Path(f"{path}.parts")
    if not parts.is_dir() or not list(parts.glob("chunk_*.npz")):
        raise InputError(path, "", f"no run log and no partial log ({parts.name}/)")
    first = _read_npz(sorted(parts.glob("chunk_*.npz"))[0])
    if "scenario_yaml" not in first:
        raise InputError(parts, "", "not a partial run log (no scenario_yaml)")
    scenario = load_scenario_text(str(first["scenario_yaml"]), source=str(parts))
    log = collect_log(build_diagram(scenario), None, scenario, sinks=merge_chunks(_read_parts(parts)))
    log["partial"] = np.array(True)
    return log


def save_log(path: Path, log: dict[str, np.ndarray]) -> None:
    atomic_write(Path(path), lambda f: np.savez_compressed(f, **log))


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
    parts of the diagram joined only by LCM messages (erg_drake.lcm_io.diagram).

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
        meshcat = Meshcat() if html is not None else None
        if lcm_url is None:
            diagram = build_diagram(scenario, meshcat=meshcat)
        else:  # controller, robot and people joined only by LCM messages
            diagram = build_lcm_diagram(scenario, DrakeLcm(lcm_url), meshcat=meshcat)
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    trips: list[str] = []
    monitors = []
    if scenario.robot.reflex:
        monitors.append(_reflex_monitor(diagram, scenario, trips))
    stop = None
    if live is not None:
        simulator.set_target_realtime_rate(1.0)
        stop = StopWatch(meshcat=meshcat, wall_limit=live_wall_limit)
        monitors.append(stop.monitor)
    if monitors:
        simulator.set_monitor(_first_of(monitors))
    visualizer = None
    if meshcat is not None and html is not None:
        visualizer = diagram.GetSubsystemByName(names.VISUALIZER)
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
    # written at once to LOG.parts/ (a killed run leaves a readable log, `load_log`), and
    # memory stays flat; without one the chunks stay in memory.
    parts = Path(f"{log}.parts") if log is not None else None
    chunks: list = []
    last_drain = 0.0
    t = 0.0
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
            _keep_chunk(drain_sinks(diagram, simulator.get_context()), chunks, parts, scenario)
            last_drain = t
        if show_progress:
            wall = time.perf_counter() - start
            print(f"\r{scenario.name}: simulated {t:6.2f} / {duration:.2f} s "
                  f"(real-time factor {t / wall:5.2f})", end="", file=stream, flush=True)
    wall = time.perf_counter() - start
    if show_progress:
        print(file=stream)
    context = simulator.get_context()
    diagram.ForcedPublish(context)  # the loggers' sample at t = duration
    _keep_chunk(drain_sinks(diagram, context), chunks, None, scenario)
    sinks = merge_chunks(_read_parts(parts) + chunks if parts is not None else chunks)
    result = RunResult(log=collect_log(diagram, context, scenario, sinks=sinks), wall_time_s=wall,
                       sim_time_s=context.get_time(), startup_s=startup)
    if stop is not None:
        result.extra["stopped_by"] = stop.stopped_by or "the duration"
    warnings = reference_warnings(scenario, result.log)
    if warnings:
        result.log["warnings"] = np.array(warnings)
        for line in warnings:
            print(f"warning: {line}", file=stream)
    if log is not None:
        result.log_path = Path(log)
        save_log(result.log_path, result.log)
        if parts is not None and parts.exists():
            shutil.rmtree(parts)
    if visualizer is not None:
        visualizer.StopRecording()
        visualizer.PublishRecording()
        text = meshcat.StaticHtml().encode()
        result.html_path = Path(html)
        result.html_bytes = atomic_write(result.html_path, lambda f: f.write(text))
    if trips:
        result.log["reflex"] = np.array(trips[0])
        if result.log_path is not None:
            save_log(result.log_path, result.log)
        raise ReflexError(trips[0])
    return result
