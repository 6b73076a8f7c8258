"""What drake-franka-driver, libfranka and the Franka controller make of each command.

A pure model of the robot side of the LCM seam, one `step` per 1 kHz robot packet: from
the newest received command (and its utime), the wall clock and the measured state, the
joint torque the arm's motors get, per drake-franka-driver control mode, with Franka's
reflexes. No LeafSystem here (one wraps it): plain numpy, so that every behaviour can be
tested tick by tick.

Sources: RobotLocomotion/drake-franka-driver
0a42044, `franka-driver/franka_driver.cc` (cited `F:N`, line N), built as
`franka_driver_v5` against libfranka **0.10.0** (FR3), whose `src/control_loop.cpp`,
`src/lowpass_filter.cpp`, `include/franka/lowpass_filter.h`, `src/rate_limiting.cpp` and
`include/franka/rate_limiting.h` are cited by file. The v4 build (libfranka 0.9.0, Panda)
differs only in the joint motion limits of rate_limiting.h (velocity mode).

Per tick (one robot packet, DT = 1 ms), in the driver's order:

- torque (`--control_mode=torque`): the driver returns the message's τ while
  |now − utime| <= expire_usec, otherwise (and before the first message) −K_d∘q̇
  (F:628–653); libfranka low-pass filters that at `--low_pass_freq` and limits its rate
  to 1000 N·m/s, both against the robot's last τ_J_d (control_loop.cpp:164–174, F:308–312);
  the robot adds g(q) of its configured load.
- velocity (`--control_mode=velocity`): the driver returns the message's q̇ until it
  expires, then 0 (F:361–407); libfranka filters it against dq_d at `--low_pass_freq` and
  limits velocity, acceleration and jerk to FR3's limits (control_loop.cpp:207–224,
  F:280–286); the robot's joint controller tracks it. That controller is unpublished:
  here it is modelled as τ = λ M(q) (q̇_d − q̇) + c(q, q̇) + g(q), clipped to τ_max (the
  package's JointVelocityInterface law), not Franka's loop.
- position with `--use_torque_for_position` (F:463–615): the driver's own PD + feed-forward
  on its filtered, differenced command, never expiring; libfranka filters it at its default
  100 Hz (F:290–295) and limits its rate; the robot adds g(q).

Then Franka's reflexes (REFLEXES). Once one trips, libfranka throws, the driver catches
it, recovers and returns from main (F:317–330, F:823–825): the process is gone and
nothing resumes. The arm is modelled as stopped by its brakes: a PD hold with high damping
at the position where it comes to rest.

Taken as given, not read in the sources: the robot's τ_J_d (libfranka's reference for the
filter and the limiter) is the command it took on the last packet, zero when control
starts; its q̈_d in velocity mode is the limiter's own acceleration. Not modelled: position
mode through libfranka's joint-position interface, status_only, --latch (a no-op: the
command it would latch is only ever cleared by expiry), --torque_feedback_in_acceleration,
--remove_gravity_compensation, the driver's throws on a message of another mode or size
(erg_drake.lcm_io.messages rejects those before they get here) and the Cartesian
collision thresholds.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import numpy as np

from erg_drake.model.chain import ChainModel, dynamics_terms, gravity_only

NUM_JOINTS = 7

DT = 1e-3
"""[s] the robot's packet period: libfranka's kDeltaT (rate_limiting.h), used by its
filter and limiters whatever the period; the driver's period.toSec() is a multiple of it
(F:470–481)."""

MAX_CUTOFF_FREQUENCY = 1000.0
"""[Hz] libfranka's kMaxCutoffFrequency (lowpass_filter.h): a cutoff at or above it
turns libfranka's filter off (control_loop.cpp:165, :194, :213) and the driver's filter
on q (F:522)."""

DEFAULT_CUTOFF_FREQUENCY = 100.0
"""[Hz] libfranka's kDefaultCutoffFrequency (lowpass_filter.h), the torque filter of
position mode via torque (F:295)."""

_LIMIT_EPS = 1e-3  # kLimitEps (rate_limiting.h): every limit below is the datasheet's minus this
MAX_TORQUE_RATE = 1000.0 - _LIMIT_EPS
"""[N·m/s] kMaxTorqueRate (rate_limiting.h, 0.9.0 and 0.10.0 alike): a step of 10 N·m
takes 11 ticks, not 10."""

FR3_MAX_JOINT_VELOCITY = np.array([2.0, 1.0, 1.5, 1.25, 3.0, 1.5, 3.0]) - _LIMIT_EPS
"""[rad/s] kMaxJointVelocity of libfranka 0.10.0 (FR3; kTolNumberPacketsLost = 0)."""
FR3_MAX_JOINT_ACCELERATION = np.full(NUM_JOINTS, 10.0 - _LIMIT_EPS)
"""[rad/s²] kMaxJointAcceleration of libfranka 0.10.0 (FR3)."""
FR3_MAX_JOINT_JERK = np.full(NUM_JOINTS, 5000.0 - _LIMIT_EPS)
"""[rad/s³] kMaxJointJerk of libfranka 0.10.0 (FR3)."""
for _limit in (FR3_MAX_JOINT_VELOCITY, FR3_MAX_JOINT_ACCELERATION, FR3_MAX_JOINT_JERK):
    _limit.setflags(write=False)

KP_TABLE = np.array([875.0, 1050.0, 1050.0, 875.0, 175.0, 350.0, 87.5])
"""[N·m/rad] the driver's stiffness table, × --torque_kp_scale (F:196–197)."""
KD_TABLE = np.array([37.5, 50.0, 37.5, 25.0, 5.0, 3.75, 2.5])
"""[N·m·s/rad] the driver's damping table, × --torque_kd_scale (F:201–202); also the
torque mode's expiry damping (F:647–649)."""
KP_TABLE.setflags(write=False)
KD_TABLE.setflags(write=False)

COMMUNICATION_REFLEX_TICKS = 20
"""Consecutive robot packets without a command after which the robot stops
(communication_constraints_violation). Not in libfranka's sources nor in the driver's:
Franka's controller decides it; 20 is what Polymetis' troubleshooting page states."""

MODES = ("torque", "velocity", "position")
"""Params.mode: --control_mode=torque, velocity, and position with
--use_torque_for_position (position through libfranka's joint-position interface is not
modelled)."""

REFLEXES = ("communication", "nonfinite", "joint_velocity", "torque_limit", "collision")
"""Diagnostics.reflex, in the order they are checked (the first that holds is reported):

- communication: no command reached the robot for `communication_ticks` packets in a row
  (communication_constraints_violation). The driver runs libfranka's loop itself and
  answers every packet from its callback (the LCM drain does not block, F:366, F:468,
  F:622), so a silent LCM controller never causes this: that is what --expire_sec is
  for. It is about the driver–robot link: the driver process stalling (it runs without
  real-time priority, RealtimeConfig::kIgnore, F:219) or the network; `step`'s
  `answered` says whether the driver's answer to this packet arrived.
- nonfinite: a non-finite value reached libfranka's filter or limiter, which throw
  (lowpass_filter.cpp:19–23, rate_limiting.cpp:62–65, control_loop.cpp:175); the driver
  exits as on a reflex.
- joint_velocity: a measured |q̇_i| beyond `qd_max` (joint_velocity_violation).
- torque_limit: a motor torque (command + g) beyond `tau_max`. What Franka does with such
  a command is not in these sources (tau_j_range_violation is about the *measured*
  torque); this stops the arm as a reflex would.
- collision: the external torque estimate beyond the collision threshold
  `joint_torque_limit` (joint_reflex). The robot compares its estimate tau_ext_hat (τ_J
  measured minus its model's expectation) against setCollisionBehavior's upper thresholds
  (F:346–356); this model has no such estimate unless `step` is given `tau_ext` (e.g. the
  plant's contact torques), and without it this reflex is not evaluated. The Cartesian
  thresholds (--cartesian_force_limit) are not modelled.
"""


def lowpass_gain(sample_time: float, cutoff_frequency: float) -> float:
    """libfranka's first-order low-pass gain (lowpass_filter.cpp:24)."""
    return sample_time / (sample_time + (1.0 / (2.0 * np.pi * cutoff_frequency)))


def lowpass(gain: float, y, y_last):
    """libfranka's lowpassFilter with its gain precomputed, in its own arithmetic
    (lowpass_filter.cpp:25)."""
    return gain * y + (1 - gain) * y_last


def limit_torque_rate(tau, tau_last):
    """libfranka's limitRate(kMaxTorqueRate, τ, τ_last) (rate_limiting.cpp:59–74): the
    rate is the difference to the last commanded τ over kDeltaT, clipped per joint.
    (τ limited, whether any joint was)."""
    rate = (tau - tau_last) / DT
    limited = np.clip(rate, -MAX_TORQUE_RATE, MAX_TORQUE_RATE)
    return tau_last + limited * DT, bool((limited != rate).any())


def limit_velocity_rate(dq, dq_last, ddq_last, v_max, a_max, j_max):
    """libfranka's joint-velocity limitRate (rate_limiting.cpp:76–104, per joint): the
    jerk against the last commanded acceleration is clipped and integrated, the
    acceleration clipped to what can still stop before ±v_max, and integrated."""
    jerk = ((dq - dq_last) / DT - ddq_last) / DT
    acceleration = ddq_last + np.clip(jerk, -j_max, j_max) * DT
    safe_max = np.minimum((j_max / a_max) * (v_max - dq_last), a_max)
    safe_min = np.maximum((j_max / a_max) * (-v_max - dq_last), -a_max)
    limited = np.maximum(np.minimum(acceleration, safe_max), safe_min)
    active = bool((np.abs(jerk) > j_max).any() or (limited != acceleration).any())
    return dq_last + limited * DT, active


DRIVER_FLAGS = {
    "expire_sec": ("--expire_sec", 0.1),
    "low_pass_freq": ("--low_pass_freq", 30.0),
    "diff_low_pass_freq": ("--diff_low_pass_freq", 30.0),
    "torque_kp_scale": ("--torque_kp_scale", 1.0),
    "torque_kd_scale": ("--torque_kd_scale", 1.0),
    "torque_coriolis_scale": ("--torque_coriolis_scale", 1.0),
    "torque_inertia_scale": ("--torque_inertia_scale", 1.0),
    "torque_zero_desired_velocity": ("--torque_zero_desired_velocity", False),
    "joint_torque_limit": ("--joint_torque_limit", 100.0),
}
"""Params field → (drake-franka-driver flag, its default) (F:30–87). The other fields are
not the driver's: the robot's limits, the velocity-loop model, the communication reflex
and the brake (COMMUNICATION_REFLEX_TICKS; the rest from the scenario)."""


def driver_defaults() -> dict:
    """The Params fields that are drake-franka-driver flags, at the flags' defaults."""
    return {name: default for name, (_, default) in DRIVER_FLAGS.items()}


def _joint_array(name, value, positive=True):
    array = np.array(np.broadcast_to(np.asarray(value, float), (NUM_JOINTS,)))
    if not np.isfinite(array).all() or (positive and not (array > 0).all()):
        raise ValueError(f"{name} needs {NUM_JOINTS} finite positive values, got {value!r}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class Params:
    """The robot side's configuration. Units: s, Hz, N·m, rad, rad/s, 1/s.

    The driver's flags (DRIVER_FLAGS; `joint_torque_limit` fills the collision
    thresholds of every joint, F:346–356), then: the robot's `tau_max` and `qd_max` (the
    reflex thresholds), the velocity-loop model's `velocity_bandwidth` λ and
    `velocity_coriolis` (add c(q, q̇)), `communication_ticks` (COMMUNICATION_REFLEX_TICKS)
    and the brake after a reflex: τ = `brake_kp`∘(q_hold − q) − M(q)q̇/`brake_time` + c + g(q)
    (each joint's speed decays with time constant brake_time: damping through M, since a
    diagonal damping the 1 ms plant takes explicitly chatters on the light wrist), the
    hold following q until every |q̇_i| < `brake_lock_speed` (erg_drake.station.lcm: the
    controller's kp, 10 ms, 0.01 rad/s). Without the model's terms, M = I and c = 0.
    """

    mode: str
    expire_sec: float
    low_pass_freq: float
    diff_low_pass_freq: float
    torque_kp_scale: float
    torque_kd_scale: float
    torque_coriolis_scale: float
    torque_inertia_scale: float
    torque_zero_desired_velocity: bool
    joint_torque_limit: float
    tau_max: np.ndarray
    qd_max: np.ndarray
    velocity_bandwidth: np.ndarray
    velocity_coriolis: bool
    communication_ticks: int
    brake_kp: np.ndarray
    brake_time: float
    brake_lock_speed: float
    # Derived once (the step runs every millisecond).
    expire_usec: int = field(init=False, repr=False)
    kp: np.ndarray = field(init=False, repr=False)
    kd: np.ndarray = field(init=False, repr=False)
    collision_threshold: np.ndarray = field(init=False, repr=False)
    q_gain: float = field(init=False, repr=False)
    diff_gain: float = field(init=False, repr=False)
    torque_gain: float | None = field(init=False, repr=False)

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        if not (self.expire_sec >= 0 and np.isfinite(self.expire_sec)):  # F:804–805
            raise ValueError(f"expire_sec must be finite and >= 0, got {self.expire_sec!r}")
        for name in ("low_pass_freq", "diff_low_pass_freq", "joint_torque_limit",
                     "brake_lock_speed", "brake_time"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):  # lowpass_filter.cpp:15–18
                raise ValueError(f"{name} must be finite and positive, got {value!r}")
        for name in ("torque_kp_scale", "torque_kd_scale", "torque_coriolis_scale",
                     "torque_inertia_scale"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite, got {getattr(self, name)!r}")
        ticks = self.communication_ticks
        if int(ticks) != ticks or ticks < 1:
            raise ValueError(f"communication_ticks must be a positive integer, "
                             f"got {self.communication_ticks!r}")
        put = object.__setattr__
        for name in ("tau_max", "qd_max", "velocity_bandwidth", "brake_kp"):
            put(self, name, _joint_array(name, getattr(self, name)))
        put(self, "torque_zero_desired_velocity", bool(self.torque_zero_desired_velocity))
        put(self, "velocity_coriolis", bool(self.velocity_coriolis))
        put(self, "communication_ticks", int(self.communication_ticks))
        put(self, "expire_usec", int(self.expire_sec * 1e6))  # static_cast<uint32_t> (F:809–810)
        put(self, "kp", _joint_array("kp", KP_TABLE * self.torque_kp_scale, positive=False))
        put(self, "kd", _joint_array("kd", KD_TABLE * self.torque_kd_scale, positive=False))
        put(self, "collision_threshold", _joint_array("joint_torque_limit",
                                                      self.joint_torque_limit))
        put(self, "q_gain", lowpass_gain(DT, self.low_pass_freq))
        put(self, "diff_gain", lowpass_gain(DT, self.diff_low_pass_freq))
        # libfranka's torque filter: --low_pass_freq in torque mode (F:312), its default
        # 100 Hz in position mode via torque (F:295); off at or above 1 kHz.
        cutoff = self.low_pass_freq if self.mode == "torque" else DEFAULT_CUTOFF_FREQUENCY
        put(self, "torque_gain",
            lowpass_gain(DT, cutoff) if cutoff < MAX_CUTOFF_FREQUENCY else None)


@dataclass(frozen=True)
class State:
    """What the driver, libfranka and the robot carry from one packet to the next.

    `first_tick` is the driver's is_first_tick_ (F:471–481, F:608–610); `seen_utime` the
    utime of the newest message the driver has received (None before the first),
    `message` its joint values (the driver's copy, command_) and `dropped` whether an
    expiry reset it (command_.reset(), F:387, F:634): it stays dropped until a message
    with another utime arrives. `tau_d` [N·m] is the
    robot's τ_J_d (the last command it took, without gravity), against which libfranka
    filters and limits the next; `dq_d` [rad/s], `ddq_d` [rad/s²] the robot's desired
    velocity and acceleration (velocity mode). `q_cmd`, `v_cmd`, `a_cmd` are the driver's
    q_cmd_latest_, v_cmd_latest_, a_cmd_latest_ (position mode). `output` is what the
    driver's callback returned last (τ [N·m], or q̇ [rad/s] in velocity mode), before
    libfranka. `missed` counts the packets in a row without the driver's answer;
    `reflex` is the latched reflex ("" none) and `hold` the brake's position [rad].
    Arrays are never modified in place: `step` returns new ones.
    """

    first_tick: bool
    seen_utime: int | None
    message: np.ndarray | None
    dropped: bool
    tau_d: np.ndarray
    dq_d: np.ndarray
    ddq_d: np.ndarray
    q_cmd: np.ndarray
    v_cmd: np.ndarray
    a_cmd: np.ndarray
    output: np.ndarray
    missed: int
    reflex: str
    hold: np.ndarray


def initial_state(q0) -> State:
    """The state when the driver starts its control loop at the measured q0 [rad], the
    arm at rest: q_cmd = q0 (F:248–251), the robot's τ_J_d, q̇_d, q̈_d zero."""
    q0 = np.array(q0, float)
    zeros = np.zeros(NUM_JOINTS)
    return State(first_tick=True, seen_utime=None, message=None, dropped=False, tau_d=zeros,
                 dq_d=zeros, ddq_d=zeros, q_cmd=q0, v_cmd=zeros, a_cmd=zeros, output=zeros,
                 missed=0, reflex="", hold=q0)


class Diagnostics(NamedTuple):
    """One tick's verdict. `commanded`: a received command is in force; `expired`: the
    mode's expiry fallback is (a message arrived but is, or was, too old or too far in the
    future); neither before the first message. `reflex`: the latched reflex ("" none,
    else one of REFLEXES); `exited`: the driver process has exited (after any reflex).
    `rate_limited`: libfranka's limiter changed some joint's command; `clipped`: a motor
    torque was clipped to τ_max (velocity loop, brake)."""

    mode: str
    commanded: bool
    expired: bool
    reflex: str
    exited: bool
    rate_limited: bool
    clipped: bool


@dataclass(frozen=True)
class Dynamics:
    """The models the robot side needs: `gravity(q)` [N·m], the torque that holds the
    arm with the robot's configured load (what the FCI adds), and `terms(q, q̇)` → (M(q)
    [kg·m²], C(q, q̇)q̇ [N·m]), the driver's model in position mode (franka::Model or its
    --use_mbp plant, which by default has no hand, F:61–63) and the velocity loop's.
    `terms` may be None in torque mode."""

    gravity: Callable[[np.ndarray], np.ndarray]
    terms: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]] | None


def dynamics(robot, driver: ChainModel | None = None) -> Dynamics:
    """Dynamics from the robot's load (`robot`: a ChainModel, or a callable g(q)) and the
    driver's model (`driver`, default the robot's chain). Build it once: `step` coerces a
    bare ChainModel or callable on every call."""
    if isinstance(robot, Dynamics):
        return robot
    if isinstance(robot, ChainModel):
        chain = robot
        buffer = np.empty(len(robot.mass))

        def gravity(q):
            return gravity_only(chain, q, buffer).copy()
    elif callable(robot):
        chain, gravity = None, robot
    else:
        raise TypeError(f"robot must be a ChainModel or a callable g(q), got {robot!r}")
    driver = chain if driver is None else driver
    if driver is None:
        return Dynamics(gravity=gravity, terms=None)

    def terms(q, v):
        M, _, c = dynamics_terms(driver, q, v)
        return M, c
    return Dynamics(gravity=gravity, terms=terms)


def step(params: Params, state: State, command, command_utime, now, q, v, model, *,
         answered: bool = True, tau_ext=None) -> tuple[np.ndarray, State, Diagnostics]:
    """One robot packet: (motor torque τ [N·m], the next state, diagnostics).

    `command`: the newest received message's joint values for the mode (τ [N·m], q̇
    [rad/s] or q [rad]), None before the first; `command_utime` its utime [µs]; `now` the
    driver host's wall clock [µs since the epoch] (both integers, as the driver compares
    them, F:383–385); `q` [rad], `v` [rad/s] the measured state; `model` a Dynamics (or a
    ChainModel / callable g(q), see `dynamics`). `answered` false: the driver's answer to
    this packet did not reach the robot in time (its callback did not run for it);
    `tau_ext` [N·m]: the external joint torques, for the collision reflex.
    """
    model = dynamics(model)
    q, v = np.asarray(q, float), np.asarray(v, float)
    if state.reflex:
        return _braked(params, state, q, v, model, state.reflex)
    p, mode = params, params.mode
    g = model.gravity(q)  # the FCI adds it every packet, at the measured q
    if not answered:
        # The callback does not run; the robot keeps its last command: τ_J_d, and in
        # velocity mode a constant acceleration (rate_limiting.h, kTolNumberPacketsLost).
        missed = state.missed + 1
        if missed >= p.communication_ticks:
            return _tripped(p, state, q, v, model, "communication")
        dq_d = state.dq_d + state.ddq_d * DT
        state = _replace(state, missed=missed, dq_d=dq_d)
        tau, clipped = _motor_torque(p, state.tau_d, dq_d, q, v, g, model)
        held = state.seen_utime is not None and not state.dropped
        return _checked(p, state, tau, q, v, model, tau_ext,
                        Diagnostics(mode, held, state.dropped, "", False, False, clipped))

    # The newest message: the driver holds every new one (F:684–688) until an expiry
    # drops it (command_.reset(), F:387, F:634); a message is new when its utime differs.
    seen, message, dropped = state.seen_utime, state.message, state.dropped
    if command is not None and command_utime != seen:
        seen, message, dropped = int(command_utime), np.array(command, float), False
    held = seen is not None and not dropped
    if held and mode != "position":  # no expiry check via torque (F:463–615)
        if abs(int(now) - seen) > p.expire_usec:  # F:385, F:630: a future utime too
            held, dropped = False, True
    if held and not np.isfinite(message).all():  # libfranka's filter or limiter throws
        return _tripped(p, state, q, v, model, "nonfinite")

    first_tick = state.first_tick
    q_cmd, v_cmd, a_cmd = state.q_cmd, state.v_cmd, state.a_cmd
    if mode == "torque":
        output = message if held else -p.kd * v  # F:645–653: gravity comp. and damping
    elif mode == "velocity":
        output = message if held else np.zeros(NUM_JOINTS)  # F:372–375, F:385–390
    else:
        output, q_cmd, v_cmd, a_cmd = _position_via_torque(
            p, state, message if held else None, q, v, model)
        first_tick = False  # F:608–610
    if not np.isfinite(output).all():
        return _tripped(p, state, q, v, model, "nonfinite")

    dq_d, ddq_d, tau_d = state.dq_d, state.ddq_d, state.tau_d
    if mode == "velocity":  # convertMotion<JointVelocities> (control_loop.cpp:207–224)
        dq_c = output
        if p.low_pass_freq < MAX_CUTOFF_FREQUENCY:
            dq_c = lowpass(p.q_gain, dq_c, state.dq_d)
        dq_d, rate_limited = limit_velocity_rate(
            dq_c, state.dq_d, state.ddq_d, FR3_MAX_JOINT_VELOCITY, FR3_MAX_JOINT_ACCELERATION,
            FR3_MAX_JOINT_JERK)
        ddq_d = (dq_d - state.dq_d) / DT  # the robot's q̈_d: the limiter's (an assumption)
    else:  # spinControl (control_loop.cpp:164–174), on the command without gravity
        tau_c = output
        if p.torque_gain is not None:
            tau_c = lowpass(p.torque_gain, tau_c, state.tau_d)
        tau_d, rate_limited = limit_torque_rate(tau_c, state.tau_d)
    tau, clipped = _motor_torque(p, tau_d, dq_d, q, v, g, model)
    if mode == "velocity":
        tau_d = tau - g  # the loop's τ_J_d, as status would report it
    state = State(first_tick=first_tick, seen_utime=seen, message=message, dropped=dropped,
                  tau_d=tau_d, dq_d=dq_d, ddq_d=ddq_d, q_cmd=q_cmd, v_cmd=v_cmd, a_cmd=a_cmd,
                  output=output, missed=0, reflex="", hold=state.hold)
    return _checked(p, state, tau, q, v, model, tau_ext,
                    Diagnostics(mode, held, dropped, "", False, rate_limited, clipped))


def _position_via_torque(p: Params, state: State, q_raw, q, v, model: Dynamics):
    """DoPositionControlViaTorque (F:463–615): (τ, q_cmd, v_cmd, a_cmd)."""
    dt = DT * (1 + state.missed)  # period.toSec(): the robot time since the last callback
    q_prev = state.q_cmd
    if state.first_tick:
        # q_cmd_latest_ = q_d (F:475–477): at rest, the zero-velocity generator's q_d is
        # the measured q; a command already there is taken unfiltered (F:518–519).
        q_cmd = q.copy() if q_raw is None else q_raw
        v_cmd = a_cmd = np.zeros(NUM_JOINTS)  # F:532–535
    else:
        q_raw = q_prev if q_raw is None else q_raw  # F:504–507
        if p.low_pass_freq < MAX_CUTOFF_FREQUENCY:  # F:522–529
            q_cmd = lowpass(lowpass_gain(dt, p.low_pass_freq), q_raw, q_prev)
        else:
            q_cmd = q_raw
        # Finite differences of the filtered q, each filtered, unconditionally (F:536–549).
        gain = lowpass_gain(dt, p.diff_low_pass_freq)
        v_cmd = lowpass(gain, (q_cmd - q_prev) / dt, state.v_cmd)
        a_cmd = lowpass(gain, (v_cmd - state.v_cmd) / dt, state.a_cmd)
    v_desired = np.zeros(NUM_JOINTS) if p.torque_zero_desired_velocity else v_cmd  # F:566–569
    feedback = -p.kp * (q - q_cmd) - p.kd * (v - v_desired)  # F:570–572
    if model.terms is None:
        raise TypeError("position mode needs Dynamics.terms (M and C(q, q̇)q̇)")
    M, c = model.terms(q, v)
    # F:591–605: the scales multiply M and C q̇ themselves.
    tau = feedback + (p.torque_inertia_scale * M) @ a_cmd + p.torque_coriolis_scale * c
    return tau, q_cmd, v_cmd, a_cmd


def _motor_torque(p: Params, tau_d, dq_d, q, v, g, model: Dynamics):
    """The motors' τ: τ_J_d + g(q) (the FCI adds gravity; its friction compensation is
    taken to cancel the arm's friction), or in velocity mode the modelled joint loop
    λ M(q)(q̇_d − q̇) + c + g clipped to τ_max. (τ, clipped)."""
    if p.mode != "velocity":
        return tau_d + g, False
    if model.terms is None:
        raise TypeError("velocity mode needs Dynamics.terms (M and C(q, q̇)q̇)")
    M, c = model.terms(q, v)
    tau = M @ (p.velocity_bandwidth * (dq_d - v)) + g
    if p.velocity_coriolis:
        tau = tau + c
    clipped = bool((np.abs(tau) > p.tau_max).any())
    return np.clip(tau, -p.tau_max, p.tau_max), clipped


def _checked(p: Params, state: State, tau, q, v, model, tau_ext, diagnostics: Diagnostics):
    """Franka's reflexes on this tick's motor torque and measured state (REFLEXES)."""
    if not np.isfinite(tau).all():  # a non-finite state from a simulation
        return _tripped(p, state, q, v, model, "nonfinite")
    if (np.abs(v) > p.qd_max).any():
        return _tripped(p, state, q, v, model, "joint_velocity")
    if (np.abs(tau) > p.tau_max).any():
        return _tripped(p, state, q, v, model, "torque_limit")
    if tau_ext is not None and (np.abs(tau_ext) > p.collision_threshold).any():
        return _tripped(p, state, q, v, model, "collision")
    return tau, state, diagnostics


def _tripped(p: Params, state: State, q, v, model, cause: str):
    """A reflex: latched, the brake holds from here (the driver exits, F:317–330)."""
    return _braked(p, _replace(state, reflex=cause, hold=q.copy()), q, v, model, cause)


def _braked(p: Params, state: State, q, v, model: Dynamics, cause: str):
    """The stopped arm (the brake): PD + g at the hold, which follows q until the
    arm is at rest, so it stops where the damping stops it; clipped to τ_max."""
    if np.max(np.abs(v)) > p.brake_lock_speed:
        state = _replace(state, hold=q.copy())
    M, c = model.terms(q, v) if model.terms is not None else (np.eye(len(q)), 0.0)
    tau = p.brake_kp * (state.hold - q) - M @ v / p.brake_time + c + model.gravity(q)
    tau = np.where(np.isfinite(tau), tau, 0.0)
    clipped = bool((np.abs(tau) > p.tau_max).any())
    return (np.clip(tau, -p.tau_max, p.tau_max), state,
            Diagnostics(p.mode, False, False, cause, True, False, clipped))


def _replace(state: State, **changes) -> State:
    values = {name: getattr(state, name) for name in State.__dataclass_fields__}
    values.update(changes)
    return State(**values)
