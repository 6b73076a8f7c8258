"""References, obstacles and people (`references:`, `plate:`, `obstacles:`, `humans:`).

Dataclasses only. No `from __future__ import annotations`: Drake's typed YAML loader
reads the field types themselves.
"""

import dataclasses as dc
import math  # noqa: F401 (defaults written with math)
import typing  # noqa: F401


@dc.dataclass
class Pose:
    """An end-effector pose: the flange frame (panda_link8) in the robot base frame."""

    xyz: list[float] = dc.field(default_factory=lambda: [0.4, 0.0, 0.4])
    """Flange position in the base frame [m]."""
    rpy_deg: list[float] = dc.field(default_factory=lambda: [180.0, 0.0, 0.0])
    """Flange orientation, roll-pitch-yaw [deg]."""


@dc.dataclass
class Reference:
    """A step of the reference at time t [s]: a joint configuration q or an EE pose."""

    t: float = 0.0
    """[s] when this step starts; non-decreasing, a later step at the same time replaces it."""
    q: typing.Optional[list[float]] = None
    """Joint configuration q_r [rad], 7 values. Give q or pose, the same kind in every step."""
    pose: typing.Optional[Pose] = None
    """An EE pose reference, turned into q_r by the IK every ik_period; the first pose is the
    target from t = 0."""


@dc.dataclass
class PlateWaypoint:
    """The plate's pose at time t, where it is at rest (erg_drake.references.pose)."""

    t: float = 0.0
    """[s]; strictly increasing over the waypoints. The plate holds still before the first
    and after the last."""
    xyz: list[float] = dc.field(default_factory=lambda: [0.3, 0.0, 0.34])
    """Plate centre in the base frame [m]."""
    rpy_deg: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, -45.0])
    """Plate orientation, roll-pitch-yaw [deg] (Drake's RollPitchYaw); its +z is the normal
    along which the flange sits `offset` away, facing the plate."""


@dc.dataclass
class PlateConfig:
    """Merckaert et al. §V-D2: the EE reference follows a hand-held plate, `offset` [m] along its
    normal (the flange faces the plate). Waypoints are joined by minimum-jerk/slerp."""

    waypoints: list[PlateWaypoint] = dc.field(default_factory=list)
    """The plate's poses over time (at least one)."""
    offset: float = 0.25
    """[m] from the plate centre to the flange along the plate normal (the paper's 25 cm)."""


@dc.dataclass
class Wall:
    """Half-space c·p <= d allowed (Merckaert et al. eq. 6); c the unit normal into the wall."""

    normal: list[float] = dc.field(default_factory=lambda: [1.0, 0.0, 0.0])
    """c: the unit normal pointing into the wall (the inadmissible side); its length must be 1."""
    offset: float = 0.5
    """d [m]: the wall's plane is c·p = d."""


@dc.dataclass
class Sphere:
    """A spherical obstacle (Merckaert et al. eq. 7)."""

    center: list[float] = dc.field(default_factory=lambda: [0.5, 0.0, 0.5])
    """Centre c^s [m]."""
    radius: float = 0.1
    """Radius r^s [m]."""


@dc.dataclass
class Cylinder:
    """A capsule-ended cylinder from p0 to p1 (Merckaert et al. eq. 8)."""

    p0: list[float] = dc.field(default_factory=lambda: [0.5, 0.0, 0.3])
    """One end of the axis [m]."""
    p1: list[float] = dc.field(default_factory=lambda: [0.5, 0.0, 0.7])
    """The other end of the axis [m]."""
    radius: float = 0.05
    """r^c [m], also of the hemispherical ends."""


@dc.dataclass
class Obstacles:
    """Static obstacles, in the robot base frame [m]."""

    walls: list[Wall] = dc.field(default_factory=list)
    """Half-spaces the robot stays out of (eq. 6)."""
    spheres: list[Sphere] = dc.field(default_factory=list)
    """Spheres the robot stays out of (eq. 7)."""
    cylinders: list[Cylinder] = dc.field(default_factory=list)
    """Capsule-ended cylinders the robot stays out of (eq. 8)."""


@dc.dataclass
class HumanKeyframe:
    """Key points [m] of the human at time t [s]."""

    t: float = 0.0
    """[s]; strictly increasing. Every key point passes through its keyframe at rest
    (minimum-jerk segments between), and stands still before the first and after the last."""
    head: list[float] = dc.field(default_factory=lambda: [0.9, 0.0, 0.9])
    """Centre of the head sphere, in the robot base frame [m]."""
    shoulder: list[float] = dc.field(default_factory=lambda: [0.8, -0.2, 0.6])
    """Shoulder: one end of the upper-arm cylinder [m]."""
    elbow: list[float] = dc.field(default_factory=lambda: [0.6, -0.2, 0.45])
    """Elbow: where the upper and lower arm cylinders meet [m]."""
    wrist: list[float] = dc.field(default_factory=lambda: [0.45, -0.1, 0.45])
    """Wrist: the other end of the lower-arm cylinder [m]."""


@dc.dataclass
class HumanApproach:
    """One approach/hold/retreat of the standing pose, min-jerk with this peak speed."""

    t_start: float = 0.0
    """[s] when it leaves the standing pose; after the previous approach is back."""
    direction: list[float] = dc.field(default_factory=lambda: [-1.0, 0.0, 0.0])
    """Direction of the motion in the base frame (normalised)."""
    distance: float = 0.3
    """[m] along `direction`, out and back."""
    speed: float = 1.6
    """Peak speed [m/s]."""
    hold: float = 1.0
    """[s] at the end of the approach."""
    retreat_speed: typing.Optional[float] = None
    """Peak speed of the retreat [m/s]; null: `speed`."""
    moving: typing.Optional[list[str]] = None
    """Key points that move; null: all."""


@dc.dataclass
class HumanStanding:
    """A standing person (erg_drake.humans.standing_human): right shoulder, facing."""

    shoulder: list[float] = dc.field(default_factory=lambda: [0.85, -0.15, 0.6])
    """The right shoulder, in the robot base frame [m]."""
    facing: list[float] = dc.field(default_factory=lambda: [-1.0, 0.0, 0.0])
    """The direction the person faces (its horizontal part is used): it sets the person's
    right and left."""
    arm_direction: typing.Optional[list[float]] = None
    """Direction of the straight right arm (0.30 m upper, 0.27 m lower arm); null: `facing`,
    reaching forward."""
    hand: bool = False
    """Also a hand sphere (region hand), 0.08 m beyond the wrist (and beyond the left wrist,
    with left_arm)."""
    torso: bool = False
    """Also a torso cylinder (region torso) below the shoulders."""
    left_arm: bool = False
    """Also a left arm (parts left_upper_arm, left_lower_arm; regions upper_arm, lower_arm)
    from the left shoulder, 0.38 m to the person's left; key points left_shoulder,
    left_elbow, left_wrist (and left_hand), which approaches[].moving may name."""
    left_arm_direction: typing.Optional[list[float]] = None
    """Direction of the straight left arm; null: hanging down (−z)."""


@dc.dataclass
class HumanConfig:
    """A moving human: scripted (keyframes, or approaches of a standing pose) or recorded.

    Recorded motion: `file` (.c3d, .bvh, this package's marker .csv or a Vicon Nexus .csv
    export; `format` says how to read it) with `mapping` "direct" (markers named head,
    shoulder, elbow, wrist) or a marker mapping file (YAML: key_points, marker_prefix; e.g.
    data/humans/upper_limb_box_lift.markers.yaml; a BVH joint or a Vicon segment is a
    marker of its name, e.g. data/humans/hrc_vicon.markers.yaml), placed by the rigid
    transform (`rpy_deg`, `xyz`) from the capture frame to the robot base. A mapping that
    names every key point (head, torso_top/bottom, both arms and hands) makes a whole
    upper body. Files are found relative to the scenario file, else the working directory,
    else diagrams/.
    """

    keyframes: list[HumanKeyframe] = dc.field(default_factory=list)
    """A scripted person: head and right arm through these keyframes. Give exactly one of
    keyframes, standing or file."""
    standing: typing.Optional[HumanStanding] = None
    """A scripted standing person, still unless `approaches` move it."""
    approaches: list[HumanApproach] = dc.field(default_factory=list)
    """With `standing`: its approaches, in time order, each from the standing pose and back."""
    file: typing.Optional[str] = None
    """A recorded motion: .c3d, .bvh or .csv (this package's long-form marker CSV or a
    Vicon Nexus export); null: scripted (keyframes or standing)."""
    format: str = "auto"
    """How `file` is read. "auto": by its suffix — .c3d; .bvh as standard BVH (intrinsic
    Euler angles in channel order); .csv a Vicon Nexus export when its first line is a
    section header (Trajectories, Model Outputs, ...), else this package's marker CSV.
    "hrc_bvh": a BVH file of the hrc recordings (data/humans/README.md), whose converter
    wrote extrinsic zxy angles and the root's rotations in z, x, y order under another
    header (erg_drake.humans.bvh.HRC_BVH); read as standard BVH their arms bend wrongly."""
    bvh_units: typing.Optional[str] = None
    """Length unit of a BVH file ("mm", "cm" or "m"; BVH has no unit field); null: inferred,
    "mm" when its longest bone is over 10 file units, else "m"."""
    bvh_up_axis: str = "y"
    """A BVH file's up axis: "y" (the usual: (x, y, z) → (x, −z, y) into the z-up capture
    frame) or "z" (its axes kept)."""
    max_speed: typing.Optional[float] = 3.0
    """[m/s] Tracking glitches as gaps (erg_drake.humans.glitches): a recorded marker or
    segment sample that implies more than this speed from that marker's last accepted
    sample (the mean speed over the time since, not the frame-to-frame speed) is a gap, held
    and grown as lost tracking is. 3.0 m/s: the fastest real motion in the hrc trials is a
    hand at 2.3 m/s, their glitches reach 10–25 m/s. Accepted samples then move at most
    this fast, so erg.human_safety.speed and speed_bound should be at least it for the
    guarantee. null: off (every sample is a measurement)."""
    mapping: str = "direct"
    """Markers → key points: "direct" (markers named head, shoulder, elbow, wrist) or a
    mapping file; shipped: data/humans/upper_limb_box_lift.markers.yaml (one arm),
    hrc_vicon.markers.yaml and hrc_bvh.markers.yaml (a whole upper body from the hrc
    segments / BVH joints)."""
    marker_prefix: typing.Optional[str] = None
    """Prepended to every marker name of the mapping ("Daphnee:" + "ACRO_tip"); null: the
    mapping file's marker_prefix ("" with mapping direct). A file whose marker names have no
    subject prefix needs `marker_prefix: ""` with a mapping file that sets one
    (upper_limb_box_lift.markers.yaml: "Daphnee:"), and so does every Vicon CSV: its reader
    drops the subject prefix of each column ("Daphnee:LASI" → "LASI")."""
    rpy_deg: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])
    """Recorded motion: the capture frame's orientation in the robot base frame,
    roll-pitch-yaw [deg] (p_base = R p_capture + xyz)."""
    xyz: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])
    """Recorded motion: the capture frame's origin in the robot base frame [m]."""
    wrist_offset: float = 0.0
    """[m] recorded motion: the wrist is moved this far further along elbow → wrist
    (Merckaert et al. §V-E: their lower-arm marker sat between the elbow and the wrist)."""
    hold_time: float = 0.1
    """[s] a missing marker's last position is reported "held" this long, then "lost" (a
    label: either way its primitives grow by v_max·age from the first missing frame)."""
    time_offset: float = 0.0
    """[s] recorded motion: recording time = simulation time + time_offset (clamped to the
    recording: the person stands at its first or last frame outside it)."""
    head_radius: float = 0.10
    """[m] (Merckaert et al. §V-E)"""
    arm_radius: float = 0.05
    """[m] upper and lower arm cylinders (both arms)."""
    hand_radius: float = 0.07
    """[m] the hand spheres (a standing person with `hand`, or mapped `hand` / `left_hand`
    key points)."""
    torso_radius: float = 0.15
    """[m] the torso cylinder (`torso`, or mapped torso_top/torso_bottom key points)."""
    speed_bound: float = 2.0
    """[m/s] a lost key point's region grows at this speed."""
    max_radius: float = 1.5
    """[m] the cap on a lost key point's grown radius (a person is never larger)."""
