"""Scenario schema: dataclasses loaded with Drake's `yaml_load_typed`, then validated.

Every error names the file, the field and the problem in one line, e.g.
``diagrams/x.yaml: robot.initial_q: expected 7 values, got 6``.
"""


import dataclasses as dc
import math
import re
import typing
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from erg_drake.errors import InputError
from erg_drake.robot import NUM_JOINTS, NO_PAYLOAD, payload_names

# Seed 000 §V-C: the initial configuration of every experiment.
PAPER_Q0 = [0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4]
CONTROLLER_TYPES = ("pd", "erg", "braking_qp")


class ScenarioError(InputError):
    """A bad scenario or sweep file: `str()` is the one-line "file: field: problem" message."""


@dc.dataclass
class RobotConfig:
    # Payload variant welded to the flange (models/payloads/*.urdf, or "none").
    payload: str = "flange_mass_2p5kg"
    # Overrides the variant's mass [kg] (inertia scaled with it).
    payload_kg: typing.Optional[float] = None
    # The controller's model of the payload; None: the same as the simulated one.
    controller_payload: typing.Optional[str] = None
    controller_payload_kg: typing.Optional[float] = None
    initial_q: list[float] = dc.field(default_factory=lambda: list(PAPER_Q0))
    # Capsule radius per link segment [m]; None: the model file's radii; zeros: the paper.
    segment_radii: typing.Optional[list[float]] = None


@dc.dataclass
class ControllerConfig:
    type: str = "pd"
    # PD+g gains of seed 000 §V-B (eq. 9) [N·m/rad], [N·m·s/rad].
    kp: list[float] = dc.field(default_factory=lambda: [120.0, 120.0, 120.0, 100.0, 50.0, 45.0, 15.0])
    kd: list[float] = dc.field(default_factory=lambda: [8.0, 8.0, 8.0, 5.0, 2.0, 2.0, 1.0])


@dc.dataclass
class ErgTerms:
    """Which margins enter the dynamic safety margin (seed 000 eqs. 33, 41)."""

    torque: bool = True
    joint_range: bool = True
    joint_speed: bool = True
    ee_speed: bool = True
    wall: bool = True
    sphere: bool = True
    cylinder: bool = True
    terminal_energy: bool = True


@dc.dataclass
class GuardMargins:
    """How far inside each limit the step guard keeps its prediction (not Δ itself).

    The prediction runs at 2 ms and applies q_v at once; the 1 kHz plant applies it one
    period later. On 1,000 random cases a guard with zero margins let 0.1-3 mm/mrad and
    2e-4 rad/s slip past the joint range, walls, cylinders and EE speed.
    """

    torque: float = 0.5         # [N·m]
    joint_range: float = 0.005  # [rad]
    joint_speed: float = 0.02   # [rad/s]
    ee_speed: float = 0.01      # [m/s] and [rad/s]
    obstacle: float = 0.003     # [m] walls, spheres, cylinders


@dc.dataclass
class ErgConfig:
    """Trajectory-based ERG parameters (seed 000 §IV-B, §V-B..E defaults)."""

    period: float = 0.01
    # Multiplies every κ. The authors' code advanced q_v by ρΔ·1 ms once per 10 ms tick, so
    # the printed κ assume q̇_v = ρΔ/10: the paper experiments set 0.1 here.
    kappa_scale: float = 1.0
    eta: float = 0.05
    prediction_dt: float = 0.002
    prediction_steps: int = 100
    e_term: float = 12.0
    kappa_tau: float = 9.0
    delta_q: float = 0.1
    zeta_q: float = 0.15
    kappa_q: float = 115.0
    kappa_qd: float = 70.0
    kappa_ee: float = 70.0
    kappa_e: float = 7.5
    eta_w: float = 1e-3
    delta_w: float = 0.01
    zeta_w: float = 0.25
    kappa_w: float = 100.0
    eta_s: float = 1e-3
    delta_s: float = 0.01
    zeta_s: float = 0.40
    kappa_s: float = 150.0
    eta_c: float = 1e-3
    delta_c: float = 0.01
    zeta_c: float = 0.40
    kappa_c: float = 150.0
    terms: ErgTerms = dc.field(default_factory=ErgTerms)
    # Robustness to model mismatch (off by default, as in the paper, whose δ act in
    # the NF only): the DSM enforces the joint range shrunk and the obstacles grown by the static
    # safety margins delta_q/w/s/c, and the torque, joint-speed and EE-speed limits
    # tightened by the fraction dsm_tightening.
    dsm_static_margins: bool = False
    dsm_tightening: float = 0.0
    # Payloads the plant may carry besides the controller's model (names as in
    # robot.payload): Δ is the smallest over the model and a rollout of each, with the
    # controller's gravity compensation (erg_drake.erg.governor). Each costs a rollout.
    payload_hypotheses: list[str] = dc.field(default_factory=list)
    # Accept a step of q_v only if the rollout from the new q_v keeps every margin >= 0
    # (halving the step up to `max_step_halvings` times, else holding q_v).
    step_guard: bool = True
    max_step_halvings: int = 4
    # The guard also checks margins this many prediction steps beyond T (0.4 s more),
    # because {V <= e_term} need not be constraint-admissible. 0: only the horizon T.
    guard_extension_steps: int = 200
    guard_margins: GuardMargins = dc.field(default_factory=GuardMargins)
    # Rollout implementation: "fast" (compiled chain model) or "drake" (pydrake reference).
    predictor: str = "fast"


@dc.dataclass
class BrakingTrajectory:
    """Seed 001's task: out along the base Y axis and back, trapezoidal profiles."""

    # Start point [m]; None: the flange at robot.initial_q (orientation: the flange's there).
    start: typing.Optional[list[float]] = None
    length: float = 0.5          # [m] along +Y (negative: −Y)
    acceleration: float = 0.8    # [m/s²]
    speed: float = 0.6           # [m/s]
    dwell: float = 0.0           # [s] at each end
    cyclic: bool = True


@dc.dataclass
class BrakingConfig:
    """Braking-capability joint-velocity QP (seed 001), paper defaults (§IV, eq. 11)."""

    period: float = 0.001            # Δt [s]
    human_speed: float = 1.6         # v_h [m/s] (ISO 13855)
    acquisition_time: float = 0.03   # t_acq [s]; also the sensor's delay
    # t_resp [s]: one more delay in eq. (4), for the lag of the joint-velocity interface
    # behind a decelerating command (0: eq. 4 as printed; erg_drake.braking.capability).
    response_time: float = 0.0
    sensor_period: float = 0.01      # [s] (100 Hz, a motion-capture rate; a depth camera: 0.03)
    kp: list[float] = dc.field(default_factory=lambda: [20.0, 20.0, 20.0, 40.0, 40.0, 40.0])
    k_reg: float = 5.0
    omega_reg: float = 1e-7
    time_scaling: str = "feasible"   # "feasible", "capability" or "none"
    headroom: float = 0.8
    range_horizon: float = 0.02      # [s], see erg_drake.braking.velocity_qp
    separation: str = "workspace"    # the paper's ellipse/circle, or "capsules" (exact 3D)
    interface_bandwidth: float = 250.0  # [1/s] of the joint-velocity interface
    trajectory: BrakingTrajectory = dc.field(default_factory=BrakingTrajectory)


@dc.dataclass
class Pose:
    xyz: list[float] = dc.field(default_factory=lambda: [0.4, 0.0, 0.4])
    rpy_deg: list[float] = dc.field(default_factory=lambda: [180.0, 0.0, 0.0])


@dc.dataclass
class Reference:
    """A step of the reference at time t [s]: a joint configuration q or an EE pose."""

    t: float = 0.0
    q: typing.Optional[list[float]] = None
    pose: typing.Optional[Pose] = None


@dc.dataclass
class PlateWaypoint:
    t: float = 0.0
    xyz: list[float] = dc.field(default_factory=lambda: [0.3, 0.0, 0.34])
    rpy_deg: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, -45.0])


@dc.dataclass
class PlateConfig:
    """Seed 000 §V-D2: the EE reference follows a hand-held plate, `offset` [m] along its
    normal (the flange faces the plate). Waypoints are joined by minimum-jerk/slerp."""

    waypoints: list[PlateWaypoint] = dc.field(default_factory=list)
    offset: float = 0.25


@dc.dataclass
class Wall:
    """Half-space c·p <= d allowed (seed 000 eq. 6); c the unit normal into the wall."""

    normal: list[float] = dc.field(default_factory=lambda: [1.0, 0.0, 0.0])
    offset: float = 0.5


@dc.dataclass
class Sphere:
    center: list[float] = dc.field(default_factory=lambda: [0.5, 0.0, 0.5])
    radius: float = 0.1


@dc.dataclass
class Cylinder:
    """A capsule-ended cylinder from p0 to p1 (seed 000 eq. 8)."""

    p0: list[float] = dc.field(default_factory=lambda: [0.5, 0.0, 0.3])
    p1: list[float] = dc.field(default_factory=lambda: [0.5, 0.0, 0.7])
    radius: float = 0.05


@dc.dataclass
class Obstacles:
    walls: list[Wall] = dc.field(default_factory=list)
    spheres: list[Sphere] = dc.field(default_factory=list)
    cylinders: list[Cylinder] = dc.field(default_factory=list)


@dc.dataclass
class HumanKeyframe:
    """Key points [m] of the human at time t [s] (torso_top/bottom, hand optional)."""

    t: float = 0.0
    head: list[float] = dc.field(default_factory=lambda: [0.9, 0.0, 0.9])
    shoulder: list[float] = dc.field(default_factory=lambda: [0.8, -0.2, 0.6])
    elbow: list[float] = dc.field(default_factory=lambda: [0.6, -0.2, 0.45])
    wrist: list[float] = dc.field(default_factory=lambda: [0.45, -0.1, 0.45])


@dc.dataclass
class HumanApproach:
    """One approach/hold/retreat of the standing pose, min-jerk with this peak speed."""

    t_start: float = 0.0
    direction: list[float] = dc.field(default_factory=lambda: [-1.0, 0.0, 0.0])
    distance: float = 0.3       # [m]
    speed: float = 1.6          # peak [m/s]
    hold: float = 1.0           # [s]
    retreat_speed: typing.Optional[float] = None
    # Key points that move (default: all).
    moving: typing.Optional[list[str]] = None


@dc.dataclass
class HumanStanding:
    """A standing person (erg_drake.humans.standing_human): right shoulder, facing."""

    shoulder: list[float] = dc.field(default_factory=lambda: [0.85, -0.15, 0.6])
    facing: list[float] = dc.field(default_factory=lambda: [-1.0, 0.0, 0.0])
    arm_direction: typing.Optional[list[float]] = None


@dc.dataclass
class HumanConfig:
    """A moving human: scripted (keyframes, or approaches of a standing pose) or recorded.

    Recorded motion: `file` (.c3d or .csv; relative to the scenario file, else to
    diagrams/) with `mapping` "box_lift" (the shipped trial's markers) or "direct"
    (markers named head, shoulder, elbow, wrist), placed by the rigid transform
    (`rpy_deg`, `xyz`) from the capture frame to the robot base.
    """

    keyframes: list[HumanKeyframe] = dc.field(default_factory=list)
    standing: typing.Optional[HumanStanding] = None
    approaches: list[HumanApproach] = dc.field(default_factory=list)
    file: typing.Optional[str] = None
    mapping: str = "direct"
    marker_prefix: typing.Optional[str] = None
    rpy_deg: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])
    xyz: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])
    wrist_offset: float = 0.0
    hold_time: float = 0.1
    time_offset: float = 0.0
    head_radius: float = 0.10
    arm_radius: float = 0.05
    speed_bound: float = 2.0


@dc.dataclass
class FaultsConfig:
    """Model mismatch, off by default (erg_drake.faults)."""

    friction: bool = False              # Gaz et al.'s joint friction on the plant
    friction_scale: float = 1.0
    noise_q: float = 0.0                # σ of the measured q [rad]
    noise_v: float = 0.0                # σ of the measured q̇ [rad/s]
    noise_seed: int = 0
    actuation_delay_steps: int = 0      # plant periods between command and plant
    # Obstacle sensing (erg_drake.sensing): on when obstacle_period > 0.
    obstacle_period: float = 0.0        # [s] between captures (0: perfect, instantaneous)
    obstacle_latency: float = 0.0       # [s] from capture to delivery
    obstacle_noise: float = 0.0         # σ on sphere centres / cylinder ends [m]
    obstacle_drop_rate: float = 0.0     # probability that a capture is lost
    obstacle_freeze_after: typing.Optional[float] = None  # [s]: no capture afterwards
    obstacle_seed: int = 0
    # Old data are inflated by this speed × age [m/s]; beyond max age the ERG holds q_v and
    # the braking QP's obstacles keep growing (it stops along its braking capability).
    obstacle_speed_bound: float = 2.0
    obstacle_max_age: float = 0.2       # [s]


@dc.dataclass
class PlantConfig:
    time_step: float = 0.001
    # Joint position limits in the simulated plant: off so that a violation shows in the
    # log instead of being hidden behind a hard stop (see DESIGN.md).
    position_limits: bool = False
    # A Franka-like reflex: stop the run when the commanded torque, a joint speed or the EE
    # speed exceeds its hardware limit (the log up to then is still written).
    reflex: bool = False


@dc.dataclass
class VisualizationConfig:
    # Publish period of the Meshcat recording [s].
    publish_period: float = 0.02
    ghost: bool = True


@dc.dataclass
class Scenario:
    name: str = "scenario"
    description: str = ""
    duration: float = 5.0
    robot: RobotConfig = dc.field(default_factory=RobotConfig)
    controller: ControllerConfig = dc.field(default_factory=ControllerConfig)
    erg: ErgConfig = dc.field(default_factory=ErgConfig)
    braking: BrakingConfig = dc.field(default_factory=BrakingConfig)
    references: list[Reference] = dc.field(default_factory=list)
    # A moving end-effector pose reference; replaces `references` (turned into q_r by IK).
    plate: typing.Optional[PlateConfig] = None
    obstacles: Obstacles = dc.field(default_factory=Obstacles)
    humans: list[HumanConfig] = dc.field(default_factory=list)
    faults: FaultsConfig = dc.field(default_factory=FaultsConfig)
    plant: PlantConfig = dc.field(default_factory=PlantConfig)
    visualization: VisualizationConfig = dc.field(default_factory=VisualizationConfig)


# ---------------------------------------------------------------------------------------
# Structural check of the raw YAML against the schema, for errors that name the field.


def _type_name(tp) -> str:
    return getattr(tp, "__name__", str(tp))


# YAML 1.1 (PyYAML) reads an exponent without a dot, such as 1e9, as a string; YAML 1.2
# and every user read it as a number.
_DECIMAL = re.compile(r"[-+]?(\.[0-9]+|[0-9][0-9_]*(\.[0-9_]*)?)([eE][-+]?[0-9]+)?")


def _number(node):
    """A YAML number in any spelling as int or float; None if `node` is not one."""
    if isinstance(node, bool):
        return None
    if isinstance(node, (int, float)):
        return node
    if isinstance(node, str) and _DECIMAL.fullmatch(node.strip()):
        return float(node.strip().replace("_", ""))
    return None


def _check_node(node, schema, field: str, source: str):
    """`node` checked against `schema`, with numbers normalized; raises ScenarioError."""
    origin = typing.get_origin(schema)
    if origin is typing.Union:
        options = [a for a in typing.get_args(schema) if a is not type(None)]
        if node is None:
            return None
        return _check_node(node, options[0], field, source)
    if dc.is_dataclass(schema):
        if not isinstance(node, dict):
            raise ScenarioError(source, field or "(top level)",
                                f"expected a mapping, got {type(node).__name__}")
        hints = typing.get_type_hints(schema)
        out = {}
        for key, value in node.items():
            sub = f"{field}.{key}" if field else str(key)
            if key not in hints:
                known = ", ".join(hints)
                raise ScenarioError(source, sub, f"unknown key (known: {known})")
            out[key] = _check_node(value, hints[key], sub, source)
        return out
    if origin is list:
        if not isinstance(node, list):
            raise ScenarioError(source, field, f"expected a list, got {node!r}")
        (item,) = typing.get_args(schema)
        return [_check_node(value, item, f"{field}[{i}]", source) for i, value in enumerate(node)]
    if schema is float:
        number = _number(node)
        if number is None:
            raise ScenarioError(source, field, f"expected a number, got {node!r}")
        if not math.isfinite(number):
            raise ScenarioError(source, field, f"must be finite, got {node!r}")
        return float(number)
    if schema is int:
        number = _number(node)
        if number is None or not math.isfinite(number) or number != int(number):
            raise ScenarioError(source, field, f"expected an integer, got {node!r}")
        return int(number)
    if schema is bool:
        if not isinstance(node, bool):
            raise ScenarioError(source, field, f"expected true or false, got {node!r}")
        return node
    if schema is str:
        if not isinstance(node, str):
            raise ScenarioError(source, field, f"expected a string, got {node!r}")
        return node
    raise TypeError(f"unsupported schema type {_type_name(schema)} at {field}")


# ---------------------------------------------------------------------------------------
# Semantic validation.


def _vector(source, field, values, size=None, positive=False, nonnegative=False):
    array = np.asarray(values, dtype=float)
    if size is not None and array.shape != (size,):
        raise ScenarioError(source, field, f"expected {size} values, got {array.size}")
    if not np.all(np.isfinite(array)):
        raise ScenarioError(source, field, "values must be finite")
    if positive and np.any(array <= 0):
        raise ScenarioError(source, field, f"values must be > 0, got {list(values)}")
    if nonnegative and np.any(array < 0):
        raise ScenarioError(source, field, f"values must be >= 0, got {list(values)}")
    return array


def _positive(source, field, value):
    if not value > 0:
        raise ScenarioError(source, field, f"must be > 0, got {value!r}")


def validate(scenario: Scenario, source: str = "<scenario>") -> None:
    """Raises ScenarioError on values a simulation cannot run with."""
    from erg_drake.robot import default_segments, make_panda_plant, panda_limits

    s = scenario
    _positive(source, "duration", s.duration)
    r = s.robot
    known = payload_names()
    for field, name in (("robot.payload", r.payload),
                        ("robot.controller_payload", r.controller_payload)):
        if name is not None and name not in known:
            raise ScenarioError(source, field, f"unknown payload {name!r} (known: {known})")
    for field, kg, name in (("robot.payload_kg", r.payload_kg, r.payload),
                            ("robot.controller_payload_kg", r.controller_payload_kg,
                             r.controller_payload or r.payload)):
        if kg is not None:
            _positive(source, field, kg)
            if name == NO_PAYLOAD:
                raise ScenarioError(source, field, "set, but the payload is 'none'")
    q0 = _vector(source, "robot.initial_q", r.initial_q, NUM_JOINTS)
    segments = default_segments()
    if r.segment_radii is not None:
        _vector(source, "robot.segment_radii", r.segment_radii, len(segments.radii),
                nonnegative=True)

    c = s.controller
    if c.type not in CONTROLLER_TYPES:
        raise ScenarioError(source, "controller.type",
                            f"unknown type {c.type!r} (known: {', '.join(CONTROLLER_TYPES)})")
    _vector(source, "controller.kp", c.kp, NUM_JOINTS, positive=True)
    _vector(source, "controller.kd", c.kd, NUM_JOINTS, positive=True)
    _positive(source, "plant.time_step", s.plant.time_step)
    _positive(source, "visualization.publish_period", s.visualization.publish_period)

    limits = panda_limits(make_panda_plant())
    inside = (q0 >= limits.q_min) & (q0 <= limits.q_max)
    if not np.all(inside):
        j = int(np.argmin(inside))
        raise ScenarioError(source, "robot.initial_q",
                            f"joint {j + 1} = {q0[j]:.4g} rad is outside "
                            f"[{limits.q_min[j]:.4g}, {limits.q_max[j]:.4g}]")

    last_t = -math.inf
    for i, ref in enumerate(s.references):
        field = f"references[{i}]"
        if ref.t < 0 or ref.t < last_t:
            raise ScenarioError(source, f"{field}.t",
                                f"times must be >= 0 and non-decreasing, got {ref.t!r}")
        last_t = ref.t
        if (ref.q is None) == (ref.pose is None):
            raise ScenarioError(source, field, "give exactly one of q or pose")
        if (ref.pose is None) != (s.references[0].pose is None):
            raise ScenarioError(source, field, "joint and pose references cannot be mixed")
        if ref.pose is not None:
            _vector(source, f"{field}.pose.xyz", ref.pose.xyz, 3)
            _vector(source, f"{field}.pose.rpy_deg", ref.pose.rpy_deg, 3)
            continue
        q = _vector(source, f"{field}.q", ref.q, NUM_JOINTS)
        if c.type == "pd":
            # Without a governor the reference goes straight to the PD+g layer.
            outside = (q < limits.q_min) | (q > limits.q_max)
            if np.any(outside):
                j = int(np.argmax(outside))
                raise ScenarioError(
                    source, f"{field}.q",
                    f"joint {j + 1} = {q[j]:.4g} rad is outside the joint range "
                    f"[{limits.q_min[j]:.4g}, {limits.q_max[j]:.4g}] (controller 'pd' has "
                    "no governor to keep it admissible)")

    if s.plate is not None:
        if s.references:
            raise ScenarioError(source, "plate", "give either references or plate, not both")
        if not s.plate.waypoints:
            raise ScenarioError(source, "plate.waypoints", "needs at least one waypoint")
        last = -math.inf
        for i, w in enumerate(s.plate.waypoints):
            if not w.t > last:
                raise ScenarioError(source, f"plate.waypoints[{i}].t", f"times must increase, got {w.t!r}")
            last = w.t
            _vector(source, f"plate.waypoints[{i}].xyz", w.xyz, 3)
            _vector(source, f"plate.waypoints[{i}].rpy_deg", w.rpy_deg, 3)
    for i, wall in enumerate(s.obstacles.walls):
        n = _vector(source, f"obstacles.walls[{i}].normal", wall.normal, 3)
        if np.linalg.norm(n) < 1e-9:
            raise ScenarioError(source, f"obstacles.walls[{i}].normal", "must not be zero")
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
            raise ScenarioError(source, f"faults.{name}", f"must be >= 0, got {getattr(f, name)!r}")
    if f.actuation_delay_steps < 0:
        raise ScenarioError(source, "faults.actuation_delay_steps", "must be >= 0")
    for name in ("obstacle_period", "obstacle_latency", "obstacle_noise", "obstacle_speed_bound"):
        if getattr(f, name) < 0:
            raise ScenarioError(source, f"faults.{name}", f"must be >= 0, got {getattr(f, name)!r}")
    if not 0 <= f.obstacle_drop_rate < 1:
        raise ScenarioError(source, "faults.obstacle_drop_rate", "must be in [0, 1)")
    if f.obstacle_period > 0 and not f.obstacle_max_age > f.obstacle_latency:
        raise ScenarioError(source, "faults.obstacle_max_age",
                            f"must exceed obstacle_latency = {f.obstacle_latency!r}")
    _validate_initial_clearance(s, source, limits)
    if c.type == "erg":
        _validate_erg(s.erg, source)
    if c.type == "braking_qp":
        _validate_braking(s.braking, source)
    if len(s.humans) > 1:
        raise ScenarioError(source, "humans", f"one human per scenario is supported, got {len(s.humans)}")
    for i, human in enumerate(s.humans):
        from erg_drake.humans_config import make_motion

        make_motion(human, source=source, field=f"humans[{i}]")  # reads and checks its file


def _validate_initial_clearance(s: Scenario, source: str, limits) -> None:
    """Static obstacles must not already contain the initial configuration's links.

    With erg.dsm_static_margins the DSM enforces the constraints tightened by δ, so the
    initial configuration must also respect δ (else Δ = 0 from the start: q_v never moves).
    """
    from erg_drake.erg.navigation_field import point_radii
    from erg_drake.erg.predictor import ChainModel, point_jacobians
    from erg_drake.erg.safety_margin import cylinder_distances, sphere_distances
    from erg_drake.geometry import ObstacleSet, wall_clearance
    from erg_drake.robot import default_segments, make_panda_plant

    static = s.controller.type == "erg" and s.erg.dsm_static_margins
    margin = {kind: getattr(s.erg, f"delta_{kind[0]}") if static else 0.0
              for kind in ("walls", "spheres", "cylinders")}
    if static:
        q0 = np.asarray(s.robot.initial_q, float)
        room = np.minimum(q0 - limits.q_min, limits.q_max - q0)
        j = int(np.argmin(room))
        if room[j] < s.erg.delta_q:
            raise ScenarioError(source, f"robot.initial_q[{j}]",
                                f"is {room[j]:.3f} rad from its limit, inside erg.delta_q = "
                                f"{s.erg.delta_q:g} (erg.dsm_static_margins is on)")
    obstacles = ObstacleSet.from_config(s.obstacles)
    if not any(obstacles.counts):
        return
    segments = default_segments(s.robot.segment_radii)
    P, _ = point_jacobians(ChainModel.from_plant(make_panda_plant(), segments.frames),
                           np.asarray(s.robot.initial_q, float))
    checks = (
        ("walls", obstacles.walls, lambda rows: wall_clearance(P, rows, point_radii(segments.radii)).min(axis=0)),
        ("spheres", obstacles.spheres, lambda rows: sphere_distances(P, rows, segments.radii).min(axis=0)),
        ("cylinders", obstacles.cylinders, lambda rows: cylinder_distances(P, rows, segments.radii).min(axis=0)),
    )
    for kind, rows, clearance in checks:
        if len(rows) == 0:
            continue
        values = clearance(rows)
        j = int(np.argmin(values))
        if values[j] < 0:
            raise ScenarioError(source, f"obstacles.{kind}[{j}]",
                                f"already intersects the robot at robot.initial_q "
                                f"(clearance {values[j]:.3f} m with the link radii)")
        if values[j] < margin[kind]:
            raise ScenarioError(source, f"obstacles.{kind}[{j}]",
                                f"is {values[j]:.3f} m from the robot at robot.initial_q, inside "
                                f"erg.delta_{kind[0]} = {margin[kind]:g} (erg.dsm_static_margins is on)")


def _validate_braking(b: BrakingConfig, source: str) -> None:
    for name in ("period", "human_speed", "sensor_period", "k_reg", "omega_reg", "headroom",
                 "range_horizon", "interface_bandwidth"):
        _positive(source, f"braking.{name}", getattr(b, name))
    for name in ("acquisition_time", "response_time"):
        if getattr(b, name) < 0:
            raise ScenarioError(source, f"braking.{name}", f"must be >= 0, got {getattr(b, name)!r}")
    samples = b.acquisition_time / b.sensor_period
    if b.acquisition_time > 0 and abs(samples - round(samples)) > 1e-9:
        raise ScenarioError(source, "braking.acquisition_time",
                            f"must be a multiple of sensor_period {b.sensor_period:g} s")
    _vector(source, "braking.kp", b.kp, 6, positive=True)
    if b.time_scaling not in ("feasible", "capability", "none"):
        raise ScenarioError(source, "braking.time_scaling",
                            f"unknown rule {b.time_scaling!r} (known: feasible, capability, none)")
    if b.separation not in ("workspace", "capsules"):
        raise ScenarioError(source, "braking.separation",
                            f"unknown mode {b.separation!r} (known: workspace, capsules)")
    t = b.trajectory
    if t.start is not None:
        _vector(source, "braking.trajectory.start", t.start, 3)
    for name in ("acceleration", "speed"):
        _positive(source, f"braking.trajectory.{name}", getattr(t, name))
    if t.length == 0:
        raise ScenarioError(source, "braking.trajectory.length", "must not be 0")


def _validate_erg(e: ErgConfig, source: str) -> None:
    for name in ("period", "kappa_scale", "eta", "prediction_dt", "e_term", "kappa_tau",
                 "kappa_q", "kappa_qd", "kappa_ee", "kappa_e", "eta_w", "kappa_w", "eta_s",
                 "kappa_s", "eta_c", "kappa_c"):
        _positive(source, f"erg.{name}", getattr(e, name))
    if e.prediction_steps < 1:
        raise ScenarioError(source, "erg.prediction_steps", f"must be >= 1, got {e.prediction_steps}")
    if e.predictor not in ("fast", "drake"):
        raise ScenarioError(source, "erg.predictor", f"unknown predictor {e.predictor!r} (known: fast, drake)")
    horizon = e.prediction_dt * e.prediction_steps
    if e.period > horizon + 1e-12:
        raise ScenarioError(source, "erg.period",
                            f"the prediction horizon {horizon:g} s must cover one period {e.period:g} s")
    if not 0 <= e.dsm_tightening < 1:
        raise ScenarioError(source, "erg.dsm_tightening", f"must be in [0, 1), got {e.dsm_tightening!r}")
    for i, name in enumerate(e.payload_hypotheses):
        if name not in payload_names():
            raise ScenarioError(source, f"erg.payload_hypotheses[{i}]",
                                f"unknown payload {name!r} (known: {', '.join(payload_names())})")
    for name in ("torque", "joint_range", "joint_speed", "ee_speed", "obstacle"):
        if getattr(e.guard_margins, name) < 0:
            raise ScenarioError(source, f"erg.guard_margins.{name}", "must be >= 0")
    if e.guard_extension_steps < 0:
        raise ScenarioError(source, "erg.guard_extension_steps",
                            f"must be >= 0, got {e.guard_extension_steps}")
    if e.max_step_halvings < 0:
        raise ScenarioError(source, "erg.max_step_halvings", "must be >= 0")
    for kind in ("q", "w", "s", "c"):
        delta, zeta = getattr(e, f"delta_{kind}"), getattr(e, f"zeta_{kind}")
        if delta < 0:
            raise ScenarioError(source, f"erg.delta_{kind}", f"must be >= 0, got {delta!r}")
        if not zeta > delta:
            raise ScenarioError(source, f"erg.zeta_{kind}",
                                f"the influence margin must exceed delta_{kind} = {delta!r}, "
                                f"got {zeta!r}")


# ---------------------------------------------------------------------------------------


def parse_yaml(text: str, source: str):
    """The raw YAML tree of a non-empty document; a syntax error names its line and column."""
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise ScenarioError(source, "", f"YAML syntax error: {where}{problem}") from None
    if raw is None:
        raise ScenarioError(source, "", "the file is empty (no YAML mapping in it)")
    return raw


def load_scenario_text(text: str, source: str = "<string>", base_dir=None) -> Scenario:
    """Parses and validates scenario YAML text; raises ScenarioError.

    Relative human motion files are resolved against `base_dir` (the scenario file's
    folder), else the working directory, else diagrams/.
    """
    tree = _check_node(parse_yaml(text, source), Scenario, "", source)
    try:
        scenario = yaml_load_typed(schema=Scenario, data=yaml.safe_dump(tree))
    except Exception as e:  # structural errors are caught above; keep any other one short
        raise ScenarioError(source, "", str(e).splitlines()[0]) from None
    _resolve_files(scenario, base_dir)
    validate(scenario, source)
    return scenario


def _resolve_files(scenario: Scenario, base_dir) -> None:
    from erg_drake.resources import diagrams_dir

    for human in scenario.humans:
        if human.file is None or Path(human.file).is_absolute():
            continue
        candidates = [Path(base_dir) / human.file] if base_dir is not None else []
        candidates += [Path(human.file), diagrams_dir() / human.file]
        found = next((c for c in candidates if c.exists()), None)
        if found is not None:
            human.file = str(found.resolve())


def read_source(path) -> str:
    """A scenario or sweep file's text; ScenarioError (not found, unreadable, not text)."""
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise ScenarioError(str(path), "", "file not found") from None
    except IsADirectoryError:
        raise ScenarioError(str(path), "", "is a folder, not a YAML file") from None
    except OSError as e:
        raise ScenarioError(str(path), "", f"cannot read: {e.strerror}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(str(path), "", f"not a UTF-8 text file (byte 0x{data[e.start]:02x} "
                                           f"at offset {e.start}); expected scenario YAML") from None
    if "\x00" in text:
        raise ScenarioError(str(path), "", "a binary file (it holds NUL bytes); expected scenario YAML")
    return text


def load_scenario(path) -> Scenario:
    """Loads a scenario file; raises ScenarioError naming the file, field and problem."""
    path = Path(path)
    return load_scenario_text(read_source(path), source=str(path), base_dir=path.parent)


def dump_scenario(scenario: Scenario) -> str:
    """The resolved scenario as YAML (every field, defaults included)."""
    return yaml_dump_typed(scenario)
