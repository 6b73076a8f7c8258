"""The station at the LCM seam: the controller's view of a robot reached over LCM, and the
simulated robot behind LCM (`erg-drake sim-robot`).

`make_lcm_station(scenario, lcm, clock=...)` exports the simulated station's control ports
— `state`, `obstacles`, and the command input of the deployment's control mode — so a
controller subdiagram is wired to it exactly as to make_station's. Between them and the
robot there are only drake-franka-driver's messages (erg_drake.lcm_io):

.. pydrake_system::

    name: lcm_station
    input_ports:
    - q_command (position) | velocity_command (velocity) | actuation (torque)
    output_ports:
    - state
    - obstacles
    - obstacle_age (with people)
    - status_age
    - status_time
    - status_counts
    - outbox_counts
    - command_sent
    - obstacle_counts (with people)

Per lcm.control_mode (`control_mode`: auto resolved):
- position: the governor's q_v is the command, sent every ERG period lcm.command_latency
  after its update (less half a plant period, in time for the driver's next tick);
  drake-franka-driver runs PD+g on it at 1 kHz in its own loop and holds the last one for
  ever. The status is drained just before each update. The governor's model is that loop
  (`deployed`: the driver's gains, a failsafe that holds).
- velocity: the braking QP's q̇ every millisecond; the robot's velocity loop tracks it.
- torque: τ without the controller model's g(q) every millisecond (libfranka adds the
  robot's own): PD+g in this process, on the 1 kHz path.
Across the seam in position mode, who executes what (the argument of
erg_drake.erg.failsafe, "Holding", carried over the messages):
- the 1 kHz loop is the driver's C++ PD+g, never Python: it applies the newest q it has
  received, and holds it for ever when nothing newer comes (no expiry in this mode);
- every q_v that leaves was verified, before it left, to be safe to hold for ever from the
  status it was computed from, advanced by that status's age plus lcm.command_latency
  (when the driver first applies it) under the q_v then in force;
- so whatever fails, the driver is executing a verified hold: a late status (older than
  lcm.max_status_age: the governor holds q_v), stale people (the governor holds q_v), an
  update that overran its schedule (its command is withheld, CommandOutbox), a command
  lost on the wire, or the governor process stopped or killed — in each case the driver
  keeps the last q_v that arrived, which was verified from a state the arm had;
- a status outside the envelope of the verified prediction (the model or the timing was
  wrong) makes the governor hold q_v rather than plan from a state it never predicted
  (GovernorParams.envelope); the next ticks resume from the measured state.
What is proven rests on the exact model of the arm and the driver's law (the gains of
lcm.driver); the loop's timing (statuses every millisecond, the driver's packets on time) is
measured (`erg-drake bench seam`), not proven.
No command beyond the robot's limits leaves (CommandBounds: clipped and counted), nor one
later than its schedule by lcm.max_command_lateness (withheld and counted). The
people arrive on lcm.obstacles_channel and are aged by their utime (a person expected by
the scenario but missing from a message makes it malformed); the scenario's static
obstacles are known to the controller.

`make_lcm_robot(scenario, lcm, clock=...)` is the other side: the simulated station behind
CommandInbox → FrankaDriver (drake-franka-driver + libfranka + the arm, per mode, with its
flags `lcm.driver`), publishing lcmt_panda_status every plant period until the driver
exits; it exports the station's truth (`true_state`, `true_obstacles`, `obstacles_vector`,
`actuation`: the motor torque) and its records (`robot_diagnostics`, `command_counts`,
`command_age`: of the newest valid command, on the robot's clock).
"""

from __future__ import annotations

import copy
import shlex

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer

from erg_drake import names
from erg_drake.humans.config import human_model, make_motion
from erg_drake.humans.systems import HumanObstacleSource
from erg_drake.lcm_io import driver
from erg_drake.lcm_io.robot import FRANKA_DRIVER_DIAGNOSTICS, FrankaDriver
from erg_drake.lcm_io.systems import (
    PANDA_CONTROL_MODES, POSITION_MODE, CommandBounds, CommandInbox,
    CommandOutbox, GravityRemoved, ObstacleInbox, StatusInbox, StatusOutbox, WithStaticObstacles)
from erg_drake.model.chain import ChainModel
from erg_drake.model.robot import panda_limits
from erg_drake.obstacles.geometry import ObstacleSet
from erg_drake.obstacles.sources import StaticObstacleSource
from erg_drake.scenario.derived import controller_plant_for
from erg_drake.schema import Scenario
from erg_drake.station.station import aged_obstacles, make_station

BRAKE_TIME = 0.01  # [s] the stand-in's brake after a reflex: speed decay time constant

COMMAND_INPUTS = {"position": "q_command", "velocity": names.VELOCITY_COMMAND_PORT,
                  "torque": names.ACTUATION_PORT}
"""A resolved control mode → the LCM station's command input."""


def control_mode(scenario: Scenario) -> str:
    """lcm.control_mode with auto resolved: position, or velocity for braking_qp."""
    mode = scenario.lcm.control_mode
    if mode == "auto":
        return "velocity" if scenario.controller.type == "braking_qp" else "position"
    return mode


def driver_gains(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """(K_P, K_D) of drake-franka-driver's position loop: its tables × lcm.driver's scales."""
    d = scenario.lcm.driver
    return driver.KP_TABLE * d.torque_kp_scale, driver.KD_TABLE * d.torque_kd_scale


def deployed(scenario: Scenario) -> Scenario:
    """The scenario as its LCM deployment runs it. In position mode the 1 kHz loop is the
    driver's PD+g (its gains, not controller.kp/kd) and the robot holds the last command
    when the governor falls silent, so the governor models those gains and verifies a
    failsafe that holds (erg.failsafe.braking false). Its prediction then steps at the
    plant's period (the driver's 1 ms, the simulated plant's own scheme), over the same
    horizon: with the driver's stiff gains a 2 ms step is at the edge of the symplectic
    scheme's stability (dt·λ_max(M⁻¹K_D) reaches 1.97 at 2 ms near q = [0.4, −0.3, 0,
    −2.4, 0, 2.2, 0.8], 0.98 at 1 ms), and the predictions of large steps diverged."""
    mode = control_mode(scenario)
    if mode == "velocity":
        return _velocity_deployed(scenario)
    if mode != "position":
        return scenario
    s = copy.deepcopy(scenario)
    kp, kd = driver_gains(scenario)
    s.controller.kp, s.controller.kd = kp.tolist(), kd.tolist()
    s.erg.failsafe.braking = False
    dt = scenario.plant.time_step
    if s.erg.prediction_dt > dt:
        horizon = s.erg.prediction_dt * s.erg.prediction_steps
        s.erg.prediction_dt, s.erg.prediction_steps = dt, int(round(horizon / dt))
    return s


def _velocity_deployed(scenario: Scenario) -> Scenario:
    """Velocity mode: libfranka's limiter (FR3) brakes at most with its acceleration and
    jerk (the caps of eqs. 3-5). (That the driver re-applies a late command until it is
    --expire_sec old is one more delay in eq. 4: the controller's command_delay.)"""
    s = copy.deepcopy(scenario)
    b = s.braking
    a_max, j_max = float(driver.FR3_MAX_JOINT_ACCELERATION[0]), float(driver.FR3_MAX_JOINT_JERK[0])
    b.acceleration_cap = a_max if b.acceleration_cap is None else min(b.acceleration_cap, a_max)
    b.jerk_cap = j_max if b.jerk_cap is None else min(b.jerk_cap, j_max)
    return s


def driver_command_line(scenario: Scenario, url: str | None = None) -> str:
    """drake-franka-driver's command line on the robot's host for this scenario: its control
    mode (auto resolved), channels and the flags of lcm.driver that the robot side models
    (FR3: franka_driver_v5; FE3 Panda: _v4). Gravity stays with the robot (libfranka adds
    it); the robot's load must be configured as the controller's payload."""
    m, d, mode = scenario.lcm, scenario.lcm.driver, control_mode(scenario)
    url = url or m.url
    if url.startswith("memq"):  # in-process only: the driver is another process
        url = "udpm://239.255.76.67:7667?ttl=0"
    flags = ["--robot_ip_address=<ip>", f"--control_mode={mode}",
             shlex.quote(f"--lcm_url={url}"), f"--lcm_status_channel={m.status_channel}",
             f"--lcm_command_channel={m.command_channel}",
             f"--low_pass_freq={d.low_pass_freq:g}", f"--joint_torque_limit={d.joint_torque_limit:g}"]
    if mode == "position":
        flags += ["--use_torque_for_position", f"--torque_kp_scale={d.torque_kp_scale:g}",
                  f"--torque_kd_scale={d.torque_kd_scale:g}",
                  f"--torque_coriolis_scale={d.torque_coriolis_scale:g}",
                  f"--torque_inertia_scale={d.torque_inertia_scale:g}",
                  f"--diff_low_pass_freq={d.diff_low_pass_freq:g}"]
        if d.torque_zero_desired_velocity:
            flags.append("--torque_zero_desired_velocity")
    else:
        flags.append(f"--expire_sec={d.expire_sec:g}")
        if mode == "torque":  # the expiry's damping is K_D × this scale
            flags.append(f"--torque_kd_scale={d.torque_kd_scale:g}")
    return " \\\n    ".join(["bazel-bin/franka-driver/franka_driver_v5"] + flags)


def velocity_command_delay(scenario: Scenario) -> float:
    """[s] (velocity mode) how long after the state it was computed from a q̇ command may
    still act (the braking QP's eq. 4 response time grows by it): the state up to
    lcm.max_status_age old when the command is sent (half a plant period after the drain,
    up to lcm.max_command_lateness late), then re-applied by the driver until it is
    --expire_sec old."""
    m = scenario.lcm
    return (m.max_status_age + scenario.plant.time_step / 2 + m.max_command_lateness
            + m.driver.expire_sec)


def driver_params(scenario: Scenario) -> driver.Params:
    """The robot side's driver model: lcm.driver's flags, the model's limits, the velocity
    loop of braking.interface_bandwidth, the controller's gains for the brake."""
    d, limits = scenario.lcm.driver, panda_limits(controller_plant_for(scenario))
    s = deployed(scenario)
    return driver.Params(
        mode=control_mode(scenario), expire_sec=d.expire_sec, low_pass_freq=d.low_pass_freq,
        diff_low_pass_freq=d.diff_low_pass_freq, torque_kp_scale=d.torque_kp_scale,
        torque_kd_scale=d.torque_kd_scale, torque_coriolis_scale=d.torque_coriolis_scale,
        torque_inertia_scale=d.torque_inertia_scale,
        torque_zero_desired_velocity=d.torque_zero_desired_velocity,
        joint_torque_limit=d.joint_torque_limit, tau_max=limits.tau_max, qd_max=limits.qd_max,
        velocity_bandwidth=scenario.braking.interface_bandwidth, velocity_coriolis=True,
        communication_ticks=driver.COMMUNICATION_REFLEX_TICKS,
        brake_kp=np.asarray(s.controller.kp, float),
        brake_time=BRAKE_TIME,
        brake_lock_speed=0.01)


def lcm_station_senses_aged_obstacles(scenario: Scenario) -> bool:
    """The LCM station's `obstacles` come through AgedObstacles (the people's messages)."""
    return bool(scenario.humans)


def make_lcm_station(scenario: Scenario, lcm: DrakeLcmInterface, *, clock: str = "sim") -> Diagram:
    """The controller side's station over LCM (module docstring), utimes on `clock`
    (erg_drake.lcm_io.systems.CLOCKS)."""
    m, step = scenario.lcm, scenario.plant.time_step
    name = control_mode(scenario)
    mode = PANDA_CONTROL_MODES[name]
    controller_plant = controller_plant_for(scenario)
    limits = panda_limits(controller_plant)
    builder = DiagramBuilder()
    if mode == POSITION_MODE:  # drained just before each governor update, sent in time for
        period = scenario.erg.period  # its use command_latency after it
        status_offset, command_offset = period - step / 2, m.command_latency - step / 2
    else:
        period, status_offset, command_offset = step, 0.0, step / 2
    status = builder.AddNamedSystem(names.STATUS_INBOX, StatusInbox(
        lcm=lcm, channel=m.status_channel, period=period, max_status_age=m.max_status_age,
        clock=clock, limits=limits, offset=status_offset))
    state = status.GetOutputPort("state")
    static = ObstacleSet.from_config(scenario.obstacles)
    if scenario.humans:  # people expected: their data are required (no data = stale data)
        people = HumanObstacleSource(  # not added: what the scenario's people look like
            people=[(make_motion(h), human_model(h)) for h in scenario.humans])
        inbox = builder.AddNamedSystem(names.OBSTACLE_INBOX, ObstacleInbox(
            lcm=lcm, channel=m.obstacles_channel, period=m.obstacles_period, clock=clock,
            expected_regions=people.obstacle_regions))
        merged = builder.AddNamedSystem("obstacles_for_controller",
                                        WithStaticObstacles(static=static))
        builder.Connect(aged_obstacles(builder, scenario, inbox.GetOutputPort("obstacles"),
                                       inbox.GetOutputPort("obstacle_age")),
                        merged.GetInputPort("obstacles"))
        builder.ExportOutput(inbox.GetOutputPort("obstacle_age"), names.OBSTACLE_AGE_PORT)
        builder.ExportOutput(inbox.GetOutputPort("counts"), names.OBSTACLE_COUNTS_PORT)
    else:  # the scenario's static obstacles, known to the controller
        merged = builder.AddNamedSystem("obstacles_for_controller",
                                        StaticObstacleSource(obstacles=static))
    kp, kd = driver_gains(scenario)
    bounds = CommandBounds(mode=mode, tau_max=limits.tau_max, qd_max=limits.qd_max,
                           gravity=ChainModel.from_plant(controller_plant, point_frames=[]),
                           kp=kp, kd=kd)
    # The status may be max_status_age old at the drain, and it is sent that much later.
    send_age = m.max_status_age + (command_offset - status_offset) % period
    outbox = builder.AddNamedSystem(names.COMMAND_OUTBOX, CommandOutbox(
        lcm=lcm, channel=m.command_channel, period=period, control_mode=mode,
        max_status_age=send_age, offset=command_offset, clock=clock, bounds=bounds,
        max_lateness=m.max_command_lateness))
    builder.Connect(status.GetOutputPort("last_state"), outbox.GetInputPort("state"))
    builder.Connect(status.GetOutputPort("status_time"), outbox.GetInputPort("status_time"))
    if name == "torque":
        without_g = builder.AddNamedSystem(names.GRAVITY_REMOVED,
                                           GravityRemoved(controller_plant=controller_plant))
        builder.Connect(state, without_g.GetInputPort("state"))
        builder.ExportInput(without_g.GetInputPort("actuation"), COMMAND_INPUTS[name])
        builder.Connect(without_g.GetOutputPort("torque"), outbox.GetInputPort("command"))
    else:
        builder.ExportInput(outbox.GetInputPort("command"), COMMAND_INPUTS[name])
    builder.Connect(status.GetOutputPort("status_age"), outbox.GetInputPort("status_age"))
    builder.ExportOutput(state, names.STATE_PORT)
    builder.ExportOutput(merged.GetOutputPort("obstacles"), names.OBSTACLES_PORT)
    builder.ExportOutput(status.GetOutputPort("status_age"), names.STATUS_AGE_PORT)
    builder.ExportOutput(status.GetOutputPort("status_time"), names.STATUS_TIME_PORT)
    builder.ExportOutput(status.GetOutputPort("counts"), names.STATUS_COUNTS_PORT)
    builder.ExportOutput(outbox.GetOutputPort("counts"), names.OUTBOX_COUNTS_PORT)
    builder.ExportOutput(outbox.GetOutputPort("last_sent"), names.COMMAND_SENT_PORT)
    diagram = builder.Build()
    diagram.set_name(names.LCM_STATION)
    return diagram


def make_lcm_robot(scenario: Scenario, lcm: DrakeLcmInterface, *, clock: str = "sim",
                   meshcat: Meshcat | None = None, ghost: bool = False) -> Diagram:
    """The simulated Panda behind LCM (module docstring), utimes on `clock`."""
    m, step = scenario.lcm, scenario.plant.time_step
    mode = PANDA_CONTROL_MODES[control_mode(scenario)]
    builder = DiagramBuilder()
    station = builder.AddNamedSystem(names.STATION, make_station(scenario, meshcat, ghost=ghost))
    true_state = station.GetOutputPort(names.TRUE_STATE_PORT)
    # The load the robot compensates is the one configured in it: the controller's model.
    robot_model = ChainModel.from_plant(controller_plant_for(scenario), point_frames=[])
    # Half a period after the status (erg_drake.lcm_io.systems: the seam's timing).
    inbox = builder.AddNamedSystem(names.COMMAND_INBOX, CommandInbox(
        lcm=lcm, channel=m.command_channel, period=step, control_mode=mode, offset=step / 2,
        clock=clock))
    franka = builder.AddNamedSystem(names.FRANKA_ARM, FrankaDriver(
        params=driver_params(scenario), model=driver.dynamics(robot_model),
        q_initial=scenario.robot.initial_q, period=step, clock=clock))
    builder.Connect(true_state, franka.GetInputPort("state"))
    builder.Connect(inbox.GetOutputPort("command"), franka.GetInputPort("command"))
    builder.Connect(inbox.GetOutputPort("command_utime"), franka.GetInputPort("command_utime"))
    actuation = franka.GetOutputPort("actuation")
    builder.Connect(actuation, station.GetInputPort(names.ACTUATION_PORT))

    status = builder.AddNamedSystem(names.STATUS_OUTBOX, StatusOutbox(
        lcm=lcm, channel=m.status_channel, period=step, control_mode=mode, clock=clock))
    builder.Connect(true_state, status.GetInputPort("state"))
    builder.Connect(actuation, status.GetInputPort("torque"))
    exited = FRANKA_DRIVER_DIAGNOSTICS.index("exited")
    split = builder.AddSystem(Demultiplexer([exited, 1, len(FRANKA_DRIVER_DIAGNOSTICS) - exited - 1]))
    builder.Connect(franka.GetOutputPort("diagnostics"), split.get_input_port())
    builder.Connect(split.get_output_port(1), status.GetInputPort("robot_mode"))

    for port in (names.TRUE_STATE_PORT, names.ACTUATION_PORT, names.TRUE_OBSTACLES_PORT,
                 names.OBSTACLES_VECTOR_PORT):
        builder.ExportOutput(station.GetOutputPort(port), port)
    if station.HasInputPort(names.GHOST_Q_PORT):
        builder.ExportInput(station.GetInputPort(names.GHOST_Q_PORT), names.GHOST_Q_PORT)
    builder.ExportOutput(franka.GetOutputPort("diagnostics"), names.ROBOT_DIAGNOSTICS_PORT)
    builder.ExportOutput(inbox.GetOutputPort("counts"), names.COMMAND_COUNTS_PORT)
    builder.ExportOutput(inbox.GetOutputPort("command_age"), names.COMMAND_AGE_PORT)
    diagram = builder.Build()
    diagram.set_name(names.LCM_ROBOT)
    return diagram
