"""Scenario diagrams split at the LCM seam: the robot side (`sim-robot`), the controller side
(`serve`), the people (`people`), or all three in one diagram (`run --lcm`).

The sides share no control port: the controller's station is the LCM one
(erg_drake.station.lcm: its state comes from lcmt_panda_status and its command leaves as
lcmt_panda_command), the people arrive as lcmt_erg_obstacles. In one diagram, the loggers
and the Meshcat recording still watch both sides (the ghost q_v, the true people), as
observers only. The logger names are the direct run's, so the run log and `erg-drake
check` are the same; LOG_ACTUATION is the torque the robot side applies.
"""

from __future__ import annotations

from pydrake.geometry import Meshcat
from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.lcm import LcmInterfaceSystem
from pydrake.systems.primitives import Multiplexer

from erg_drake import names
from erg_drake.controllers import make_controller
from erg_drake.lcm_io.systems import ObstacleOutbox
from erg_drake.obstacles.geometry import ObstacleSet
from erg_drake.references.sources import add_references
from erg_drake.run.diagram import (
    MOVING_OBSTACLE_LOG_PERIOD, add_reference_drawings, connect_controller, log_controller,
    log_obstacles, log_robot, log_true_separation)
from erg_drake.runlog import ObstacleLayout, add_logger
from erg_drake.scenario.derived import controller_plant_for
from erg_drake.schema import Scenario
from erg_drake.station.lcm import (
    COMMAND_INPUTS, control_mode, deployed, lcm_station_senses_aged_obstacles, make_lcm_robot,
    make_lcm_station, velocity_command_delay)
from erg_drake.station.station import add_obstacle_source

SIDES = ("robot", "people", "controller")


def build_lcm_diagram(scenario: Scenario, lcm: DrakeLcmInterface, sides=SIDES,
                      meshcat: Meshcat | None = None, clock: str = "sim") -> Diagram:
    """The scenario's `sides` (a subset of SIDES), joined only by `lcm`'s messages, with
    utimes on `clock` (erg_drake.lcm_io.systems.CLOCKS: "wall" to talk to other processes
    or drake-franka-driver).

    A Meshcat recording needs the robot side (its SceneGraph). The scenario is first made
    what its deployment runs (erg_drake.station.lcm.deployed).
    """
    scenario = deployed(scenario)  # as the deployment runs it (position: the driver's loop)
    sides = set(sides)
    if not sides or not sides <= set(SIDES):
        raise ValueError(f"sides must be a non-empty subset of {SIDES}, got {sorted(sides)}")
    if meshcat is not None and "robot" not in sides:
        raise ValueError("a recording needs the robot side")
    builder = DiagramBuilder()
    builder.AddNamedSystem("lcm", LcmInterfaceSystem(lcm))
    kind = scenario.controller.type
    robot = truth = layout = None
    if "robot" in sides:
        robot = builder.AddSystem(make_lcm_robot(scenario, lcm, clock=clock, meshcat=meshcat,
                                                 ghost=kind != "braking_qp"))
        log_robot(builder, scenario, robot.GetOutputPort(names.TRUE_STATE_PORT),
                  robot.GetOutputPort(names.ACTUATION_PORT))
        step = scenario.plant.time_step
        add_logger(builder, robot.GetOutputPort(names.ROBOT_DIAGNOSTICS_PORT),
                   names.LOG_LCM_ROBOT, step)
        add_logger(builder, robot.GetOutputPort(names.COMMAND_COUNTS_PORT),
                   names.LOG_LCM_COMMAND_COUNTS, step)
        add_logger(builder, robot.GetOutputPort(names.COMMAND_AGE_PORT),
                   names.LOG_LCM_COMMAND_AGE, step)
        truth = robot.GetOutputPort(names.TRUE_OBSTACLES_PORT)
        vector = robot.GetOutputPort(names.OBSTACLES_VECTOR_PORT)
        layout = ObstacleLayout.of(names.find_system(robot, names.OBSTACLES))
    elif "people" in sides:
        source = add_obstacle_source(builder, scenario, ObstacleSet.from_config(scenario.obstacles))
        truth, vector = source.GetOutputPort("obstacles"), source.GetOutputPort("obstacles_vector")
        layout = ObstacleLayout.of(source)
    if layout is not None:  # the truth, logged
        log_obstacles(builder, scenario, layout, vector)
    if "people" in sides and scenario.humans:
        outbox = builder.AddNamedSystem(names.OBSTACLE_OUTBOX, ObstacleOutbox(
            lcm=lcm, channel=scenario.lcm.obstacles_channel, period=scenario.lcm.obstacles_period,
            clock=clock))
        builder.Connect(truth, outbox.GetInputPort("obstacles"))
    if "controller" in sides:
        controller, references = _add_controller_side(builder, scenario, lcm, clock, truth)
        if robot is not None and robot.HasInputPort(names.GHOST_Q_PORT):
            builder.Connect(controller.GetOutputPort(names.Q_APPLIED_PORT),
                            robot.GetInputPort(names.GHOST_Q_PORT))
    elif meshcat is not None:
        references = add_references(builder, scenario)
    if meshcat is not None:
        add_reference_drawings(builder, scenario, meshcat, references)
    if robot is not None:  # a reflex monitor and the tools read these
        builder.ExportOutput(robot.GetOutputPort(names.TRUE_STATE_PORT), names.STATE_PORT)
        builder.ExportOutput(robot.GetOutputPort(names.ACTUATION_PORT), names.ACTUATION_PORT)
    diagram = builder.Build()
    diagram.set_name(f"{scenario.name or 'erg_drake'}_lcm_{'_'.join(s for s in SIDES if s in sides)}")
    return diagram


def _add_controller_side(builder: DiagramBuilder, scenario: Scenario, lcm: DrakeLcmInterface,
                         clock: str, truth=None):
    """The LCM station → the scenario's controller (and its loggers); `truth`: the true
    obstacles when the robot side is in the same diagram (observers only)."""
    kind = scenario.controller.type
    mode = control_mode(scenario)
    station = builder.AddSystem(make_lcm_station(scenario, lcm, clock=clock))
    references = add_references(builder, scenario)
    aged = lcm_station_senses_aged_obstacles(scenario)
    controller = builder.AddSystem(make_controller(
        scenario, controller_plant=controller_plant_for(scenario), aged_obstacles=aged,
        pd_on_robot=mode == "position", command_latency=scenario.lcm.command_latency,
        command_delay=velocity_command_delay(scenario) if mode == "velocity" else 0.0))
    state = station.GetOutputPort(names.STATE_PORT)
    command = station.GetInputPort(COMMAND_INPUTS[mode])
    connect_controller(builder, scenario, controller, references, state=state,
                       obstacles=station.GetOutputPort(names.OBSTACLES_PORT), command=command,
                       command_port=names.Q_APPLIED_PORT if mode == "position" else None)
    if controller.HasInputPort(names.STATE_AGE_PORT):
        builder.Connect(station.GetOutputPort(names.STATUS_AGE_PORT),
                        controller.GetInputPort(names.STATE_AGE_PORT))
        builder.Connect(station.GetOutputPort(names.STATUS_TIME_PORT),
                        controller.GetInputPort(names.STATE_TIME_PORT))
        builder.Connect(station.GetOutputPort(names.COMMAND_SENT_PORT),
                        controller.GetInputPort(names.Q_IN_FORCE_PORT))
    log_controller(builder, scenario, controller, references)
    if kind == "braking_qp" and truth is not None:  # the people's truth beside what arrived
        log_true_separation(builder, scenario, truth, state)
    step = scenario.plant.time_step
    if station.HasOutputPort(names.OBSTACLE_AGE_PORT):
        add_logger(builder, station.GetOutputPort(names.OBSTACLE_AGE_PORT),
                   names.LOG_OBSTACLE_AGE, MOVING_OBSTACLE_LOG_PERIOD)
        add_logger(builder, station.GetOutputPort(names.OBSTACLE_COUNTS_PORT),
                   names.LOG_LCM_OBSTACLES, step)
    seam = builder.AddSystem(Multiplexer([1, 3]))
    builder.Connect(station.GetOutputPort(names.STATUS_AGE_PORT), seam.get_input_port(0))
    builder.Connect(station.GetOutputPort(names.STATUS_COUNTS_PORT), seam.get_input_port(1))
    add_logger(builder, seam.get_output_port(), names.LOG_LCM_STATUS, step)
    add_logger(builder, station.GetOutputPort(names.OUTBOX_COUNTS_PORT), names.LOG_LCM_OUTBOX, step)
    return controller, references
