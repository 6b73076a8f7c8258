"""The run log: its fields, how a scenario diagram's loggers become one, how it is written
and read. The judge (erg_drake.judge) reads logs through this module alone; the simulation
that writes them is erg_drake.run.

Fields (the README's run-log contract, of which this is the full list; `erg-drake run
--log` writes an .npz of them):

- always: t, q, v, tau (plant rate; tau is the torque the controller commanded, before the
  plant clamps it); obstacle_t, walls [Nw,4], spheres [K,Ns,4], cylinders [K,Nc,7] (the true
  obstacles sampled at obstacle_t), sphere_regions [Ns], cylinder_regions [Nc] ("static" or
  the person's body part: head, upper_arm, left_hand, ...; humans.model.body_region gives its
  ISO/TS 15066 region), sphere_people, cylinder_people (the person of each
  row, −1 static); the controller's body: body_point_frames [P], body_point_offsets [P,3],
  body_capsules [C,2] (point indices), body_radii [C], body_names [C] (and, for
  robot.body: paper, segment_frames and segment_radii: the chain's frames, whose origins
  are the segment end points); scenario_yaml (the resolved scenario).
- pd and erg: q_applied (plant rate).
- erg: erg_t, q_v, q_r, dsm, dsm_terms, dsm_names, erg_diagnostics,
  erg_diagnostic_names, erg_compute_s.
- braking_qp: braking_t, qd_command, braking_diagnostics, braking_diagnostic_names,
  separation_now, true_separation_now, braking_compute_s, braking_core_s.
- pose references: ik_t, ee_target, ik_diagnostics, ik_diagnostic_names.
- aged obstacle data: obstacle_age_t, obstacle_age.
- through the LCM seam: lcm_* (erg_drake.run.lcm).
- when they apply: warnings (lines also printed on stderr), reflex (what stopped the run),
  partial (rebuilt from a killed run's LOG.parts/).
"""

from __future__ import annotations

import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import LogVectorOutput

from erg_drake import names
from erg_drake.braking.systems import BRAKING_COMPUTE_TIMES, BRAKING_DIAGNOSTICS
from erg_drake.erg.core import GOVERNOR_DIAGNOSTICS
from erg_drake.erg.safety_margin import TERMS
from erg_drake.errors import InputError
from erg_drake.files import atomic_write
from erg_drake.lcm_io.robot import FRANKA_DRIVER_DIAGNOSTICS
from erg_drake.lcm_io.systems import INBOX_COUNTS, OUTBOX_COUNTS
from erg_drake.model.body import robot_body
from erg_drake.model.robot import NUM_JOINTS
from erg_drake.obstacles.geometry import ObstacleSet
from erg_drake.references.ik import IK_DIAGNOSTICS
from erg_drake.scenario.load import dump_scenario, load_scenario_text
from erg_drake.schema import Scenario

REQUIRED_FIELDS = ("t", "q", "v", "tau", "body_point_frames", "body_capsules", "body_radii",
                   "scenario_yaml")
"""Fields every run log has; a file without them is not one."""


def add_logger(builder: DiagramBuilder, port: OutputPort, name: str, period: float) -> None:
    """Adds a logger of `port`; its name must be one of names.LOGGERS (the run log's)."""
    if name not in names.LOGGERS:
        raise ValueError(f"logger {name!r} is not in erg_drake.names.LOGGERS")
    LogVectorOutput(port, builder, publish_period=period).set_name(name)


@dataclass(frozen=True)
class ObstacleLayout:
    """What each row of the logged obstacle vector is: counts (walls, spheres, cylinders),
    each sphere's and cylinder's region and person (−1: static)."""

    counts: tuple[int, int, int]
    sphere_regions: tuple[str, ...]
    cylinder_regions: tuple[str, ...]
    sphere_people: tuple[int, ...]
    cylinder_people: tuple[int, ...]

    @staticmethod
    def of(source) -> "ObstacleLayout":
        """The layout of an obstacle source (StaticObstacleSource, HumanObstacleSource)."""
        (sphere_regions, cylinder_regions), (sphere_people, cylinder_people) = \
            source.obstacle_regions, source.obstacle_people
        return ObstacleLayout(tuple(int(c) for c in source.obstacle_counts),
                              tuple(sphere_regions), tuple(cylinder_regions),
                              tuple(int(p) for p in sphere_people),
                              tuple(int(p) for p in cylinder_people))

    def arrays(self) -> dict[str, np.ndarray]:
        return {"layout_counts": np.array(self.counts, dtype=np.int64),
                "sphere_regions": np.array(self.sphere_regions, dtype=str),
                "cylinder_regions": np.array(self.cylinder_regions, dtype=str),
                "sphere_people": np.array(self.sphere_people, dtype=np.int64),
                "cylinder_people": np.array(self.cylinder_people, dtype=np.int64)}

    @staticmethod
    def from_arrays(arrays) -> "ObstacleLayout":
        return ObstacleLayout(tuple(int(c) for c in arrays["layout_counts"]),
                              tuple(str(r) for r in arrays["sphere_regions"]),
                              tuple(str(r) for r in arrays["cylinder_regions"]),
                              tuple(int(p) for p in arrays["sphere_people"]),
                              tuple(int(p) for p in arrays["cylinder_people"]))


# ---------------------------------------------------------------------------------------
# Loggers → a run log.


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


def truncate_sinks(sinks) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Every logger cut at the last time both the state and the actuation logger reached:
    a run stopped inside a step (Ctrl-C) may have logged one of them and not the other."""
    per_tick = [n for n in (names.LOG_STATE, names.LOG_ACTUATION, names.LOG_Q_APPLIED)
                if n in sinks and len(sinks[n][0])]
    t_end = min(sinks[n][0][-1] for n in per_tick)
    return {name: (t[t <= t_end], x[t <= t_end]) for name, (t, x) in sinks.items()}


def collect_log(sinks, scenario: Scenario, layout: ObstacleLayout) -> dict[str, np.ndarray]:
    """The run log of a scenario diagram from its merged logger samples (`sinks`)."""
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
    out.update(_obstacle_log(sinks, layout))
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
                    "lcm_robot_names": np.array(FRANKA_DRIVER_DIAGNOSTICS),
                    "lcm_command_counts": sinks[names.LOG_LCM_COMMAND_COUNTS][1]})
        if names.LOG_LCM_COMMAND_AGE in sinks:
            out["lcm_command_age"] = sinks[names.LOG_LCM_COMMAND_AGE][1][:, 0]
    if names.LOG_LCM_STATUS in sinks:
        t, d = sinks[names.LOG_LCM_STATUS]
        out.update({"lcm_controller_t": t, "lcm_status_age": d[:, 0],
                    "lcm_status_counts": d[:, 1:],
                    "lcm_outbox_counts": sinks[names.LOG_LCM_OUTBOX][1],
                    "lcm_count_names": np.array(INBOX_COUNTS),
                    "lcm_outbox_count_names": np.array(OUTBOX_COUNTS)})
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


def _obstacle_log(sinks, layout: ObstacleLayout):
    nw, ns, nc = layout.counts
    if names.LOG_OBSTACLES in sinks:
        obstacle_t, flat = sinks[names.LOG_OBSTACLES]
    else:
        obstacle_t, flat = np.zeros(1), np.zeros((1, 0))
    k = len(obstacle_t)
    walls = flat[:, : 4 * nw].reshape(k, nw, 4)
    spheres = flat[:, 4 * nw: 4 * (nw + ns)].reshape(k, ns, 4)
    cylinders = flat[:, 4 * (nw + ns):].reshape(k, nc, 7)
    arrays = layout.arrays()
    del arrays["layout_counts"]
    return {"obstacle_t": obstacle_t, "walls": walls[0], "spheres": spheres,
            "cylinders": cylinders, **arrays}


def logged_obstacles(log, t: float) -> ObstacleSet:
    """The obstacle source's output (the true obstacles) logged at or before time t [s]."""
    k = max(int(np.searchsorted(log["obstacle_t"], t + 1e-9, side="right")) - 1, 0)
    return ObstacleSet(log["walls"], log["spheres"][k], log["cylinders"][k],
                       tuple(str(r) for r in log["sphere_regions"]),
                       tuple(str(r) for r in log["cylinder_regions"]))


# ---------------------------------------------------------------------------------------
# Partial logs: a long run's chunks, written as it goes (LOG.parts/).


def write_chunk(parts: Path, chunk, scenario: Scenario, layout: ObstacleLayout) -> None:
    """Writes one drained chunk to `parts`/chunk_NNNNN.npz, with what rebuilds the log
    without the diagram (the scenario and the obstacle layout)."""
    parts.mkdir(parents=True, exist_ok=True)
    index = len(list(parts.glob("chunk_*.npz")))
    arrays = {f"{name}__t": t for name, (t, _) in chunk.items()}
    arrays.update({f"{name}__x": x for name, (_, x) in chunk.items()})
    arrays["scenario_yaml"] = np.array(dump_scenario(scenario))
    arrays.update(layout.arrays())
    atomic_write(parts / f"chunk_{index:05d}.npz", lambda f: np.savez(f, **arrays))


def read_chunks(parts: Path) -> list:
    chunks = []
    for path in sorted(parts.glob("chunk_*.npz")):
        with np.load(path) as data:
            names_ = {k[:-3] for k in data.files if k.endswith("__t")}
            chunks.append({n: (data[f"{n}__t"], data[f"{n}__x"]) for n in names_})
    return chunks


# ---------------------------------------------------------------------------------------
# Reading and writing.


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
    if "scenario_yaml" not in first or "layout_counts" not in first:
        raise InputError(parts, "", "not a partial run log (no scenario_yaml or obstacle layout)")
    scenario = load_scenario_text(str(first["scenario_yaml"]), source=str(parts))
    log = collect_log(merge_chunks(read_chunks(parts)), scenario, ObstacleLayout.from_arrays(first))
    log["partial"] = np.array(True)
    return log


def save_log(path: Path, log: dict[str, np.ndarray]) -> None:
    atomic_write(Path(path), lambda f: np.savez_compressed(f, **log))
