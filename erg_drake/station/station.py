"""The simulated station: the Panda, its faults, the people's truth, obstacle sensing and
Meshcat, as one diagram with fixed ports.

`make_station(scenario, meshcat=None, ...)` reads like manipulation's MakeHardwareStation:
a named diagram from a scenario dataclass, visualization only when a Meshcat is given,
ports exported under the names of erg_drake.names. The controller-side view of a robot
reached over LCM (erg_drake.station.lcm) exports the same `state`, `obstacles` and
command ports, so a controller subdiagram (erg_drake.controllers) is wired the same way
to either.

.. pydrake_system::

    name: station
    input_ports:
    - actuation (driver "torque")
    - velocity_command (driver "velocity")
    - ghost_q (optional)
    - person_motion_time (optional)
    - person_offset (optional)
    output_ports:
    - state
    - true_state
    - actuation
    - obstacles
    - true_obstacles
    - obstacles_vector
    - obstacle_age (optional)

- `actuation` (input): the torque commanded to the robot [N·m]; the plant receives it after
  the scenario's actuation delay and joint friction (erg_drake.station.faults). With driver
  "velocity" the input is `velocity_command` [rad/s] instead, tracked by the robot's
  joint-velocity interface (Joseph et al.'s robot; JointVelocityInterface).
- `actuation` (output): the commanded torque as the robot's interface received it, before
  the plant clamps it (the run log's `tau`).
- `state`: the measured [q; q̇] (with the scenario's measurement noise); `true_state`:
  the plant's.
- `obstacles`: what the controllers sense (abstract ObstacleSet; with faulty sensing,
  delayed, noisy and made conservative for its age: `obstacle_age` [s]); `true_obstacles`:
  the static obstacles and the people as they are; `obstacles_vector`: the truth flattened
  (the log).
- `ghost_q`: the applied reference q_v drawn as a translucent second Panda (with a Meshcat
  and `ghost`); `person_motion_time`, `person_offset`: the people's clock [s] and a shift
  [m] of every person (with `controllable_people`, erg-drake live).
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import DiscreteTimeDelay, PassThrough
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from erg_drake import names
from erg_drake.braking.systems import JointVelocityInterface
from erg_drake.humans.config import human_model, make_motion
from erg_drake.humans.systems import HumanObstacleSource, HumanVisualizer
from erg_drake.model.robot import PlantMismatch, add_panda, panda_limits
from erg_drake.obstacles.geometry import ObstacleSet
from erg_drake.obstacles.sensing import AgedObstacles, ObstacleSensor
from erg_drake.obstacles.sources import StaticObstacleSource
from erg_drake.scenario.derived import aging_speed, body_for, controller_plant_for
from erg_drake.schema import Scenario
from erg_drake.station import visualization
from erg_drake.station.faults import JointFriction, MeasurementNoise

DRIVERS = ("torque", "velocity")
"""How the station's robot is commanded: a torque, or a joint velocity its interface tracks."""


def make_station(scenario: Scenario, meshcat: Meshcat | None = None, *, driver: str = "torque",
                 ghost: bool = False, controllable_people: bool = False) -> Diagram:
    """The scenario's simulated robot and world (module docstring), named "station"."""
    if driver not in DRIVERS:
        raise ValueError(f"driver must be one of {DRIVERS}, got {driver!r}")
    builder = DiagramBuilder()
    plant, scene_graph, arm = add_plant(builder, scenario)
    true_state = plant.get_state_output_port(arm)
    state = measured_state(builder, scenario, true_state)

    static = ObstacleSet.from_config(scenario.obstacles)
    source = add_obstacle_source(builder, scenario, static, controllable=controllable_people)
    true_obstacles = source.GetOutputPort("obstacles")

    command = builder.AddNamedSystem("command", PassThrough(plant.num_actuated_dofs(arm)))
    if driver == "velocity":
        builder.ExportInput(command.get_input_port(), names.VELOCITY_COMMAND_PORT)
        actuation = add_velocity_interface(builder, scenario, state, command.get_output_port())
    else:
        builder.ExportInput(command.get_input_port(), names.ACTUATION_PORT)
        actuation = command.get_output_port()
    builder.Connect(plant_actuation(builder, scenario, actuation, true_state),
                    plant.get_actuation_input_port(arm))

    builder.ExportOutput(state, names.STATE_PORT)
    builder.ExportOutput(true_state, names.TRUE_STATE_PORT)
    builder.ExportOutput(actuation, names.ACTUATION_PORT)
    builder.ExportOutput(sensed_obstacles(builder, scenario, source), names.OBSTACLES_PORT)
    builder.ExportOutput(true_obstacles, names.TRUE_OBSTACLES_PORT)
    builder.ExportOutput(source.GetOutputPort("obstacles_vector"), names.OBSTACLES_VECTOR_PORT)
    if controllable_people and scenario.humans:
        builder.ExportInput(source.GetInputPort("motion_time"), names.PERSON_MOTION_TIME_PORT)
        builder.ExportInput(source.GetInputPort("offset"), names.PERSON_OFFSET_PORT)

    if meshcat is not None:
        add_visualization(builder, scenario, scene_graph, meshcat, static, true_state, source,
                          ghost=ghost)
    diagram = builder.Build()
    diagram.set_name(names.STATION)
    return diagram


def add_plant(builder: DiagramBuilder, scenario: Scenario):
    """The simulated Panda (with the scenario's payload) and its SceneGraph, at
    robot.initial_q: (plant, scene_graph, arm model instance)."""
    plant, scene_graph = AddMultibodyPlant(scenario.plant, builder)
    plant.set_name(names.PLANT)
    arm = add_panda(plant, payload=scenario.robot.payload, payload_kg=scenario.robot.payload_kg,
                    position_limits=scenario.robot.position_limits,
                    mismatch=PlantMismatch.of(scenario.robot))
    plant.Finalize()
    plant.SetDefaultPositions(arm, np.asarray(scenario.robot.initial_q, float))
    return plant, scene_graph, arm


def add_obstacle_source(builder: DiagramBuilder, scenario: Scenario, static: ObstacleSet,
                        controllable: bool = False):
    """The true obstacles: the static ones, and the scenario's people (HumanObstacleSource;
    `controllable`: driven by the motion_time and offset inputs)."""
    if scenario.humans:
        people = [(make_motion(h), human_model(h)) for h in scenario.humans]
        return builder.AddNamedSystem(names.OBSTACLES, HumanObstacleSource(
            people=people, static_obstacles=static, controllable=controllable))
    return builder.AddNamedSystem(names.OBSTACLES, StaticObstacleSource(obstacles=static))


def measured_state(builder: DiagramBuilder, scenario: Scenario, true_state: OutputPort):
    """The state the controllers see: the plant's, or with measurement noise."""
    f = scenario.faults
    if f.noise_q == 0 and f.noise_v == 0:
        return true_state
    noise = builder.AddNamedSystem("measurement_noise", MeasurementNoise(
        sigma_q=f.noise_q, sigma_v=f.noise_v, period=scenario.plant.time_step, seed=f.noise_seed))
    builder.Connect(true_state, noise.GetInputPort("state"))
    return noise.GetOutputPort("measured_state")


def plant_actuation(builder: DiagramBuilder, scenario: Scenario, commanded: OutputPort,
                    true_state: OutputPort) -> OutputPort:
    """The torque the plant receives: the command, delayed and/or minus joint friction."""
    f = scenario.faults
    port = commanded
    if f.actuation_delay_steps > 0:
        delay = builder.AddNamedSystem("actuation_delay", DiscreteTimeDelay(
            update_sec=scenario.plant.time_step, delay_time_steps=f.actuation_delay_steps,
            vector_size=commanded.size()))
        builder.Connect(port, delay.get_input_port())
        port = delay.get_output_port()
    if f.friction:
        friction = builder.AddNamedSystem("joint_friction", JointFriction(scale=f.friction_scale))
        builder.Connect(true_state, friction.GetInputPort("state"))
        builder.Connect(port, friction.GetInputPort("actuation"))
        port = friction.GetOutputPort("actuation_with_friction")
    return port


def add_velocity_interface(builder: DiagramBuilder, scenario: Scenario, state: OutputPort,
                           command: OutputPort) -> OutputPort:
    """The robot's joint-velocity interface (q̇ command → τ) on the controller's model of
    the arm (the load configured in the robot): its actuation port."""
    b = scenario.braking
    model = controller_plant_for(scenario)
    interface = builder.AddNamedSystem(names.VELOCITY_INTERFACE, JointVelocityInterface(
        controller_plant=model, bandwidth=b.interface_bandwidth,
        limits=panda_limits(model) if b.interface_torque_limit else None))
    builder.Connect(state, interface.GetInputPort("state"))
    builder.Connect(command, interface.GetInputPort("velocity_command"))
    return interface.GetOutputPort("actuation")


def senses_aged_obstacles(scenario: Scenario) -> bool:
    """The simulated station's `obstacles` come through AgedObstacles (faulty sensing)."""
    return scenario.faults.obstacle_period > 0


def sensed_obstacles(builder: DiagramBuilder, scenario: Scenario, source) -> OutputPort:
    """The obstacles the controllers see: the truth, or a faulty stream made conservative
    (its age exported as `obstacle_age`)."""
    f = scenario.faults
    if not senses_aged_obstacles(scenario):
        return source.GetOutputPort("obstacles")
    sensor = builder.AddNamedSystem("obstacle_sensor", ObstacleSensor(
        period=f.obstacle_period, latency=f.obstacle_latency, noise=f.obstacle_noise,
        drop_rate=f.obstacle_drop_rate, freeze_after=f.obstacle_freeze_after, seed=f.obstacle_seed))
    builder.Connect(source.GetOutputPort("obstacles"), sensor.GetInputPort("obstacles"))
    builder.ExportOutput(sensor.GetOutputPort("obstacle_age"), names.OBSTACLE_AGE_PORT)
    return aged_obstacles(builder, scenario, sensor.GetOutputPort("obstacles"),
                          sensor.GetOutputPort("obstacle_age"))


def aged_obstacles(builder: DiagramBuilder, scenario: Scenario, obstacles: OutputPort,
                   age: OutputPort) -> OutputPort:
    """Sensed obstacles made conservative for their age (AgedObstacles, faults.obstacle_*)."""
    f = scenario.faults
    accuracy = 4.0 * f.obstacle_noise if f.obstacle_accuracy is None else f.obstacle_accuracy
    aged = builder.AddNamedSystem("aged_obstacles", AgedObstacles(
        speed=aging_speed(scenario), max_age=f.obstacle_max_age, accuracy=accuracy,
        hold_beyond_max_age=scenario.controller.type != "braking_qp"))
    builder.Connect(obstacles, aged.GetInputPort("obstacles"))
    builder.Connect(age, aged.GetInputPort("obstacle_age"))
    return aged.GetOutputPort("obstacles")


def add_visualization(builder: DiagramBuilder, scenario: Scenario, scene_graph, meshcat: Meshcat,
                      static: ObstacleSet, state_port: OutputPort, obstacle_source,
                      ghost: bool = False) -> None:
    """Meshcat: the robot (and with `ghost`, q_v from the `ghost_q` input as a translucent
    second Panda), the obstacles and people, the body capsules and clearance lines."""
    period = scenario.visualization.publish_period
    if ghost and scenario.visualization.ghost:
        # A visual-only second Panda posed by q_v: recorded with everything else.
        ghost_plant = MultibodyPlant(time_step=0.0)
        ghost_plant.set_name("ghost")
        ghost_plant.RegisterAsSourceForSceneGraph(scene_graph)
        add_panda(ghost_plant, payload=scenario.robot.payload, model_name_prefix="ghost",
                  alpha=visualization.GHOST_ALPHA)
        ghost_plant.Finalize()
        to_pose = builder.AddNamedSystem("ghost_pose", MultibodyPositionToGeometryPose(ghost_plant))
        finite = builder.AddNamedSystem("ghost_positions", visualization.GhostPositions())
        builder.ExportInput(finite.GetInputPort("q_applied"), names.GHOST_Q_PORT)
        builder.Connect(state_port, finite.GetInputPort("state"))
        builder.Connect(finite.GetOutputPort("q"), to_pose.get_input_port())
        builder.Connect(to_pose.get_output_port(),
                        scene_graph.get_source_pose_port(ghost_plant.get_source_id()))
    params = MeshcatVisualizerParams(publish_period=period, role=Role.kIllustration)
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    visualizer.set_name(names.VISUALIZER)
    visualization.draw_obstacles(meshcat, static)
    people_points = []
    if isinstance(obstacle_source, HumanObstacleSource):  # the people at t = 0 in view too
        for motion, _ in obstacle_source.people:
            people_points += [np.asarray(p, float).reshape(3)
                              for p in motion.sample(0.0).points.values()]
    visualization.set_default_camera(meshcat, people_points)
    if scenario.visualization.body_capsules:
        capsules = builder.AddNamedSystem("body_capsules", visualization.BodyCapsuleVisualizer(
            meshcat=meshcat, body=body_for(scenario), publish_period=period))
        builder.Connect(state_port, capsules.GetInputPort("state"))
    if any(obstacle_source.obstacle_counts):
        lines = builder.AddNamedSystem("clearance_lines", visualization.ClearanceVisualizer(
            meshcat=meshcat, body=body_for(scenario), publish_period=period))
        builder.Connect(state_port, lines.GetInputPort("state"))
        builder.Connect(obstacle_source.GetOutputPort("obstacles"), lines.GetInputPort("obstacles"))
    if isinstance(obstacle_source, HumanObstacleSource):
        HumanVisualizer.AddToBuilder(builder=builder, human_source=obstacle_source,
                                     meshcat=meshcat, publish_period=period)


def obstacle_source_of(station: Diagram):
    """The station's obstacle source (its layout: counts, regions, people)."""
    return station.GetSubsystemByName(names.OBSTACLES)


def visualizer_of(station: Diagram) -> MeshcatVisualizer:
    return station.GetSubsystemByName(names.VISUALIZER)
