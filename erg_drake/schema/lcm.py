"""The LCM seam and drake-franka-driver's flags (`lcm:`).

Dataclasses only. No `from __future__ import annotations`: Drake's typed YAML loader
reads the field types themselves.
"""

import dataclasses as dc
import math  # noqa: F401 (defaults written with math)
import typing  # noqa: F401


@dc.dataclass
class DriverConfig:
    """drake-franka-driver's flags on the robot's host (`erg-drake driver-command SCENARIO`
    prints the command line): what `sim-robot` emulates and what the controller models.
    The defaults are this package's choice, not the driver's (its own in brackets): in
    position mode they make the driver's 1 kHz law exactly Merckaert et al.'s PD+g (eq. 9)
    on the commanded q, with the driver's gains, which the ERG then models."""

    expire_sec: float = 0.01
    """[s] (0.1) torque and velocity modes: a command older than this (on the driver's
    wall clock) is replaced by damping / zero velocity. Position mode never expires: the
    driver holds the last q for ever."""
    low_pass_freq: float = 1000.0
    """[Hz] (30) the driver's filter on the commanded q (position mode) and libfranka's
    on τ or q̇ (torque, velocity); 1000 or more: off, so that the driver applies the
    command as sent."""
    diff_low_pass_freq: float = 30.0
    """[Hz] (30) the filter on the driver's finite-differenced command velocity and
    acceleration (position mode; unused with torque_zero_desired_velocity and
    torque_inertia_scale 0)."""
    torque_kp_scale: float = 0.3
    """(1) × the driver's K_P table [875, 1050, 1050, 875, 175, 350, 87.5] N·m/rad: 0.3
    gives [262, 315, 315, 262, 52, 105, 26]. The table's own stiffness swings the light
    wrist of this package's model (link inertias without the motors' reflected inertia) to
    2 rad/s after a 2 cm step; this keeps it under 0.8 rad/s."""
    torque_kd_scale: float = 1.0
    """(1) × the driver's K_D table [37.5, 50, 37.5, 25, 5, 3.75, 2.5] N·m·s/rad. The
    damping decides how fast a held q_v settles (an underdamped joint's energy decays at
    K_D/M, ~17 /s on joint 4): lowering it makes the holding failsafe slow."""
    torque_coriolis_scale: float = 0.0
    """(1) the Coriolis feed-forward C(q, q̇)q̇: 0, because cancelling it breaks the
    passivity V̇ = −q̇ᵀK_Dq̇ that the failsafe's rest certificate rests on."""
    torque_inertia_scale: float = 0.0
    """(1) the feed-forward M(q)·(differenced command acceleration): 0 (a 100 Hz stepwise
    command differenced twice is a train of spikes)."""
    torque_zero_desired_velocity: bool = True
    """(false) the PD's velocity term is −K_D q̇ (true) rather than −K_D (q̇ − ṽ_cmd)."""
    joint_torque_limit: float = 100.0
    """[N·m] (100) the collision thresholds (setCollisionBehavior)."""


@dc.dataclass
class LcmConfig:
    """The LCM seam of `erg-drake serve`, `sim-robot`, `people` and `run --lcm`
    (erg_drake.lcm_io): drake-franka-driver's messages and channels."""

    url: str = "memq://"
    """DrakeLcm URL; memq:// is in-process only. The command line's --lcm overrides it."""
    status_channel: str = "PANDA_STATUS"
    """lcmt_panda_status from the robot (drake-franka-driver's default channel)."""
    command_channel: str = "PANDA_COMMAND"
    """lcmt_panda_command to the robot."""
    obstacles_channel: str = "ERG_OBSTACLES"
    """lcmt_erg_obstacles: the people (and any sensed obstacles) for the controller."""
    control_mode: str = "auto"
    """position (pd, erg): the driver runs PD+g at 1 kHz on the commanded q, and holds the
    last one for ever — the governor sends q_v every ERG period and models that loop (the
    driver's gains, controller.kp/kd do not apply; a failsafe that holds). velocity
    (braking_qp): the QP's q̇, re-applied until `driver.expire_sec`, then zero velocity.
    torque (pd, erg): τ without g(q) every millisecond from this process — Python on the
    1 kHz path, kept for comparison, not for a robot. auto: position, or velocity for
    braking_qp."""
    driver: DriverConfig = dc.field(default_factory=DriverConfig)
    max_status_age: float = 0.003
    """[s] older robot status counts as none until status is back: the ERG holds q_v, and
    the controller sends q̇ = 0 in velocity mode, nothing in torque mode (the driver's
    expiry then acts)."""
    command_latency: float = 0.005
    """[s] position mode: from the governor's update to the driver's use of its command —
    the update's compute budget (the command is sent half a plant period before). The
    governor advances the status it starts from by its age plus this; a command whose send
    misses its time by more than max_command_lateness is withheld (the driver holds the
    last q, the hold verified the tick before)."""
    max_command_lateness: float = 0.0005
    """[s] how much later on the wall clock than its schedule a command may leave (every
    mode): later, it is withheld (velocity mode: q̇ = 0 is sent). The process has fallen
    behind, and the command would act on a state the controller did not plan for."""
    obstacles_period: float = 0.01
    """[s] between obstacle messages of `erg-drake people` (and of run --lcm's people)."""
