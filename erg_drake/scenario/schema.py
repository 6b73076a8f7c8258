"""The scenario schema: dataclasses only (loaded by erg_drake.scenario.load).

Each field's comment or docstring says what it means and its unit; defaults are the
values in force when a scenario file does not set the field.
"""


import dataclasses as dc
import math
import typing

# Seed 000 §V-C: the initial configuration of every experiment.
PAPER_Q0 = [0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4]

CONTROLLER_TYPES = ("pd", "erg", "braking_qp")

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
