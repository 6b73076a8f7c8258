"""Semantic checks of a loaded scenario: values a simulation cannot run with, one line each."""

from __future__ import annotations

import math
import re

import numpy as np

from erg_drake.braking.controller import CAPABILITIES, TIME_SCALING_RULES
from erg_drake.braking.systems import SEPARATION_MODES
from erg_drake.braking.velocity_qp import SOLVERS
from erg_drake.erg.core import GUARDS
from erg_drake.erg.human_safety import DELTA_TERMS
from erg_drake.erg.human_safety import MODES as HUMAN_MODES
from erg_drake.errors import InputError
from erg_drake.humans.config import make_motion
from erg_drake.kernels import COMPILED, IMPLEMENTATIONS
from erg_drake.model.body import BODIES, make_body, moving_part, paper_body, robot_body
from erg_drake.model.hull_files import base_hull, depth_in_base
from erg_drake.model.chain import ChainModel, point_jacobians
from erg_drake.model.robot import (
    NO_PAYLOAD, NUM_JOINTS, PlantMismatch, arm_limits, first_outside_range, make_panda_plant,
    payload_names)
from erg_drake.obstacles.geometry import (
    ObstacleSet, cylinder_distances, sphere_distances, wall_clearance)
from erg_drake.schema import (
    CONTROLLER_TYPES, LCM_CONTROL_MODES, BrakingConfig, ErgConfig, Scenario)


def _vector(source, field, values, size=None, positive=False, nonnegative=False):
    array = np.asarray(values, dtype=float)
    if size is not None and array.shape != (size,):
        raise InputError(source, field, f"expected {size} values, got {array.size}")
    if not np.all(np.isfinite(array)):
        raise InputError(source, field, "values must be finite")
    if positive and np.any(array <= 0):
        raise InputError(source, field, f"values must be > 0, got {list(values)}")
    if nonnegative and np.any(array < 0):
        raise InputError(source, field, f"values must be >= 0, got {list(values)}")
    return array


def _validate_uncertainty(u, source) -> None:
    field = "robot.uncertainty"
    mass = _vector(source, f"{field}.extra_mass_kg", u.extra_mass_kg, 2, nonnegative=True)
    if mass[0] > mass[1]:
        raise InputError(source, f"{field}.extra_mass_kg",
                         f"expected [low, high] with low <= high, got {list(u.extra_mass_kg)}")
    _vector(source, f"{field}.extra_mass_centre", u.extra_mass_centre, 3)
    for name in ("extra_mass_radius", "friction_scale", "noise_q", "noise_v",
                 "actuation_delay_steps"):
        value = getattr(u, name)
        if not (np.isfinite(value) and value >= 0):
            raise InputError(source, f"{field}.{name}", f"must be finite and >= 0, got {value!r}")
    if not 0 <= u.link_mass_error < 1:
        raise InputError(source, f"{field}.link_mass_error",
                         f"must be in [0, 1), got {u.link_mass_error!r}")


def _positive(source, field, value):
    if not value > 0:
        raise InputError(source, field, f"must be > 0, got {value!r}")


def validate(scenario: Scenario, source: str = "<scenario>") -> None:
    """Raises InputError on values a simulation cannot run with."""

    s = scenario
    _positive(source, "duration", s.duration)
    r = s.robot
    known = payload_names()
    for field, name in (("robot.payload", r.payload),
                        ("robot.controller_payload", r.controller_payload)):
        if name is not None and name not in known:
            raise InputError(source, field, f"unknown payload {name!r} (known: {known})")
    for field, kg, name in (("robot.payload_kg", r.payload_kg, r.payload),
                            ("robot.controller_payload_kg", r.controller_payload_kg,
                             r.controller_payload or r.payload)):
        if kg is not None:
            _positive(source, field, kg)
            if name == NO_PAYLOAD:
                raise InputError(source, field, "set, but the payload is 'none'")
    if not (np.isfinite(r.tool_kg) and r.tool_kg >= 0):
        raise InputError(source, "robot.tool_kg", f"must be finite and >= 0, got {r.tool_kg!r}")
    _vector(source, "robot.tool_at", r.tool_at, 3)
    if r.link_mass_scale is not None:
        _vector(source, "robot.link_mass_scale", r.link_mass_scale, NUM_JOINTS, positive=True)
    if r.uncertainty is not None:
        _validate_uncertainty(r.uncertainty, source)
    q0 = _vector(source, "robot.initial_q", r.initial_q, NUM_JOINTS)
    if r.body not in BODIES:
        raise InputError(source, "robot.body", f"unknown body {r.body!r} (known: {', '.join(BODIES)})")
    if r.segment_radii is not None:
        if r.body != "paper":
            raise InputError(source, "robot.segment_radii",
                             "applies to robot.body: paper (the franka body has fitted capsules)")
        _vector(source, "robot.segment_radii", r.segment_radii, paper_body().num_capsules,
                nonnegative=True)

    if s.implementation not in IMPLEMENTATIONS:
        raise InputError(source, "implementation", f"unknown implementation {s.implementation!r} "
                                                   f"(known: {', '.join(IMPLEMENTATIONS)})")
    c = s.controller
    if c.type not in CONTROLLER_TYPES:
        raise InputError(source, "controller.type",
                            f"unknown type {c.type!r} (known: {', '.join(CONTROLLER_TYPES)})")
    _vector(source, "controller.kp", c.kp, NUM_JOINTS, positive=True)
    _vector(source, "controller.kd", c.kd, NUM_JOINTS, positive=True)
    _positive(source, "plant.time_step", s.plant.time_step)
    _positive(source, "visualization.publish_period", s.visualization.publish_period)

    limits = arm_limits()
    j = first_outside_range(q0, limits)
    if j is not None:
        raise InputError(source, "robot.initial_q",
                            f"joint {j + 1} = {q0[j]:.4g} rad is outside "
                            f"[{limits.q_min[j]:.4g}, {limits.q_max[j]:.4g}]")

    last_t = -math.inf
    for i, ref in enumerate(s.references):
        field = f"references[{i}]"
        if ref.t < 0 or ref.t < last_t:
            raise InputError(source, f"{field}.t",
                                f"times must be >= 0 and non-decreasing, got {ref.t!r}")
        last_t = ref.t
        if (ref.q is None) == (ref.pose is None):
            raise InputError(source, field, "give exactly one of q or pose")
        if (ref.pose is None) != (s.references[0].pose is None):
            raise InputError(source, field, "joint and pose references cannot be mixed")
        if ref.pose is not None:
            _vector(source, f"{field}.pose.xyz", ref.pose.xyz, 3)
            _vector(source, f"{field}.pose.rpy_deg", ref.pose.rpy_deg, 3)
            continue
        q = _vector(source, f"{field}.q", ref.q, NUM_JOINTS)
        if c.type == "pd":
            # Without a governor the reference goes straight to the PD+g layer.
            j = first_outside_range(q, limits)
            if j is not None:
                raise InputError(
                    source, f"{field}.q",
                    f"joint {j + 1} = {q[j]:.4g} rad is outside the joint range "
                    f"[{limits.q_min[j]:.4g}, {limits.q_max[j]:.4g}] (controller 'pd' has "
                    "no governor to keep it admissible)")

    if s.plate is not None:
        if s.references:
            raise InputError(source, "plate", "give either references or plate, not both")
        if not s.plate.waypoints:
            raise InputError(source, "plate.waypoints", "needs at least one waypoint")
        last = -math.inf
        for i, w in enumerate(s.plate.waypoints):
            if not w.t > last:
                raise InputError(source, f"plate.waypoints[{i}].t", f"times must increase, got {w.t!r}")
            last = w.t
            _vector(source, f"plate.waypoints[{i}].xyz", w.xyz, 3)
            _vector(source, f"plate.waypoints[{i}].rpy_deg", w.rpy_deg, 3)
    for i, wall in enumerate(s.obstacles.walls):
        n = _vector(source, f"obstacles.walls[{i}].normal", wall.normal, 3)
        length = float(np.linalg.norm(n))
        if abs(length - 1.0) > 1e-3:  # rescaling it would move the plane n·p = offset
            raise InputError(source, f"obstacles.walls[{i}].normal",
                             f"must be a unit normal, got length {length:g} (divide the normal "
                             f"and the offset by it)")
    for i, sphere in enumerate(s.obstacles.spheres):
        _vector(source, f"obstacles.spheres[{i}].center", sphere.center, 3)
        _positive(source, f"obstacles.spheres[{i}].radius", sphere.radius)
    for i, cyl in enumerate(s.obstacles.cylinders):
        _vector(source, f"obstacles.cylinders[{i}].p0", cyl.p0, 3)
        _vector(source, f"obstacles.cylinders[{i}].p1", cyl.p1, 3)
        _positive(source, f"obstacles.cylinders[{i}].radius", cyl.radius)

    f = s.faults
    for name in ("noise_q", "noise_v", "friction_scale"):
        if getattr(f, name) < 0:
            raise InputError(source, f"faults.{name}", f"must be >= 0, got {getattr(f, name)!r}")
    if f.actuation_delay_steps < 0:
        raise InputError(source, "faults.actuation_delay_steps", "must be >= 0")
    if f.obstacle_accuracy is not None and f.obstacle_accuracy < 0:
        raise InputError(source, "faults.obstacle_accuracy",
                         f"must be >= 0, got {f.obstacle_accuracy!r}")
    for name in ("obstacle_period", "obstacle_latency", "obstacle_noise", "obstacle_speed_bound"):
        if getattr(f, name) < 0:
            raise InputError(source, f"faults.{name}", f"must be >= 0, got {getattr(f, name)!r}")
    if not 0 <= f.obstacle_drop_rate < 1:
        raise InputError(source, "faults.obstacle_drop_rate", "must be in [0, 1)")
    if f.obstacle_period > 0 and not f.obstacle_max_age > f.obstacle_latency + f.obstacle_period:
        raise InputError(source, "faults.obstacle_max_age",
                         f"must exceed obstacle_latency + obstacle_period = "
                         f"{f.obstacle_latency + f.obstacle_period:g} s (the age a capture "
                         f"reaches before the next arrives)")
    _validate_lcm(s, source)
    _validate_fixed_base(s, source)
    _validate_initial_clearance(s, source, limits)
    _validate_initial_gravity(s, source, limits)
    if c.type == "erg":
        _validate_erg(s.erg, source)
    if c.type == "braking_qp":
        _validate_braking(s.braking, source, s.implementation)
    for i, human in enumerate(s.humans):

        make_motion(human, source=source, field=f"humans[{i}]")  # reads and checks its file


def check_lcm_url(url: str, source: str, field: str) -> None:
    """DrakeLcm's providers: memq:// (in-process) and udpm://IPv4:PORT[?ttl=N] (UDP
    multicast); "" is LCM's default udpm URL. DrakeLcm itself only prints an error for
    another one and goes on talking to nobody: InputError instead."""
    if url == "" or url.startswith("memq://"):
        return
    match = re.fullmatch(r"udpm://(\d{1,3}(?:\.\d{1,3}){3}):(\d{1,5})(\?.*)?", url)
    if match is None:
        raise InputError(source, field, f"unknown LCM URL {url!r} (memq:// or "
                         f"udpm://ADDRESS:PORT[?ttl=N], e.g. udpm://239.255.76.67:7667?ttl=0)")
    octets, port = [int(o) for o in match.group(1).split(".")], int(match.group(2))
    if not (224 <= octets[0] <= 239 and max(octets) <= 255 and 0 < port < 65536):
        raise InputError(source, field, f"{url!r}: udpm needs a multicast IPv4 address "
                         f"(224.0.0.0–239.255.255.255) and a port in 1–65535")


def _validate_lcm(s: Scenario, source: str) -> None:
    m = s.lcm
    check_lcm_url(m.url, source, "lcm.url")
    if m.control_mode not in LCM_CONTROL_MODES:
        raise InputError(source, "lcm.control_mode",
                         f"must be one of {', '.join(LCM_CONTROL_MODES)}, got {m.control_mode!r}")
    if m.control_mode in ("position", "torque") and s.controller.type == "braking_qp":
        raise InputError(source, "lcm.control_mode",
                         f"{m.control_mode} needs controller.type pd or erg (the braking QP "
                         "commands joint velocities)")
    if m.control_mode == "velocity" and s.controller.type != "braking_qp":
        raise InputError(source, "lcm.control_mode",
                         "velocity needs controller.type braking_qp (the others command torque)")
    step = s.plant.time_step
    for name in ("max_status_age", "obstacles_period"):
        if not getattr(m, name) > 0:
            raise InputError(source, f"lcm.{name}", f"must be > 0, got {getattr(m, name)!r}")
    if m.max_status_age < 2 * step:
        raise InputError(source, "lcm.max_status_age",
                         f"must be at least two plant periods ({2 * step:g} s): a message "
                         f"takes one period across the seam")
    if not step / 2 <= m.command_latency <= s.erg.period - step:
        raise InputError(source, "lcm.command_latency",
                         f"must be in [half a plant period, erg.period − a plant period] = "
                         f"[{step / 2:g}, {s.erg.period - step:g}] s (sent half a period "
                         f"before it is used, before the next status is drained), got "
                         f"{m.command_latency!r}")
    if not (m.max_command_lateness >= 0 and math.isfinite(m.max_command_lateness)):
        raise InputError(source, "lcm.max_command_lateness",
                         f"must be finite and >= 0, got {m.max_command_lateness!r}")
    d = m.driver
    if not (d.expire_sec >= 0 and math.isfinite(d.expire_sec)):
        raise InputError(source, "lcm.driver.expire_sec", f"must be >= 0, got {d.expire_sec!r}")
    if d.expire_sec < 2 * step and m.control_mode in ("torque", "velocity"):
        raise InputError(source, "lcm.driver.expire_sec",
                         f"must be at least two plant periods ({2 * step:g} s) in "
                         f"{m.control_mode} mode: a command takes one period to arrive")
    for name in ("low_pass_freq", "diff_low_pass_freq", "joint_torque_limit",
                 "torque_kp_scale", "torque_kd_scale"):
        _positive(source, f"lcm.driver.{name}", getattr(d, name))
    for name in ("torque_coriolis_scale", "torque_inertia_scale"):
        if not (getattr(d, name) >= 0 and math.isfinite(getattr(d, name))):
            raise InputError(source, f"lcm.driver.{name}", f"must be >= 0, got {getattr(d, name)!r}")
    if m.control_mode in ("auto", "position") and s.controller.type != "braking_qp":
        # The governor models the driver's loop as PD+g on the commanded q: nothing else.
        exact = (("low_pass_freq", d.low_pass_freq >= 1000.0, ">= 1000 (its filter off)"),
                 ("torque_coriolis_scale", d.torque_coriolis_scale == 0, "0"),
                 ("torque_inertia_scale", d.torque_inertia_scale == 0, "0"),
                 ("torque_zero_desired_velocity", d.torque_zero_desired_velocity, "true"))
        for name, ok, wanted in exact:
            if not ok:
                raise InputError(source, f"lcm.driver.{name}",
                                 f"must be {wanted} in position mode: the governor models the "
                                 f"driver's 1 kHz loop as PD+g on the commanded q")
    for name in ("status_channel", "command_channel", "obstacles_channel"):
        if not getattr(m, name):
            raise InputError(source, f"lcm.{name}", "must not be empty")
    if len({m.status_channel, m.command_channel, m.obstacles_channel}) != 3:
        raise InputError(source, "lcm", "status, command and obstacles channels must differ")


def _validate_initial_gravity(s: Scenario, source: str, limits) -> None:
    """The simulated arm must be able to hold itself at robot.initial_q: no controller can
    keep a start whose gravity torque exceeds the limits (the arm falls from t = 0)."""
    plant = make_panda_plant(payload=s.robot.payload, payload_kg=s.robot.payload_kg,
                             mismatch=PlantMismatch.of(s.robot))
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.asarray(s.robot.initial_q, float))
    ratio = np.abs(plant.CalcGravityGeneralizedForces(context)) / limits.tau_max
    j = int(np.argmax(ratio))
    if ratio[j] > 1.0:
        raise InputError(source, "robot.initial_q",
                         f"gravity needs {ratio[j] * limits.tau_max[j]:.1f} N·m at joint {j + 1} "
                         f"to hold it, above its {limits.tau_max[j]:g} N·m limit (robot.payload "
                         f"{s.robot.payload}, payload_kg {s.robot.payload_kg})")


BASE_TOLERANCE = 0.005  # [m] how far a static obstacle may reach into the fixed base's hull


def _validate_fixed_base(s: Scenario, source: str) -> None:
    """The world must leave room for the robot's fixed base: panda_link0 is out of every
    obstacle constraint (it cannot move), so a static obstacle cutting its hull by more than
    BASE_TOLERANCE is a world the robot cannot stand in, not one it can be kept safe in. A
    table under the robot is a wall with normal [0, 0, -1] and offset 0 (the base's hull
    reaches 0.03 mm below its mounting plane)."""
    if s.controller.type == "braking_qp" and s.obstacles.walls:
        raise InputError(source, "obstacles.walls",
                         "the braking_qp controller keeps no walls (Joseph et al.'s QP bounds "
                         "the joint speeds by the braking capability and the separation from "
                         "people only): they would not be kept; controller.type erg keeps them")
    depths = fixed_base_depths(ObstacleSet.from_config(s.obstacles))
    for kind, values in depths.items():
        for j, depth in enumerate(values):
            if depth > BASE_TOLERANCE:
                hint = (" (a table under the robot: normal [0, 0, -1], offset 0)"
                        if kind == "walls" else "")
                raise InputError(source, f"obstacles.{kind}[{j}]",
                                 f"cuts the robot's fixed base (panda_link0) by {depth:.3f} m: "
                                 f"the base stands there{hint}")


def fixed_base_depths(obstacles: ObstacleSet) -> dict[str, list[float]]:
    """How deep [m] each static obstacle reaches into the fixed base's hull (<= 0: clear),
    per kind: walls by their deepest base vertex; spheres and cylinders by their deepest
    base vertex or their centre / axis inside the hull (a small one entirely inside covers
    no vertex)."""
    vertices, _ = base_hull()
    depths = {"walls": [float(np.max(vertices @ w[:3] - w[3])) for w in obstacles.walls],
              "spheres": [max(float(np.max(c[3] - np.linalg.norm(vertices - c[:3], axis=1))),
                              float(depth_in_base(c[:3])) + c[3])
                          for c in obstacles.spheres]}
    along = np.linspace(0.0, 1.0, 41)[:, None]
    cylinders = []
    for c in obstacles.cylinders:
        a, b, r = c[:3], c[3:6], c[6]
        axis = (b - a) / max(float(np.linalg.norm(b - a)), 1e-12)
        lam = np.clip((vertices - a) @ axis, 0.0, float(np.linalg.norm(b - a)))
        to_axis = np.linalg.norm(vertices - (a + lam[:, None] * axis), axis=1)
        cylinders.append(max(float(np.max(r - to_axis)),
                             float(np.max(depth_in_base(a + along * (b - a)))) + r))
    depths["cylinders"] = cylinders
    return depths


def _validate_initial_clearance(s: Scenario, source: str, limits) -> None:
    """Static obstacles must not already contain the initial configuration's links.

    With erg.dsm_static_margins the DSM enforces the constraints tightened by δ, so the
    initial configuration must also respect δ (else Δ = 0 from the start: q_v never moves).
    """

    static = s.controller.type == "erg" and s.erg.dsm_static_margins
    margin = {kind: getattr(s.erg, f"delta_{kind[0]}") if static else 0.0
              for kind in ("walls", "spheres", "cylinders")}
    if static:
        q0 = np.asarray(s.robot.initial_q, float)
        room = np.minimum(q0 - limits.q_min, limits.q_max - q0)
        j = int(np.argmin(room))
        if room[j] < s.erg.delta_q:
            raise InputError(source, f"robot.initial_q[{j}]",
                                f"is {room[j]:.3f} rad from its limit, inside erg.delta_q = "
                                f"{s.erg.delta_q:g} (erg.dsm_static_margins is on)")
    obstacles = ObstacleSet.from_config(s.obstacles)
    if not any(obstacles.counts):
        return
    bodies = [("the robot's body", robot_body(s.robot))]
    if (s.robot.body == "franka" and s.robot.controller_payload is not None
            and s.robot.controller_payload != s.robot.payload):
        # The controller's model lacks (or differs from) what the simulated arm carries.
        bodies.append((f"the simulated payload {s.robot.payload}", moving_part(
            make_body("franka", payload=s.robot.payload))))
    for label, body in bodies:
        _check_start_clearance(s, source, obstacles, body, label, margin)


def _check_start_clearance(s, source, obstacles, body, label, margin) -> None:
    P, _ = point_jacobians(ChainModel.from_body(make_panda_plant(), body),
                           np.asarray(s.robot.initial_q, float))
    checks = (
        ("walls", obstacles.walls, lambda rows: wall_clearance(P, rows, body.point_radii).min(axis=0)),
        ("spheres", obstacles.spheres, lambda rows: sphere_distances(P, rows, body).min(axis=0)),
        ("cylinders", obstacles.cylinders, lambda rows: cylinder_distances(P, rows, body).min(axis=0)),
    )
    for kind, rows, clearance in checks:
        if len(rows) == 0:
            continue
        values = clearance(rows)
        j = int(np.argmin(values))
        if values[j] < 0:
            raise InputError(source, f"obstacles.{kind}[{j}]",
                                f"already intersects the robot at robot.initial_q "
                                f"(clearance {values[j]:.3f} m to {label}, robot.body: {s.robot.body})")
        if values[j] < margin[kind]:
            raise InputError(source, f"obstacles.{kind}[{j}]",
                                f"is {values[j]:.3f} m from the robot at robot.initial_q, inside "
                                f"erg.delta_{kind[0]} = {margin[kind]:g} (erg.dsm_static_margins is on)")


def _validate_braking(b: BrakingConfig, source: str, implementation: str) -> None:
    for name in ("period", "human_speed", "sensor_period", "k_reg", "omega_reg", "headroom",
                 "interface_bandwidth", "cloud_points"):
        _positive(source, f"braking.{name}", getattr(b, name))
    for name in ("range_horizon", "max_rate_increase"):
        if getattr(b, name) is not None:
            _positive(source, f"braking.{name}", getattr(b, name))
    if b.range_horizon is not None and b.range_horizon < b.period:
        raise InputError(source, "braking.range_horizon",
                         f"must be at least the period {b.period:g} s, got {b.range_horizon!r}")
    for name in ("acquisition_time", "response_time"):
        if getattr(b, name) < 0:
            raise InputError(source, f"braking.{name}", f"must be >= 0, got {getattr(b, name)!r}")
    samples = b.acquisition_time / b.sensor_period
    if b.acquisition_time > 0 and abs(samples - round(samples)) > 1e-9:
        raise InputError(source, "braking.acquisition_time",
                            f"must be a multiple of sensor_period {b.sensor_period:g} s")
    _vector(source, "braking.kp", b.kp, 6, positive=True)
    if b.time_scaling not in TIME_SCALING_RULES:
        raise InputError(source, "braking.time_scaling", f"unknown rule {b.time_scaling!r} "
                                                         f"(known: {', '.join(TIME_SCALING_RULES)})")
    if b.separation not in SEPARATION_MODES:
        raise InputError(source, "braking.separation", f"unknown mode {b.separation!r} "
                                                       f"(known: {', '.join(SEPARATION_MODES)})")
    if b.solver not in SOLVERS:
        raise InputError(source, "braking.solver",
                         f"unknown solver {b.solver!r} (known: {', '.join(SOLVERS)})")
    if b.solver != "fast" and implementation == COMPILED:
        raise InputError(source, "braking.solver", f"{b.solver!r} needs implementation: oracle "
                                                   "(the compiled tick has the fast solver)")
    if b.capability not in CAPABILITIES:
        raise InputError(source, "braking.capability",
                         f"unknown capability {b.capability!r} (known: {', '.join(CAPABILITIES)})")
    t = b.trajectory
    if t.start is not None:
        _vector(source, "braking.trajectory.start", t.start, 3)
    for name in ("acceleration", "speed"):
        _positive(source, f"braking.trajectory.{name}", getattr(t, name))
    if t.length == 0:
        raise InputError(source, "braking.trajectory.length", "must not be 0")


def _validate_erg(e: ErgConfig, source: str) -> None:
    for name in ("period", "kappa_scale", "eta", "prediction_dt", "e_term", "kappa_tau",
                 "kappa_q", "kappa_qd", "kappa_ee", "kappa_e", "eta_w", "kappa_w", "eta_s",
                 "kappa_s", "eta_c", "kappa_c"):
        _positive(source, f"erg.{name}", getattr(e, name))
    if e.prediction_steps < 1:
        raise InputError(source, "erg.prediction_steps", f"must be >= 1, got {e.prediction_steps}")
    horizon = e.prediction_dt * e.prediction_steps
    if e.period > horizon + 1e-12:
        raise InputError(source, "erg.period",
                            f"the prediction horizon {horizon:g} s must cover one period {e.period:g} s")
    if not 0 <= e.dsm_tightening < 1:
        raise InputError(source, "erg.dsm_tightening", f"must be in [0, 1), got {e.dsm_tightening!r}")
    for i, name in enumerate(e.payload_hypotheses):
        if name not in payload_names():
            raise InputError(source, f"erg.payload_hypotheses[{i}]",
                                f"unknown payload {name!r} (known: {', '.join(payload_names())})")
    for name in ("torque", "joint_range", "joint_speed", "ee_speed", "obstacle"):
        if getattr(e.guard_margins, name) < 0:
            raise InputError(source, f"erg.guard_margins.{name}", "must be >= 0")
    h = e.human_safety
    if h.mode not in HUMAN_MODES:
        raise InputError(source, "erg.human_safety.mode",
                         f"unknown mode {h.mode!r} (known: {', '.join(HUMAN_MODES)})")
    if h.delta_term not in DELTA_TERMS:
        raise InputError(source, "erg.human_safety.delta_term",
                         f"unknown term {h.delta_term!r} (known: {', '.join(DELTA_TERMS)})")
    for name in ("speed", "rest_speed", "kappa"):
        _positive(source, f"erg.human_safety.{name}", getattr(h, name))
    if not 0 <= h.speed_margin < h.rest_speed:
        raise InputError(source, "erg.human_safety.speed_margin",
                         f"must be in [0, rest_speed = {h.rest_speed:g}), got {h.speed_margin!r}")
    if h.energy_margin < 0:
        raise InputError(source, "erg.human_safety.energy_margin", "must be >= 0")
    if e.guard not in GUARDS:
        raise InputError(source, "erg.guard", f"unknown guard {e.guard!r} (known: {', '.join(GUARDS)})")
    f = e.failsafe
    for name in ("beta", "torque_fraction", "horizon", "hold_horizon", "hold_budget",
                 "rest_displacement"):
        _positive(source, f"erg.failsafe.{name}", getattr(f, name))
    for name in ("beta", "torque_fraction"):
        if getattr(f, name) > 1:
            raise InputError(source, f"erg.failsafe.{name}", f"must be <= 1, got {getattr(f, name)!r}")
    for name in ("horizon", "hold_horizon"):
        if getattr(f, name) < e.period:
            raise InputError(source, f"erg.failsafe.{name}",
                             f"must cover one ERG period {e.period:g} s, got {getattr(f, name)!r}")
    if e.guard_extension_steps < 0:
        raise InputError(source, "erg.guard_extension_steps",
                            f"must be >= 0, got {e.guard_extension_steps}")
    if e.max_step_halvings < 0:
        raise InputError(source, "erg.max_step_halvings", "must be >= 0")
    for kind in ("q", "w", "s", "c"):
        delta, zeta = getattr(e, f"delta_{kind}"), getattr(e, f"zeta_{kind}")
        if delta < 0:
            raise InputError(source, f"erg.delta_{kind}", f"must be >= 0, got {delta!r}")
        if not zeta > delta:
            raise InputError(source, f"erg.zeta_{kind}",
                                f"the influence margin must exceed delta_{kind} = {delta!r}, "
                                f"got {zeta!r}")
