"""The LeafSystems on either side of the LCM seam (drake-franka-driver's messages).

Receiving is done here, not by pydrake's PandaStatusReceiver / PandaCommandReceiver behind
an LcmSubscriberSystem: that subscriber aborts the process on a message that does not
decode (serializer.h: `consumed == message_length`), and the seam must count malformed or
out-of-order messages and go on. Each inbox subscribes to raw bytes, polls DrakeLcm in its
own periodic update and validates what arrived (erg_drake.lcm_io.messages) into Drake
state; the byte queue between the poll and that update is the I/O boundary, like the
subscriber's own receive buffer: nothing else lives outside the context. Vector inboxes
update as discrete events (an unrestricted update clones the whole diagram state,
SceneGraph's included: ~130 µs per 1 kHz tick); the obstacle inbox, whose payload is an
ObstacleSet, as an unrestricted one at the obstacles' rate.

Sending: StatusOutbox on the robot side (pydrake's PandaStatusSender builds the same
message but stamps the simulator's time; the driver stamps the wall clock, and status is
aged by it), CommandOutbox on the controller side (never a non-finite command, nothing
computed from stale status).

Timing in one diagram (run --lcm): the robot publishes x(t_k) at the end of the step that
reaches t_k; the controller takes it at t_k and publishes τ(x_k) half a period later; the
robot takes that before its plant step at t_k+1. So τ(x_k) acts over [t_k+1, t_k+2], one
period later than in a direct diagram, as on a 1 kHz robot whose controller answers
within the cycle.

What the seam does not defend against: a publisher that means harm. LCM has no
authentication; a second sender with valid, newer messages is obeyed (README).
"""

from __future__ import annotations

import time

import numpy as np
from drake import lcmt_panda_status
from pydrake.common.value import AbstractValue
from pydrake.lcm import DrakeLcmInterface
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from erg_drake.lcm_io import messages
from erg_drake.model.chain import ChainModel, gravity_only
from erg_drake.obstacles.geometry import ObstacleSet

# pydrake.manipulation.PandaControlMode kPosition, kVelocity, kTorque
POSITION_MODE, VELOCITY_MODE, TORQUE_MODE = 1, 2, 4
PANDA_CONTROL_MODES = {"position": POSITION_MODE, "torque": TORQUE_MODE,
                       "velocity": VELOCITY_MODE}
"""A resolved lcm.control_mode (erg_drake.schema.LCM_CONTROL_MODES) → PandaControlMode."""
MODE_NAMES = {code: name for name, code in PANDA_CONTROL_MODES.items()}

INBOX_COUNTS = ("received", "malformed", "out_of_order")
"""The `counts` output of every inbox, cumulative: valid messages taken, messages that did
not decode or validate, and valid ones not newer (utime) than the newest taken."""

OUTBOX_COUNTS = ("sent", "withheld_nonfinite", "withheld_stale", "clipped", "withheld_late")
"""CommandOutbox's `counts`, cumulative: commands sent, ticks withheld because the command
was not finite or the status it was computed from was stale, commands clipped to the
robot's limits before they were sent (CommandBounds), and ticks withheld because the send
came later on the wall clock than its schedule by more than `max_lateness`."""
_SEND, _NONFINITE, _STALE, _CLIPPED, _LATE = range(len(OUTBOX_COUNTS))

_RECEIVED, _MALFORMED, _OUT_OF_ORDER, _RECEIVE_TIME, _UTIME, _LATENCY = range(6)

CLOCKS = ("sim", "wall")
"""What a message's utime counts: the simulator's time (one diagram, run --lcm) or the wall
clock, µs since the epoch (serve / sim-robot / people, and drake-franka-driver, which drops
commands more than --expire_sec from its own clock)."""

MAX_FUTURE = 0.05
"""[s] a message whose utime is further ahead of the receiver's clock is malformed: taken,
it would hold every later, valid message out as out of order (a clock skew up to this is
tolerated; obstacle data, measured before they are sent, get 5 ms)."""

MAX_QUEUE = 200
"""Messages an inbox takes per update; beyond them (a flood) they count as malformed and
are dropped unread, so that one update's cost stays bounded."""


def clock_seconds(context, clock: str) -> float:
    """The sender's or receiver's time on `clock` [s]."""
    return time.time() if clock == "wall" else context.get_time()


def clock_utime(context, clock: str) -> int:
    """A message's utime [µs] stamped now on `clock`."""
    return int(round(clock_seconds(context, clock) * 1e6))


class _Inbox(LeafSystem):
    """Base of the inboxes: the newest valid message of one channel and the book
    [received, malformed, out_of_order, receive time [s], utime [µs], latency [s]], in
    discrete state, with the `counts` output and the age output named `age_port`;
    a vector payload (`payload_size`) is discrete state too, any other (`default`)
    abstract state. Discrete payloads keep the 1 kHz unrestricted update cheap (an abstract
    Python value is deep-copied with the state at every such update)."""

    def __init__(self, *, lcm: DrakeLcmInterface, channel: str, period: float, age_port: str,
                 payload_size: int | None = None, default=None, offset: float = 0.0,
                 clock: str = "sim", max_future: float = MAX_FUTURE):
        super().__init__()
        if clock not in CLOCKS:
            raise ValueError(f"clock must be one of {CLOCKS}, got {clock!r}")
        self._clock, self._max_future = clock, float(max_future)
        self._queue: list[bytes] = []
        self._lcm = lcm
        lcm.Subscribe(channel=channel, handler=self._queue.append)
        self._channel = channel
        self._vector = payload_size is not None
        if self._vector:
            self._payload_index = self.DeclareDiscreteState(np.full(payload_size, np.nan))
        else:
            self._payload_index = self.DeclareAbstractState(AbstractValue.Make(default))
        self._book_index = self.DeclareDiscreteState(
            np.array([0, 0, 0, -np.inf, -np.inf, np.inf]))
        if self._vector:
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=period, offset_sec=offset, update=self._drain)
        else:  # an abstract payload needs an unrestricted update (it clones the whole state)
            self.DeclarePeriodicUnrestrictedUpdateEvent(
                period_sec=period, offset_sec=offset, update=self._drain)
        self.DeclareVectorOutputPort(name="counts", size=len(INBOX_COUNTS),
                                     calc=self._calc_counts)
        self.DeclareVectorOutputPort(name=age_port, size=1,
                                     calc=lambda c, o: o.SetFromVector([self._age(c)]))

    @property
    def channel(self) -> str:
        return self._channel

    def _decode(self, data: bytes):
        """(payload, utime [µs]) of a message; raises messages.MessageError."""
        raise NotImplementedError

    def _drain(self, context, state):
        # Poll here too, not only in LcmInterfaceSystem's next-update-time query: a message
        # published at the end of the last step is then taken in this update.
        self._lcm.HandleSubscriptions(0)
        if not self._queue:
            return
        pending, self._queue[:] = list(self._queue), []
        # `state` starts as a copy of the current state (Drake's update contract).
        discrete = state if self._vector else state.get_mutable_discrete_state()
        book = discrete.get_mutable_vector(self._book_index).get_mutable_value()
        if len(pending) > MAX_QUEUE:  # the newest are kept: they carry the latest data
            book[_MALFORMED] += len(pending) - MAX_QUEUE
            pending = pending[-MAX_QUEUE:]
        payload = None
        now = clock_seconds(context, self._clock)
        for data in pending:
            try:
                candidate, utime = self._decode(data)
            except messages.MessageError:
                book[_MALFORMED] += 1
                continue
            if utime * 1e-6 > now + self._max_future:
                book[_MALFORMED] += 1
                continue
            if not utime > book[_UTIME]:
                book[_OUT_OF_ORDER] += 1
                continue
            payload, book[_UTIME] = candidate, utime
            book[_RECEIVED] += 1
        if payload is None:
            return
        book[_RECEIVE_TIME] = context.get_time()
        book[_LATENCY] = now - book[_UTIME] * 1e-6  # sender's clock to here, at receipt
        if self._vector:
            discrete.get_mutable_vector(self._payload_index).SetFromVector(payload)
        else:
            state.get_mutable_abstract_state(self._payload_index).set_value(payload)

    def _book(self, context) -> np.ndarray:
        return context.get_discrete_state(self._book_index).get_value()

    def _payload(self, context):
        if self._vector:
            return context.get_discrete_state(self._payload_index).get_value()
        return context.get_abstract_state(self._payload_index).get_value()

    def _age(self, context) -> float:
        """[s] since the newest valid message was sent, on the shared clock: the latency
        measured at its receipt (never below 0) plus the time since (inf before the first)."""
        book = self._book(context)
        return max(book[_LATENCY], 0.0) + context.get_time() - book[_RECEIVE_TIME]

    def _calc_counts(self, context, output):
        output.SetFromVector(self._book(context)[:3])


STATUS_RANGE_MARGIN = 0.1  # [rad] beyond the joint range: not a Panda's state
STATUS_SPEED_FACTOR = 1.5  # × q̇_max: not a Panda's speed


class StatusInbox(_Inbox):
    """The robot's state from lcmt_panda_status, on the controller side.

    .. pydrake_system::

        name: StatusInbox
        output_ports:
        - state
        - status_age
        - counts
        - status_time
        - last_state

    `state` is [q; q̇] of the newest valid status, or NaN once that is older than
    `max_status_age` [s] (and before the first). Its age counts from the status's utime
    (the robot's clock, which must agree with this one), so status that arrives late is
    old even when it arrives steadily. With `limits` (PandaLimits), a status outside the
    joint range by STATUS_RANGE_MARGIN or faster than STATUS_SPEED_FACTOR × q̇_max is
    malformed. Every controller here treats a non-finite state as no state (the ERG holds
    q_v, PD+g and the velocity interface output τ = 0, the braking QP commands q̇ = 0), and
    CommandOutbox sends nothing computed from it. `status_age` [s] is the time since that
    status was sent, `status_time` [s] its utime (NaN before the first), `last_state` its
    [q; q̇] whatever its age (what a command sent later was computed from).
    """

    def __init__(self, *, lcm: DrakeLcmInterface, channel: str, period: float,
                 max_status_age: float, num_joints: int = 7, clock: str = "sim",
                 limits=None, offset: float = 0.0):
        self._n = num_joints
        super().__init__(lcm=lcm, channel=channel, period=period, age_port="status_age",
                         payload_size=2 * num_joints, clock=clock, offset=offset)
        self._plausible = None
        if limits is not None:  # a state no Panda can be in is a malformed message
            self._plausible = (np.asarray(limits.q_min) - STATUS_RANGE_MARGIN,
                               np.asarray(limits.q_max) + STATUS_RANGE_MARGIN,
                               STATUS_SPEED_FACTOR * np.asarray(limits.qd_max))
        self._max_age = float(max_status_age)
        self.DeclareVectorOutputPort(name="state", size=2 * num_joints, calc=self._calc_state)
        self.DeclareVectorOutputPort(name="status_time", size=1, calc=self._calc_time)
        self.DeclareVectorOutputPort(name="last_state", size=2 * num_joints,
                                     calc=lambda c, o: o.SetFromVector(self._payload(c)))

    def _calc_time(self, context, output):
        utime = self._book(context)[_UTIME]
        output.SetFromVector([utime * 1e-6 if np.isfinite(utime) else np.nan])

    def _decode(self, data):
        utime, x = messages.status_state(data, num_joints=self._n)
        if self._plausible is not None:
            lo, hi, speed = self._plausible
            q, v = x[: self._n], x[self._n:]
            if np.any(q < lo) or np.any(q > hi) or np.any(np.abs(v) > speed):
                raise messages.MessageError("lcmt_panda_status: a state outside the joint "
                                            "range or speed limits")
        return x, utime

    def _calc_state(self, context, output):
        if self._age(context) <= self._max_age:
            output.SetFromVector(self._payload(context))
        else:
            output.SetFromVector(np.full(2 * self._n, np.nan))


class CommandInbox(_Inbox):
    """The controller's command from lcmt_panda_command, on the robot side.

    .. pydrake_system::

        name: CommandInbox
        output_ports:
        - command
        - command_age
        - counts
        - command_utime

    `command` is the joint torque (torque mode), velocity (velocity mode) or position
    (position mode) of the newest valid command of that mode, NaN before the first;
    `command_utime` its utime [µs] (−1 before the first), the driver's own test of its age;
    `command_age` [s] since it was sent.
    """

    def __init__(self, *, lcm: DrakeLcmInterface, channel: str, period: float,
                 control_mode: int, num_joints: int = 7, offset: float = 0.0,
                 clock: str = "sim"):
        self._n, self._mode = num_joints, int(control_mode)
        super().__init__(lcm=lcm, channel=channel, period=period, age_port="command_age",
                         payload_size=num_joints, offset=offset, clock=clock)
        self.DeclareVectorOutputPort(name="command", size=num_joints,
                                     calc=lambda c, o: o.SetFromVector(self._payload(c)))
        self.DeclareVectorOutputPort(name="command_utime", size=1, calc=self._calc_utime)

    def _calc_utime(self, context, output):
        utime = self._book(context)[_UTIME]
        output.SetFromVector([utime if np.isfinite(utime) else -1.0])

    def _decode(self, data):
        utime, values = messages.command_values(data, control_mode=self._mode,
                                                num_joints=self._n)
        return values, utime


OBSTACLES_MAX_FUTURE = 0.005  # [s] obstacle data are measured before they are sent


class ObstacleInbox(_Inbox):
    """Sensed obstacles and people from lcmt_erg_obstacles, on the controller side.

    .. pydrake_system::

        name: ObstacleInbox
        output_ports:
        - obstacles
        - obstacle_age
        - counts

    With `expected_regions` (the people's sphere and cylinder regions, in row order, as the
    scenario's people give them), a message whose people rows differ (a person or a body
    region missing) is malformed: a person expected is never taken as absent, their data
    only get old. `obstacles` is the newest valid set; `obstacle_age` [s] is the time since its utime
    (when the primitives were measured, on `clock`, shared with the sender): the latency
    measured at receipt plus the time since. inf before the first.
    erg_drake.obstacles.sensing.AgedObstacles grows the set by that age, and beyond its max
    age the controllers act as on no data.
    """

    def __init__(self, *, lcm: DrakeLcmInterface, channel: str, period: float,
                 clock: str = "sim", expected_regions=None):
        super().__init__(lcm=lcm, channel=channel, period=period, age_port="obstacle_age",
                         default=ObstacleSet.empty(), clock=clock,
                         max_future=OBSTACLES_MAX_FUTURE)
        self._expected = (None if expected_regions is None
                          else tuple(tuple(r) for r in expected_regions))
        self.DeclareAbstractOutputPort(
            name="obstacles", alloc=lambda: AbstractValue.Make(ObstacleSet.empty()),
            calc=lambda c, o: o.set_value(self._payload(c)))

    def _decode(self, data):
        obstacles, utime = messages.decode_obstacles(data)
        if self._expected is not None:
            _, people = obstacles.split_people()
            got = (people.sphere_regions, people.cylinder_regions)
            if got != self._expected:  # someone expected is missing: that is no data
                raise messages.MessageError(
                    f"lcmt_erg_obstacles: the people's rows {got} are not the expected "
                    f"{self._expected}")
        return obstacles, utime


class CommandBounds:
    """The command that keeps the robot within its limits at the measured state x = [q; q̇],
    per mode: torque (the command is τ − g(q), libfranka adding g): |τ_i| <= τ_max,i;
    velocity: |q̇_cmd,i| <= q̇_max,i; position (the driver's PD+g, τ = K_P(q_cmd − q) −
    K_D q̇ + g): q_cmd,i within q_i + (±τ_max,i + K_D,i q̇_i − g_i)/K_P,i. `tau_max` and
    `qd_max` [N·m, rad/s]; `gravity` the controller's model (a ChainModel, the load the
    robot is configured with); `kp`, `kd` the driver's gains (position)."""

    def __init__(self, *, mode: int, tau_max, qd_max, gravity: ChainModel, kp=None, kd=None):
        self._mode = int(mode)
        self._tau_max, self._qd_max = np.asarray(tau_max, float), np.asarray(qd_max, float)
        self._model = gravity
        self._g = gravity_only(gravity, np.zeros(len(self._tau_max)))  # compiled now
        if self._mode == POSITION_MODE and (kp is None or kd is None):
            raise ValueError("position mode needs the driver's kp and kd")
        self._kp = None if kp is None else np.asarray(kp, float)
        self._kd = None if kd is None else np.asarray(kd, float)

    def __call__(self, x) -> tuple[np.ndarray, np.ndarray]:
        n = len(self._tau_max)
        q, v = x[:n], x[n:]
        if self._mode == VELOCITY_MODE:
            return -self._qd_max, self._qd_max
        g = gravity_only(self._model, q, self._g)
        if self._mode == TORQUE_MODE:
            return -self._tau_max - g, self._tau_max - g
        base = q + (self._kd * v - g) / self._kp
        return base - self._tau_max / self._kp, base + self._tau_max / self._kp


class CommandOutbox(LeafSystem):
    """Publishes the controller's command as lcmt_panda_command every period.

    .. pydrake_system::

        name: CommandOutbox
        input_ports:
        - command
        - status_age
        - state (with bounds)
        - status_time (with max_lateness)
        output_ports:
        - counts
        - last_sent

    `command` is τ without g(q) (torque mode), q̇ (velocity mode) or q (position mode). A
    command that is not finite is never sent. While the status is older than
    `max_status_age`, velocity mode sends q̇ = 0 (a stop needs no state), the other modes
    send nothing (no torque is safe without the state; in position mode the driver holds
    the last q): the robot's own expiry then acts (drake-franka-driver's --expire_sec:
    gravity compensation and damping, zero velocity). With `bounds` (CommandBounds) no
    command beyond the robot's limits leaves: it is clipped to them at the status state
    `state` and counted (position mode: withheld and counted as clipped — a clipped q is
    not the one whose hold was verified, the last one sent is). With `max_lateness` [s], a command sent later than its schedule
    (the status's age on the wall clock, `status_time` its utime, beyond its age on the
    simulator's, `status_age`: the process fell behind, and the command would reach the
    robot later than the controller assumed) is withheld like one from stale status; in
    position mode so is a command computed from a status measured before the last command
    sent had acted (`status_time` < its send + `unseen_margin`): a process catching up
    after a stall would otherwise send one command per tick in a burst, each planned as if
    the one before had been held for a period.
    The decision, the send and the count are one discrete update (one verdict per tick).
    `counts` are cumulative, one per tick: OUTBOX_COUNTS; `last_sent` the values of the
    last command that left (NaN before the first): what the robot executes, which a
    governor whose command was withheld or clipped must plan from.
    """

    def __init__(self, *, lcm: DrakeLcmInterface, channel: str, period: float,
                 control_mode: int, max_status_age: float, num_joints: int = 7,
                 offset: float = 0.0, clock: str = "sim", bounds: CommandBounds | None = None,
                 max_lateness: float | None = None, unseen_margin: float = 1e-3):
        super().__init__()
        self._lcm, self._channel, self._mode, self._clock = lcm, channel, int(control_mode), clock
        self._max_age = float(max_status_age)
        self._bounds = bounds
        self._command = self.DeclareVectorInputPort(name="command", size=num_joints)
        self._status_age = self.DeclareVectorInputPort(name="status_age", size=1)
        self._state = (self.DeclareVectorInputPort(name="state", size=2 * num_joints)
                       if bounds is not None else None)
        self._max_lateness = None if max_lateness is None else float(max_lateness)
        self._status_time = (self.DeclareVectorInputPort(name="status_time", size=1)
                             if max_lateness is not None else None)
        self._counts_index = self.DeclareDiscreteState(len(OUTBOX_COUNTS))
        self._sent_index = self.DeclareDiscreteState(np.full(num_joints, np.nan))
        self._sent_time_index = self.DeclareDiscreteState(np.full(1, -np.inf))
        self._unseen_margin = float(unseen_margin)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=offset,
                                                update=self._send)
        self.DeclareStateOutputPort("counts", self._counts_index)
        self.DeclareStateOutputPort("last_sent", self._sent_index)

    def _verdict(self, context) -> tuple[int, np.ndarray, bool]:
        """(_SEND, or the OUTBOX_COUNTS index of why it is withheld; the command to send;
        whether it was clipped)."""
        command = self._command.Eval(context)
        age = self._status_age.Eval(context)[0]
        if not age <= self._max_age:
            return _STALE, command, False
        if self._status_time is not None:
            measured = self._status_time.Eval(context)[0]
            wall_age = clock_seconds(context, self._clock) - measured
            if not wall_age - age <= self._max_lateness:
                return _LATE, command, False
            last = context.get_discrete_state(self._sent_time_index).get_value()[0]
            if self._mode == POSITION_MODE and not measured >= last + self._unseen_margin:
                return _LATE, command, False
        if not np.all(np.isfinite(command)):
            return _NONFINITE, command, False
        if self._bounds is None:
            return _SEND, command, False
        x = self._state.Eval(context)
        if not np.all(np.isfinite(x)):
            return _STALE, command, False
        lo, hi = self._bounds(x)
        clipped = np.clip(command, lo, hi)
        beyond = bool(np.any(clipped != command))
        if beyond and self._mode == POSITION_MODE:
            # A clipped q_v is one the governor never verified: the driver keeps the last
            # one, whose hold was verified (counted as clipped, not sent).
            return _CLIPPED, command, False
        return _SEND, clipped, beyond

    def _send(self, context, state):
        verdict, command, clipped = self._verdict(context)
        counts = context.get_discrete_state(self._counts_index).get_value().copy()
        counts[verdict] += 1
        counts[_CLIPPED] += float(clipped)
        state.set_value(self._counts_index, counts)
        if verdict in (_STALE, _LATE) and self._mode == VELOCITY_MODE:
            verdict, command = _SEND, np.zeros_like(command)  # a stop needs no state
        if verdict == _SEND:
            state.set_value(self._sent_index, command)
            state.set_value(self._sent_time_index, [clock_seconds(context, self._clock)])
            self._lcm.Publish(channel=self._channel, buffer=messages.make_command(
                utime=clock_utime(context, self._clock),
                control_mode=self._mode, values=command))


class ObstacleOutbox(LeafSystem):
    """Publishes an obstacle set (a scenario's people) as lcmt_erg_obstacles.

    .. pydrake_system::

        name: ObstacleOutbox
        input_ports:
        - obstacles

    Only the people's rows are sent (the controller knows the scenario's static obstacles
    itself); utime is the time of the publish on `clock`, when the source's primitives
    hold. A set that cannot be encoded (not finite) is not sent.
    """

    def __init__(self, *, lcm: DrakeLcmInterface, channel: str, period: float,
                 clock: str = "sim"):
        super().__init__()
        self._lcm, self._channel, self._clock = lcm, channel, clock
        self._obstacles = self.DeclareAbstractInputPort(
            name="obstacles", model_value=AbstractValue.Make(ObstacleSet.empty()))
        self.DeclarePeriodicPublishEvent(period_sec=period, offset_sec=0.0,
                                         publish=self._publish)

    def _publish(self, context):
        _, people = self._obstacles.Eval(context).split_people()
        try:
            data = messages.encode_obstacles(
                people, utime=clock_utime(context, self._clock))
        except messages.MessageError:  # not finite: send nothing, the receiver's data age
            return
        self._lcm.Publish(channel=self._channel, buffer=data)


class GravityRemoved(LeafSystem):
    """τ − g(q): a controller's actuation as libfranka's torque interface takes it (the
    robot adds g(q) of its configured load itself).

    .. pydrake_system::

        name: GravityRemoved
        input_ports:
        - actuation
        - state
        output_ports:
        - torque

    g(q) is the controller's model's (`controller_plant`; on a real Panda its load must be
    the one configured in the robot). A non-finite state or actuation gives NaN, which
    CommandOutbox does not send.
    """

    def __init__(self, *, controller_plant: MultibodyPlant):
        super().__init__()
        self._model = ChainModel.from_plant(controller_plant, point_frames=[])
        n = controller_plant.num_velocities()
        self._n = n
        self._g = gravity_only(self._model, np.zeros(n))  # compiled now, not in the loop
        self._actuation = self.DeclareVectorInputPort(name="actuation", size=n)
        self._state = self.DeclareVectorInputPort(name="state", size=2 * n)
        self.DeclareVectorOutputPort(name="torque", size=n, calc=self._calc)

    def _calc(self, context, output):
        x = self._state.Eval(context)
        tau = self._actuation.Eval(context)
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(tau))):
            output.SetFromVector(np.full(self._n, np.nan))
            return
        output.SetFromVector(tau - gravity_only(self._model, x[: self._n], self._g))


class WithStaticObstacles(LeafSystem):
    """The scenario's static obstacles (known to the controller) merged with sensed ones.

    .. pydrake_system::

        name: WithStaticObstacles
        input_ports:
        - obstacles
        output_ports:
        - obstacles
    """

    def __init__(self, *, static: ObstacleSet):
        super().__init__()
        self._static = static
        self._sensed = self.DeclareAbstractInputPort(
            name="obstacles", model_value=AbstractValue.Make(ObstacleSet.empty()))
        self.DeclareAbstractOutputPort(
            name="obstacles", alloc=lambda: AbstractValue.Make(ObstacleSet.empty()),
            calc=lambda c, o: o.set_value(ObstacleSet.merged([self._static,
                                                               self._sensed.Eval(c)])))


class StatusOutbox(LeafSystem):
    """Publishes the robot side's lcmt_panda_status every period, as drake-franka-driver
    does: utime on `clock` at the publish, measured q, q̇ and the applied τ.

    .. pydrake_system::

        name: StatusOutbox
        input_ports:
        - state
        - torque
        - robot_mode

    `robot_mode` is 1 once the driver has exited (FrankaDriver's diagnostics `exited`):
    then nothing is published, as drake-franka-driver publishes nothing after a reflex;
    before, robot_mode is kMove. pydrake's PandaStatusSender builds the same message but
    stamps it with the simulator's time only; the driver stamps the wall clock, and
    receivers age status by it.
    """

    def __init__(self, *, lcm: DrakeLcmInterface, channel: str, period: float,
                 control_mode: int, clock: str = "sim", num_joints: int = 7):
        super().__init__()
        if clock not in CLOCKS:
            raise ValueError(f"clock must be one of {CLOCKS}, got {clock!r}")
        self._lcm, self._channel, self._clock = lcm, channel, clock
        self._n, self._mode = num_joints, int(control_mode)
        self._state = self.DeclareVectorInputPort(name="state", size=2 * num_joints)
        self._torque = self.DeclareVectorInputPort(name="torque", size=num_joints)
        self._robot_mode = self.DeclareVectorInputPort(name="robot_mode", size=1)
        self.DeclarePeriodicPublishEvent(period_sec=period, offset_sec=0.0,
                                         publish=self._publish)
        self.DeclareForcedPublishEvent(self._publish)

    def _publish(self, context):
        if self._robot_mode.Eval(context)[0] > 0:  # the driver has exited: no status
            return
        x, tau = self._state.Eval(context), self._torque.Eval(context)
        n = self._n
        msg = lcmt_panda_status()
        msg.utime = clock_utime(context, self._clock)
        msg.robot_utime = int(round(context.get_time() * 1e6))
        msg.num_joints = n
        msg.joint_position, msg.joint_velocity = list(x[:n]), list(x[n:])
        msg.joint_torque = msg.joint_torque_desired = list(tau)
        for name in ("joint_position_desired", "joint_velocity_desired",
                     "joint_acceleration_desired", "joint_torque_external"):
            setattr(msg, name, [0.0] * n)
        msg.control_command_success_rate = 1.0
        msg.robot_mode = lcmt_panda_status.kMove
        msg.control_mode = self._mode
        self._lcm.Publish(channel=self._channel, buffer=msg.encode())
