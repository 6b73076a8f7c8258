"""Scenario diagrams split at the LCM seam: the robot side (`sim-robot`), the controller side
(`serve`), the people (`people`), or all three in one diagram (`run --lcm`).

The sides share no control port: the controller's state comes from lcmt_panda_status and
its command leaves as lcmt_panda_command, the people arrive as lcmt_erg_obstacles. In one
diagram, the loggers and the Meshcat recording still watch both sides (the ghost q_v, the
true people), as observers only. The logger names are the direct run's, so the run log
and `erg-drake check` are the same; LOG_ACTUATION is the torque the robot side applies.
"""

from __future__ import annotations

from pydrake.geometry import Meshcat
from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.lcm import LcmInterfaceSystem
from pydrake.systems.primitives import Demultiplexer, Multiplexer

from erg_drake.lcm_io.systems import (
    CONTROL_MODES,
    FRANKA_ARM_DIAGNOSTICS,
    VELOCITY_MODE,
    CommandInbox,
    CommandOutbox,
    FrankaArm,
    GravityRemoved,
    ObstacleInbox,
    ObstacleOutbox,
    StatusInbox,
    StatusOutbox,
    WithStaticObstacles,
)
from erg_drake.humans.config import human_model, make_motion
from erg_drake.humans.systems import HumanObstacleSource
from erg_drake.model.robot import panda_limits
from erg_drake.obstacles.geometry import ObstacleSet
from erg_drake.obstacles.sources import StaticObstacleSource
from erg_drake.scenario.schema import Scenario
from erg_drake.sim import names
from erg_drake.sim.diagram import (
    CONTROLLER_BUILDERS,
    _add_obstacle_source,
    _add_references,
    _add_visualization,
    _log,
    _plant_actuation,
    _Wiring,
    add_plant,
    add_velocity_interface,
    aged_obstacles,
    controller_plant_for,
    log_obstacles,
)

SIDES = ("robot", "people", "controller")


def build_lcm_diagram(scenario: Scenario, lcm: DrakeLcmInterface, sides=SIDES,
                      meshcat: Meshcat | None = None, clock: str = "sim") -> Diagram:
    """The scenario's `sides` (a subset of SIDES), joined only by `lcm`'s messages, with
    utimes on `clock` (erg_drake.lcm_io.systems.CLOCKS: "wall" to talk to other processes
    or drake-franka-driver).

    A Meshcat recording needs the robot side (its SceneGraph).
    """
    sides = set(sides)
    if not sides or not sides <= set(SIDES):
        raise ValueError(f"sides must be a non-empty subset of {SIDES}, got {sorted(sides)}")
    builder = DiagramBuilder()
    builder.AddNamedSystem("lcm", LcmInterfaceSystem(lcm))
    robot = _add_robot_side(builder, scenario, lcm, clock) if "robot" in sides else None
    world = None
    if "people" in sides or robot is not None:
        world = _add_people(builder, scenario, lcm, publish="people" in sides, clock=clock)
    truth = world.GetOutputPort("obstacles") if world is not None else None
    controller = (_add_controller_side(builder, scenario, lcm, clock, truth)
                  if "controller" in sides else None)
    if meshcat is not None:
        if robot is None:
            raise ValueError("a recording needs the robot side")
        plant, scene_graph, true_state = robot
        references = controller[1] if controller is not None else _add_references(builder, scenario)
        _add_visualization(builder, scenario, scene_graph, meshcat,
                           controller[0].q_applied if controller is not None else None,
                           ObstacleSet.from_config(scenario.obstacles), true_state, world,
                           references)
    diagram = builder.Build()
    diagram.set_name(f"{scenario.name or 'erg_drake'}_lcm_{'_'.join(s for s in SIDES if s in sides)}")
    return diagram


def _add_robot_side(builder: DiagramBuilder, scenario: Scenario, lcm: DrakeLcmInterface,
                    clock: str):
    """The plant behind CommandInbox → FrankaArm, publishing lcmt_panda_status at 1 kHz."""
    m, step = scenario.lcm, scenario.plant.time_step
    mode = CONTROL_MODES[m.control_mode]
    plant, scene_graph, arm = add_plant(builder, scenario)
    true_state = plant.get_state_output_port(arm)
    # The load the robot compensates is the one configured in it: the controller's model.
    robot_model = controller_plant_for(scenario)
    # Half a period after the status (erg_drake.lcm_io.systems: the seam's timing).
    inbox = builder.AddNamedSystem(names.COMMAND_INBOX, CommandInbox(
        lcm=lcm, channel=m.command_channel, period=step, control_mode=mode, offset=step / 2,
        clock=clock))
    command = inbox.GetOutputPort("command")
    if mode == VELOCITY_MODE:  # libfranka's joint-velocity interface, run by the robot
        command = add_velocity_interface(builder, scenario, robot_model, true_state, command)
    franka = builder.AddNamedSystem(names.FRANKA_ARM, FrankaArm(
        robot_plant=robot_model, tau_max=panda_limits(robot_model).tau_max,
        kp=scenario.controller.kp, kd=scenario.controller.kd, period=step,
        command_timeout=m.command_timeout, gravity_included=mode == VELOCITY_MODE))
    builder.Connect(true_state, franka.GetInputPort("state"))
    builder.Connect(command, franka.GetInputPort("command"))
    builder.Connect(inbox.GetOutputPort("command_age"), franka.GetInputPort("command_age"))
    actuation = franka.GetOutputPort("actuation")
    builder.Connect(_plant_actuation(builder, scenario, actuation, true_state),
                    plant.get_actuation_input_port(arm))

    status = builder.AddNamedSystem(names.STATUS_OUTBOX, StatusOutbox(
        lcm=lcm, channel=m.status_channel, period=step, control_mode=mode, clock=clock))
    builder.Connect(true_state, status.GetInputPort("state"))
    builder.Connect(actuation, status.GetInputPort("torque"))
    mode_of = builder.AddSystem(Demultiplexer([1, len(FRANKA_ARM_DIAGNOSTICS) - 1]))
    builder.Connect(franka.GetOutputPort("diagnostics"), mode_of.get_input_port())
    builder.Connect(mode_of.get_output_port(0), status.GetInputPort("robot_mode"))

    _log(builder, true_state, names.LOG_STATE, step)
    _log(builder, actuation, names.LOG_ACTUATION, step)
    _log(builder, franka.GetOutputPort("diagnostics"), names.LOG_LCM_ROBOT, step)
    _log(builder, inbox.GetOutputPort("counts"), names.LOG_LCM_COMMAND_COUNTS, step)
    return plant, scene_graph, true_state


def _add_people(builder: DiagramBuilder, scenario: Scenario, lcm: DrakeLcmInterface,
                publish: bool, clock: str):
    """The scenario's obstacles and people (the truth, logged); with `publish`, the people
    are sent every lcm.obstacles_period."""
    source = _add_obstacle_source(builder, scenario, ObstacleSet.from_config(scenario.obstacles))
    log_obstacles(builder, scenario, source)
    if publish and scenario.humans:
        outbox = builder.AddNamedSystem(names.OBSTACLE_OUTBOX, ObstacleOutbox(
            lcm=lcm, channel=scenario.lcm.obstacles_channel, period=scenario.lcm.obstacles_period,
            clock=clock))
        builder.Connect(source.GetOutputPort("obstacles"), outbox.GetInputPort("obstacles"))
    return source


def _add_controller_side(builder: DiagramBuilder, scenario: Scenario, lcm: DrakeLcmInterface,
                         clock: str, truth=None):
    """StatusInbox → the scenario's controller → CommandOutbox (τ without g, or q̇)."""
    m, step = scenario.lcm, scenario.plant.time_step
    mode = CONTROL_MODES[m.control_mode]
    controller_plant = controller_plant_for(scenario)
    status = builder.AddNamedSystem(names.STATUS_INBOX, StatusInbox(
        lcm=lcm, channel=m.status_channel, period=step, max_status_age=m.max_status_age,
        clock=clock, limits=panda_limits(controller_plant)))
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
        _log(builder, inbox.GetOutputPort("counts"), names.LOG_LCM_OBSTACLES, step)
    else:  # the scenario's static obstacles, known to the controller
        merged = builder.AddNamedSystem("obstacles_for_controller",
                                        StaticObstacleSource(obstacles=static))
    obstacles = merged.GetOutputPort("obstacles")
    references = _add_references(builder, scenario)
    ports = CONTROLLER_BUILDERS[scenario.controller.type](_Wiring(
        builder=builder, scenario=scenario, controller_plant=controller_plant, state=state,
        references=references, obstacles=obstacles,
        # In one diagram the people's truth is logged beside what arrived (an observer).
        true_obstacles=obstacles if truth is None else truth, sensed_differs=truth is not None,
        aged=bool(scenario.humans),
        velocity_interface=mode != VELOCITY_MODE))
    if mode == VELOCITY_MODE:
        command = ports.velocity_command
    else:
        without_g = builder.AddNamedSystem(names.GRAVITY_REMOVED,
                                           GravityRemoved(controller_plant=controller_plant))
        builder.Connect(ports.actuation, without_g.GetInputPort("actuation"))
        builder.Connect(state, without_g.GetInputPort("state"))
        command = without_g.GetOutputPort("torque")
    outbox = builder.AddNamedSystem(names.COMMAND_OUTBOX, CommandOutbox(
        lcm=lcm, channel=m.command_channel, period=step, control_mode=mode,
        max_status_age=m.max_status_age, offset=step / 2, clock=clock))
    builder.Connect(command, outbox.GetInputPort("command"))
    builder.Connect(status.GetOutputPort("status_age"), outbox.GetInputPort("status_age"))
    if ports.q_applied is not None:
        _log(builder, ports.q_applied, names.LOG_Q_APPLIED, step)
    seam = builder.AddSystem(Multiplexer([1, 3]))
    builder.Connect(status.GetOutputPort("status_age"), seam.get_input_port(0))
    builder.Connect(status.GetOutputPort("counts"), seam.get_input_port(1))
    _log(builder, seam.get_output_port(), names.LOG_LCM_STATUS, step)
    _log(builder, outbox.GetOutputPort("counts"), names.LOG_LCM_OUTBOX, step)
    return ports, references
