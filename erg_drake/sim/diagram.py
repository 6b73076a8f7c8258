"""Builds the Drake diagram of a scenario: Panda plant, controller, references, obstacles.

`build_diagram(scenario, meshcat=None)` reads like manipulation's MakeHardwareStation: a
named diagram from a scenario dataclass, visualization only when a Meshcat is given,
exported ports under their own names (erg_drake.sim.names). The controller is added by
the builder function of its type (CONTROLLER_BUILDERS), which wires it between the
measured state, the reference q_r, the sensed obstacles and the plant's actuation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import DiscreteTimeDelay, LogVectorOutput, TrajectorySource
from pydrake.systems.rendering import MultibodyPositionToGeometryPose
from pydrake.trajectories import PiecewisePolynomial

from erg_drake.braking.controller import BrakingControllerParams
from erg_drake.braking.systems import (
    BrakingVelocityController, DrakeFlangeKinematics, JointVelocityInterface,
    SeparationDistanceSource)
from erg_drake.braking.trajectory import y_out_and_back
from erg_drake.control.pd_gravity import PdGravityController
from erg_drake.erg.core import GovernorCore, governor_params
from erg_drake.erg.systems import ErgGovernor
from erg_drake.humans.config import human_model, make_motion
from erg_drake.humans.systems import HumanObstacleSource, HumanVisualizer
from erg_drake.model.body import Body, robot_body
from erg_drake.model.robot import add_panda, make_panda_plant, panda_limits
from erg_drake.obstacles.geometry import ObstacleSet
from erg_drake.obstacles.sensing import AgedObstacles, ObstacleSensor
from erg_drake.obstacles.sources import StaticObstacleSource
from erg_drake.references.ik import InverseKinematicsSystem
from erg_drake.references.pose import (
    PoseReferenceSource, PoseVisualizer, pose_from_vector, pose_vector)
from erg_drake.scenario.schema import Scenario
from erg_drake.sim import live as live_controls
from erg_drake.sim import names, visualization
from erg_drake.sim.faults import JointFriction, MeasurementNoise

# Moving obstacles (and their data age) are logged every 10 ms: evaluating a human at the
# plant rate costs ~0.26 s per simulated second. Static ones once per recorded frame.
MOVING_OBSTACLE_LOG_PERIOD = 0.01  # [s]


def _log(builder: DiagramBuilder, port: OutputPort, name: str, period: float):
    """Adds a logger of `port`; its name must be one of names.LOGGERS (the run log's)."""
    if name not in names.LOGGERS:
        raise ValueError(f"logger {name!r} is not in erg_drake.sim.names.LOGGERS")
    LogVectorOutput(port, builder, publish_period=period).set_name(name)


@dataclass
class _References:
    """The q_r port of a scenario (joint steps, or a pose reference through IK)."""

    q_reference: OutputPort
    pose: OutputPort | None = None
    plate_pose: OutputPort | None = None


def _pose_steps(scenario: Scenario) -> PiecewisePolynomial:
    """EE pose steps as a zero-order hold of 7-vectors [xyz, quaternion wxyz]."""

    def vector(pose):
        return pose_vector(RigidTransform(RollPitchYaw(np.radians(pose.rpy_deg)), pose.xyz))

    times, values = [], []
    for ref in scenario.references:
        if times and ref.t <= times[-1] + 1e-12:
            values[-1] = vector(ref.pose)
        else:
            times.append(float(ref.t))
            values.append(vector(ref.pose))
    times.append(max(times[-1], scenario.duration) + 1.0)
    values.append(values[-1])
    return PiecewisePolynomial.ZeroOrderHold(times, np.column_stack(values))


def uses_pose_reference(scenario: Scenario) -> bool:
    return scenario.plate is not None or bool(
        scenario.references and scenario.references[0].pose is not None)


def _add_references(builder, scenario: Scenario) -> _References:
    if not uses_pose_reference(scenario):
        source = builder.AddNamedSystem(names.REFERENCES,
                                        TrajectorySource(reference_trajectory(scenario)))
        return _References(source.get_output_port())
    plate_pose = None
    if scenario.plate is not None:
        plate = builder.AddNamedSystem("plate", PoseReferenceSource(
            waypoints=[(w.t, w.xyz, w.rpy_deg) for w in scenario.plate.waypoints],
            offset=scenario.plate.offset))
        pose, plate_pose = plate.GetOutputPort("pose"), plate.GetOutputPort("plate_pose")
    else:
        pose = builder.AddNamedSystem(
            "pose_references", TrajectorySource(_pose_steps(scenario))).get_output_port()
    return _References(_add_ik(builder, scenario, pose), pose, plate_pose)


def _add_ik(builder, scenario: Scenario, pose: OutputPort) -> OutputPort:
    """The IK from an EE pose reference to q_r, with its loggers: its q_reference port."""
    ik = builder.AddNamedSystem(names.REFERENCES, InverseKinematicsSystem(
        plant=make_panda_plant(), q_initial=scenario.robot.initial_q, period=scenario.ik_period))
    builder.Connect(pose, ik.get_pose_input_port())
    _log(builder, pose, names.LOG_EE_TARGET, scenario.ik_period)
    _log(builder, ik.GetOutputPort("diagnostics"), names.LOG_IK_DIAGNOSTICS, scenario.ik_period)
    return ik.GetOutputPort("q_reference")


def reference_trajectory(scenario: Scenario) -> PiecewisePolynomial:
    """The joint references as a zero-order hold: robot.initial_q until the first step."""
    times = [0.0]
    values = [np.asarray(scenario.robot.initial_q, float)]
    for ref in scenario.references:
        q = np.asarray(ref.q, float)
        if ref.t <= times[-1] + 1e-12:
            values[-1] = q
        else:
            times.append(float(ref.t))
            values.append(q)
    # The last value holds to the end (and beyond).
    times.append(max(times[-1], scenario.duration) + 1.0)
    values.append(values[-1])
    return PiecewisePolynomial.ZeroOrderHold(times, np.column_stack(values))


def controller_payload_for(scenario: Scenario) -> str:
    """The payload of the controller's model: the simulated one unless the scenario says otherwise."""
    r = scenario.robot
    return r.payload if r.controller_payload is None else r.controller_payload


def controller_plant_for(scenario: Scenario) -> MultibodyPlant:
    """The controller's own model: the simulated payload unless the scenario says otherwise."""
    r = scenario.robot
    payload_kg = r.controller_payload_kg
    if payload_kg is None and r.controller_payload is None:  # the simulated payload's mass
        payload_kg = r.payload_kg
    return make_panda_plant(payload=controller_payload_for(scenario), payload_kg=payload_kg)


def body_for(scenario: Scenario) -> Body:
    """The body the scenario's controller keeps off obstacles (robot.body)."""
    return robot_body(scenario.robot)


def make_governor(scenario: Scenario, controller_plant: MultibodyPlant) -> ErgGovernor:
    """The ERG of the scenario's `erg:` block on the controller's model."""
    body = body_for(scenario)
    params = governor_params(scenario.erg, panda_limits(controller_plant), body,
                             people=bool(scenario.humans))
    hypotheses = [make_panda_plant(payload=name)
                  for name in dict.fromkeys(scenario.erg.payload_hypotheses)
                  if name != controller_payload_for(scenario)]  # the model is always rolled out
    core = GovernorCore(plant=controller_plant, body=body,
                        kp=scenario.controller.kp, kd=scenario.controller.kd, params=params,
                        predictor=scenario.erg.predictor, hypothesis_plants=hypotheses)
    return ErgGovernor(core=core)


def braking_trajectory(scenario: Scenario, controller_plant: MultibodyPlant):
    """Seed 001's out-and-back task, starting at the flange pose of robot.initial_q."""
    t = scenario.braking.trajectory
    p0, R0, _ = DrakeFlangeKinematics(controller_plant).pose_and_jacobian(
        np.asarray(scenario.robot.initial_q, float))
    start = p0 if t.start is None else np.asarray(t.start, float)
    return y_out_and_back(start=start, length=t.length, rotation=R0, acceleration=t.acceleration,
                          speed=t.speed, dwell=t.dwell, cyclic=t.cyclic)


# ---------------------------------------------------------------------------------------
# Controllers: one builder per controller type.


@dataclass
class _Wiring:
    """What a controller builder connects to."""

    builder: DiagramBuilder
    scenario: Scenario
    controller_plant: MultibodyPlant
    state: OutputPort            # the measured [q; q̇]
    references: _References
    obstacles: OutputPort        # what the controller senses
    true_obstacles: OutputPort   # the truth (for logging beside a faulty sensor)
    velocity_interface: bool = True  # braking_qp: False when the robot runs it (LCM velocity mode)
    sensed_differs: bool = False     # obstacles are not the truth: log the truth beside
    aged: bool = False               # obstacles come through aged_obstacles


@dataclass
class ControllerPorts:
    actuation: OutputPort | None  # None: the controller commands q̇ (velocity_command)
    q_applied: OutputPort | None = None
    velocity_command: OutputPort | None = None


def _add_pd_gravity(w: _Wiring, q_applied: OutputPort) -> OutputPort:
    pd = w.builder.AddNamedSystem(names.CONTROLLER, PdGravityController(
        controller_plant=w.controller_plant, kp=w.scenario.controller.kp,
        kd=w.scenario.controller.kd))
    w.builder.Connect(w.state, pd.get_state_input_port())
    w.builder.Connect(q_applied, pd.get_q_applied_input_port())
    return pd.GetOutputPort("actuation")


def _add_pd(w: _Wiring) -> ControllerPorts:
    """PD+g alone: the reference goes straight to q_applied."""
    q_applied = w.references.q_reference
    return ControllerPorts(_add_pd_gravity(w, q_applied), q_applied)


def _add_erg(w: _Wiring) -> ControllerPorts:
    """ERG (100 Hz) → q_v → PD+g (at the plant rate)."""
    builder, period = w.builder, w.scenario.erg.period
    governor = builder.AddNamedSystem(names.GOVERNOR, make_governor(w.scenario, w.controller_plant))
    builder.Connect(w.state, governor.get_state_input_port())
    builder.Connect(w.references.q_reference, governor.get_q_target_input_port())
    builder.Connect(w.obstacles, governor.get_obstacles_input_port())
    q_applied = governor.GetOutputPort("q_applied")
    actuation = _add_pd_gravity(w, q_applied)
    _log(builder, q_applied, names.LOG_ERG_Q_APPLIED, period)
    _log(builder, w.references.q_reference, names.LOG_ERG_Q_TARGET, period)
    _log(builder, governor.GetOutputPort("diagnostics"), names.LOG_ERG_DIAGNOSTICS, period)
    _log(builder, governor.GetOutputPort("compute_time"), names.LOG_ERG_COMPUTE_TIME, period)
    builder.ExportOutput(governor.GetOutputPort("diagnostics"), names.ERG_DIAGNOSTICS_PORT)
    return ControllerPorts(actuation, q_applied)


def _add_braking(w: _Wiring) -> ControllerPorts:
    """Separation sensor → braking QP (1 kHz) → joint-velocity interface.

    With obstacle-sensing faults the sensor sees the faulty stream; a second, logging-only
    sensor on the true obstacles then records the true separation (LOG_TRUE_SEPARATION).
    """
    builder, scenario, b = w.builder, w.scenario, w.scenario.braking
    human_speed = b.human_speed
    if w.aged:
        # Aged obstacles close in at the aging speed: eq. (4)'s t_col must assume it too.
        human_speed = max(human_speed, aging_speed(scenario))
    params = BrakingControllerParams(
        period=b.period, human_speed=human_speed, acquisition_time=b.acquisition_time,
        response_time=b.response_time, kp=tuple(b.kp), k_reg=b.k_reg, omega_reg=b.omega_reg,
        time_scaling=b.time_scaling, headroom=b.headroom, range_horizon=b.range_horizon,
        capability=b.capability, robot_travel=b.robot_travel and b.separation == "capsules")

    def add_sensor(name, port):
        sensor = builder.AddNamedSystem(name, SeparationDistanceSource(
            plant=w.controller_plant, mode=b.separation, period=b.sensor_period,
            delay=b.acquisition_time if b.acquisition_time > 0 else b.sensor_period,
            body=body_for(scenario), cloud_points=200))
        builder.Connect(port, sensor.GetInputPort("obstacles"))
        if sensor.HasInputPort("state"):
            builder.Connect(w.state, sensor.GetInputPort("state"))
        return sensor

    sensor = add_sensor(names.SEPARATION, w.obstacles)
    if w.sensed_differs:
        truth = add_sensor(names.TRUE_SEPARATION, w.true_obstacles)
        _log(builder, truth.GetOutputPort("measured_distance"), names.LOG_TRUE_SEPARATION,
             b.period)
    controller = builder.AddNamedSystem(names.BRAKING, BrakingVelocityController(
        controller_plant=w.controller_plant,
        trajectory=braking_trajectory(scenario, w.controller_plant), params=params,
        body=body_for(scenario)))
    builder.Connect(w.state, controller.get_state_input_port())
    builder.Connect(sensor.GetOutputPort("separation_distance"),
                    controller.get_separation_distance_input_port())
    _log(builder, controller.get_velocity_command_output_port(), names.LOG_BRAKING_COMMAND,
         b.period)
    _log(builder, controller.get_diagnostics_output_port(), names.LOG_BRAKING_DIAGNOSTICS,
         b.period)
    _log(builder, controller.get_compute_time_output_port(), names.LOG_BRAKING_COMPUTE_TIME,
         b.period)
    _log(builder, sensor.GetOutputPort("measured_distance"), names.LOG_SEPARATION, b.period)
    builder.ExportOutput(controller.get_diagnostics_output_port(), names.BRAKING_DIAGNOSTICS_PORT)
    builder.ExportOutput(controller.get_velocity_command_output_port(),
                         names.VELOCITY_COMMAND_PORT)
    command = controller.get_velocity_command_output_port()
    if not w.velocity_interface:
        return ControllerPorts(None, velocity_command=command)
    return ControllerPorts(add_velocity_interface(builder, scenario, w.controller_plant,
                                                  w.state, command), velocity_command=command)


def add_velocity_interface(builder: DiagramBuilder, scenario: Scenario,
                           controller_plant: MultibodyPlant, state: OutputPort,
                           command: OutputPort) -> OutputPort:
    """The braking QP's joint-velocity interface (q̇ command → τ): its actuation port."""
    b = scenario.braking
    interface = builder.AddNamedSystem(names.VELOCITY_INTERFACE, JointVelocityInterface(
        controller_plant=controller_plant, bandwidth=b.interface_bandwidth,
        limits=panda_limits(controller_plant) if b.interface_torque_limit else None))
    builder.Connect(state, interface.GetInputPort("state"))
    builder.Connect(command, interface.GetInputPort("velocity_command"))
    return interface.GetOutputPort("actuation")


CONTROLLER_BUILDERS = {"pd": _add_pd, "erg": _add_erg, "braking_qp": _add_braking}
"""controller.type → the function that adds that controller (its keys are CONTROLLER_TYPES)."""


# ---------------------------------------------------------------------------------------
# The diagram.


def _add_obstacle_source(builder, scenario: Scenario, static: ObstacleSet,
                         live_meshcat: Meshcat | None = None):
    if scenario.humans:
        people = [(make_motion(h), human_model(h)) for h in scenario.humans]
        source = builder.AddNamedSystem(names.OBSTACLES, HumanObstacleSource(
            people=people, static_obstacles=static, controllable=live_meshcat is not None))
        if live_meshcat is not None:  # the people under the user's hand
            control = builder.AddNamedSystem("person_control", live_controls.LivePersonControl(
                meshcat=live_meshcat,
                approach_starts=[a.t_start for a in scenario.humans[0].approaches]))
            builder.Connect(control.GetOutputPort("motion_time"),
                            source.GetInputPort("motion_time"))
            builder.Connect(control.GetOutputPort("offset"), source.GetInputPort("offset"))
        return source
    return builder.AddNamedSystem(names.OBSTACLES, StaticObstacleSource(obstacles=static))


def _add_live_references(builder, scenario: Scenario, meshcat: Meshcat) -> _References:
    """Joint sliders for a joint-reference scenario; pose sliders through the IK for an
    end-effector one (its first pose, or the plate's, to start from)."""
    if not uses_pose_reference(scenario):
        limits = panda_limits(make_panda_plant())
        sliders = builder.AddNamedSystem(names.REFERENCES, live_controls.SliderJointReference(
            meshcat=meshcat, q_initial=scenario.robot.initial_q, lower=limits.q_min,
            upper=limits.q_max))
        return _References(sliders.GetOutputPort("q_reference"))
    if scenario.plate is not None:
        w = scenario.plate.waypoints[0]
        start = RigidTransform(RollPitchYaw(np.radians(w.rpy_deg)), w.xyz)
    else:
        start = pose_from_vector(_pose_steps(scenario).value(0.0).ravel())
    pose = builder.AddNamedSystem("pose_sliders", live_controls.SliderPoseReference(
        meshcat=meshcat, initial=start)).GetOutputPort("pose")
    return _References(_add_ik(builder, scenario, pose), pose)


def build_diagram(scenario: Scenario, meshcat: Meshcat | None = None,
                  live: bool = False) -> Diagram:
    """The scenario's diagram; Meshcat visualization (robot, ghost, obstacles) if given.

    With `live` (erg-drake live, needs `meshcat`), the references and the people come from
    Meshcat's controls and the ERG's Δ is shown there (erg_drake.sim.live).
    """
    if live and meshcat is None:
        raise ValueError("a live diagram needs a Meshcat")
    builder = DiagramBuilder()
    plant, scene_graph, arm = add_plant(builder, scenario)
    true_state = plant.get_state_output_port(arm)

    references = (_add_live_references(builder, scenario, meshcat) if live
                  else _add_references(builder, scenario))
    static = ObstacleSet.from_config(scenario.obstacles)
    obstacles = _add_obstacle_source(builder, scenario, static, meshcat if live else None)
    faulty_sensing = scenario.faults.obstacle_period > 0  # _sensed_obstacles ages them
    wiring = _Wiring(builder=builder, scenario=scenario, controller_plant=controller_plant_for(scenario),
                     state=_measured_state(builder, scenario, true_state),
                     references=references,
                     obstacles=_sensed_obstacles(builder, scenario, obstacles),
                     true_obstacles=obstacles.GetOutputPort("obstacles"),
                     sensed_differs=faulty_sensing, aged=faulty_sensing)
    controller = CONTROLLER_BUILDERS[scenario.controller.type](wiring)
    if live and scenario.controller.type == "erg":
        panel = builder.AddNamedSystem("governor_panel", live_controls.GovernorPanel(meshcat=meshcat))
        builder.Connect(builder.GetSubsystemByName(names.GOVERNOR).GetOutputPort("diagnostics"),
                        panel.GetInputPort("diagnostics"))
    builder.Connect(_plant_actuation(builder, scenario, controller.actuation, true_state),
                    plant.get_actuation_input_port(arm))

    step = scenario.plant.time_step
    _log(builder, true_state, names.LOG_STATE, step)
    _log(builder, controller.actuation, names.LOG_ACTUATION, step)
    if controller.q_applied is not None:
        _log(builder, controller.q_applied, names.LOG_Q_APPLIED, step)
    log_obstacles(builder, scenario, obstacles)

    builder.ExportOutput(true_state, names.STATE_PORT)
    builder.ExportOutput(controller.actuation, names.ACTUATION_PORT)
    if controller.q_applied is not None:
        builder.ExportOutput(controller.q_applied, names.Q_APPLIED_PORT)
    builder.ExportOutput(references.q_reference, names.Q_REFERENCE_PORT)
    builder.ExportOutput(obstacles.GetOutputPort("obstacles"), names.OBSTACLES_PORT)

    if meshcat is not None:
        _add_visualization(builder, scenario, scene_graph, meshcat, controller.q_applied, static,
                           true_state, obstacles, references)

    diagram = builder.Build()
    diagram.set_name(scenario.name or "erg_drake")
    return diagram


def log_obstacles(builder: DiagramBuilder, scenario: Scenario, source) -> None:
    """Logs the obstacle source's rows (LOG_OBSTACLES), if it has any: the truth the checks
    judge by."""
    if any(source.obstacle_counts):
        period = (MOVING_OBSTACLE_LOG_PERIOD if scenario.humans
                  else scenario.visualization.publish_period)
        _log(builder, source.GetOutputPort("obstacles_vector"), names.LOG_OBSTACLES, period)


def add_plant(builder: DiagramBuilder, scenario: Scenario):
    """The simulated Panda (with the scenario's payload) and its SceneGraph, at
    robot.initial_q: (plant, scene_graph, arm model instance)."""
    plant, scene_graph = AddMultibodyPlant(scenario.plant, builder)
    plant.set_name(names.PLANT)
    arm = add_panda(plant, payload=scenario.robot.payload, payload_kg=scenario.robot.payload_kg,
                    position_limits=scenario.robot.position_limits)
    plant.Finalize()
    plant.SetDefaultPositions(arm, np.asarray(scenario.robot.initial_q, float))
    return plant, scene_graph, arm


def _measured_state(builder, scenario, true_state):
    """The state the controllers see: the plant's, or with measurement noise."""
    f = scenario.faults
    if f.noise_q == 0 and f.noise_v == 0:
        return true_state
    noise = builder.AddNamedSystem("measurement_noise", MeasurementNoise(
        sigma_q=f.noise_q, sigma_v=f.noise_v, period=scenario.plant.time_step, seed=f.noise_seed))
    builder.Connect(true_state, noise.GetInputPort("state"))
    return noise.GetOutputPort("measured_state")


def _plant_actuation(builder, scenario, commanded, true_state):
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


def _sensed_obstacles(builder, scenario, source):
    """The obstacles the controllers see: the truth, or a faulty stream made conservative."""
    f = scenario.faults
    if f.obstacle_period <= 0:
        return source.GetOutputPort("obstacles")
    sensor = builder.AddNamedSystem("obstacle_sensor", ObstacleSensor(
        period=f.obstacle_period, latency=f.obstacle_latency, noise=f.obstacle_noise,
        drop_rate=f.obstacle_drop_rate, freeze_after=f.obstacle_freeze_after, seed=f.obstacle_seed))
    builder.Connect(source.GetOutputPort("obstacles"), sensor.GetInputPort("obstacles"))
    return aged_obstacles(builder, scenario, sensor.GetOutputPort("obstacles"),
                          sensor.GetOutputPort("obstacle_age"))


def aging_speed(scenario: Scenario) -> float:
    """[m/s] how fast old obstacle data grow: faults.obstacle_speed_bound, for the ERG in
    modes ssm and pfl at least erg.human_safety.speed (the sets must contain the person)."""
    speed = scenario.faults.obstacle_speed_bound
    if scenario.controller.type == "erg" and scenario.erg.human_safety.mode != "paper":
        speed = max(speed, scenario.erg.human_safety.speed)
    return speed


def aged_obstacles(builder: DiagramBuilder, scenario: Scenario, obstacles: OutputPort,
                   age: OutputPort) -> OutputPort:
    """Sensed obstacles made conservative for their age (AgedObstacles, faults.obstacle_*)."""
    f = scenario.faults
    speed = aging_speed(scenario)
    accuracy = 4.0 * f.obstacle_noise if f.obstacle_accuracy is None else f.obstacle_accuracy
    aged = builder.AddNamedSystem("aged_obstacles", AgedObstacles(
        speed=speed, max_age=f.obstacle_max_age, accuracy=accuracy,
        hold_beyond_max_age=scenario.controller.type != "braking_qp"))
    builder.Connect(obstacles, aged.GetInputPort("obstacles"))
    builder.Connect(age, aged.GetInputPort("obstacle_age"))
    _log(builder, age, names.LOG_OBSTACLE_AGE, MOVING_OBSTACLE_LOG_PERIOD)
    return aged.GetOutputPort("obstacles")


def _add_visualization(builder, scenario, scene_graph, meshcat, q_applied, static, state_port,
                       obstacle_source, references: _References):
    period = scenario.visualization.publish_period
    if scenario.visualization.ghost and q_applied is not None:
        # A visual-only second Panda posed by q_v: recorded with everything else.
        ghost = MultibodyPlant(time_step=0.0)
        ghost.set_name("ghost")
        ghost.RegisterAsSourceForSceneGraph(scene_graph)
        add_panda(ghost, payload=scenario.robot.payload, model_name_prefix="ghost",
                  alpha=visualization.GHOST_ALPHA)
        ghost.Finalize()
        to_pose = builder.AddNamedSystem("ghost_pose", MultibodyPositionToGeometryPose(ghost))
        finite = builder.AddNamedSystem("ghost_positions", visualization.GhostPositions())
        builder.Connect(q_applied, finite.GetInputPort("q_applied"))
        builder.Connect(state_port, finite.GetInputPort("state"))
        builder.Connect(finite.GetOutputPort("q"), to_pose.get_input_port())
        builder.Connect(to_pose.get_output_port(), scene_graph.get_source_pose_port(ghost.get_source_id()))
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
    counts = obstacle_source.obstacle_counts
    if any(counts):
        lines = builder.AddNamedSystem("clearance_lines", visualization.ClearanceVisualizer(
            meshcat=meshcat, body=body_for(scenario), publish_period=period))
        builder.Connect(state_port, lines.GetInputPort("state"))
        builder.Connect(obstacle_source.GetOutputPort("obstacles"), lines.GetInputPort("obstacles"))
    if isinstance(obstacle_source, HumanObstacleSource):
        HumanVisualizer.AddToBuilder(builder=builder, human_source=obstacle_source,
                                     meshcat=meshcat, publish_period=period)
    if references.pose is not None:
        PoseVisualizer.AddToBuilder(builder=builder, pose_port=references.pose, meshcat=meshcat,
                                    path="ee_target", publish_period=period)
    if references.plate_pose is not None:
        PoseVisualizer.AddToBuilder(builder=builder, pose_port=references.plate_pose,
                                    meshcat=meshcat, path="plate", publish_period=period,
                                    plate_size=(0.25, 0.2, 0.01), triad_length=0.0)
