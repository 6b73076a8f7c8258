"""The braking-capability QP (`braking:`): Joseph et al.'s parameters.

Dataclasses only. No `from __future__ import annotations`: Drake's typed YAML loader
reads the field types themselves.
"""

import dataclasses as dc
import math  # noqa: F401 (defaults written with math)
import typing  # noqa: F401


@dc.dataclass
class BrakingTrajectory:
    """Joseph et al.'s task: out along the base Y axis and back, trapezoidal profiles."""

    start: typing.Optional[list[float]] = None
    """Start point [m]; null: the flange at robot.initial_q (orientation: the flange's there)."""
    length: float = 0.5
    """[m] along +Y (negative: −Y)."""
    acceleration: float = 0.8
    """[m/s²]"""
    speed: float = 0.6
    """[m/s]"""
    dwell: float = 0.0
    """[s] at each end."""
    cyclic: bool = True
    """Out and back, again and again; false: once, then held at the start."""


@dc.dataclass
class BrakingConfig:
    """Braking-capability joint-velocity QP (Joseph et al.); the defaults are the paper's."""

    period: float = 0.001
    """Δt [s]"""
    human_speed: float = 1.6
    """v_h [m/s] (ISO 13855)."""
    acquisition_time: float = 0.03
    """t_acq [s]; also the separation sensor's delay."""
    response_time: float = 0.0
    """t_resp [s]: one more delay in eq. (4), for the lag of the joint-velocity interface
    behind a decelerating command (0: eq. 4 as printed; 3/interface_bandwidth keeps the
    measured velocity within 1e-5 rad/s of the printed box)."""
    sensor_period: float = 0.01
    """[s] (100 Hz, a motion-capture rate; a depth camera: 0.03)."""
    kp: list[float] = dc.field(default_factory=lambda: [20.0, 20.0, 20.0, 40.0, 40.0, 40.0])
    """k_p of the task (eq. 7) [1/s], translation then rotation."""
    k_reg: float = 5.0
    """k_p,reg of the regularization (eq. 9) [1/s]."""
    omega_reg: float = 1e-7
    """ω_reg, weight of the regularization in the QP (eq. 10)."""
    time_scaling: str = "feasible"
    """How the trajectory slows with the braking capability: "feasible", "capability" or
    "none"."""
    headroom: float = 0.8
    """Fraction of the safe velocities the "feasible" time scaling plans for."""
    range_horizon: typing.Optional[float] = 0.02
    """[s] look-ahead of the joint-range bound q + T q̇ of eq. (10); null: one period (the
    printed eq. 10, which oscillates at a limit in closed loop)."""
    max_rate_increase: typing.Optional[float] = None
    """[1/s²] how fast the trajectory's rate ṡ may rise again after a slow-down; null: its
    acceleration / speed (back to full rate in the time it takes to reach its top speed)."""
    solver: str = "fast"
    """The QP solver of eq. (10): "fast" (the package's active-set solver of the box QP),
    "osqp" or "clarabel" (through MathematicalProgram; needs implementation: oracle)."""
    separation: str = "workspace"
    """d_s: the paper's ellipse/circle ("workspace") or exact 3D capsules ("capsules")."""
    cloud_points: int = 200
    """separation "workspace": points sampled on the people's primitives to fit the
    ellipse the paper's sensor reports."""
    interface_bandwidth: float = 250.0
    """λ [1/s] of the joint-velocity interface (K_v = λ M(q))."""
    interface_torque_limit: bool = True
    """The interface clips its acceleration to what the torque limits can deliver (the
    braking capability at the current state), so its torque stays within τ_max."""
    capability: str = "datasheet"
    """q̈_max of eqs. 3-5: "datasheet" (constant, the paper's) or "torque" (from M(q), g(q),
    c(q, q̇) and τ_max at the current state: what the arm can actually brake with)."""
    robot_travel: bool = True
    """separation "capsules": shorten d_s by the robot's own stopping travel toward the
    person (each joint's lever arm times its stopping travel); the workspace mode needs none
    (the robot stays inside its circle)."""
    acceleration_cap: typing.Optional[float] = None
    """[rad/s²] a bound on the q̈_max of eqs. 3-5 below the datasheet's (null: none): what
    the robot's command limiter lets it brake with (LCM velocity mode sets libfranka's
    10 rad/s²)."""
    jerk_cap: typing.Optional[float] = None
    """[rad/s³] likewise for the jerk of eqs. 3, 5 (libfranka: 5000 rad/s³)."""
    trajectory: BrakingTrajectory = dc.field(default_factory=BrakingTrajectory)
