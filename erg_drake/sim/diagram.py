"""Builds the Drake diagram of a scenario: Panda plant, controller, references, obstacles."""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.systems.rendering import MultibodyPositionToGeometryPose
from pydrake.trajectories import PiecewisePolynomial

from erg_drake.obstacles.geometry import ObstacleSet
from erg_drake.obstacles.sources import StaticObstacleSource
from erg_drake.control.pd_gravity import PdGravityController
from erg_drake.erg.systems import ErgGovernor
from erg_drake.erg.core import GovernorCore, governor_params
from erg_drake.model.robot import add_panda, default_segments, make_panda_plant, panda_limits
from erg_drake.scenario.schema import Scenario
from erg_drake.sim import visualization

# Names of the subsystems that tools look up (run log, tests).
PLANT = "plant"
CONTROLLER = "pd_gravity"
REFERENCES = "references"
OBSTACLES = "obstacles"
VISUALIZER = "meshcat_visualizer"
LOG_STATE = "log_state"
LOG_ACTUATION = "log_actuation"
LOG_Q_APPLIED = "log_q_applied"
LOG_OBSTACLES = "log_obstacles"
GOVERNOR = "erg"
LOG_ERG_Q_APPLIED = "log_erg_q_applied"
LOG_ERG_Q_TARGET = "log_erg_q_target"
LOG_ERG_DIAGNOSTICS = "log_erg_diagnostics"
SEPARATION = "separation_sensor"
BRAKING = "braking_qp"
LOG_BRAKING_COMMAND = "log_braking_command"
LOG_BRAKING_DIAGNOSTICS = "log_braking_diagnostics"
LOG_SEPARATION = "log_separation"
TRUE_SEPARATION = "true_separation_sensor"
LOG_TRUE_SEPARATION = "log_true_separation"
LOG_EE_TARGET = "log_ee_target"
LOG_IK_DIAGNOSTICS = "log_ik_diagnostics"
LOG_OBSTACLE_AGE = "log_obstacle_age"


class _References:
    """The q_r port of a scenario (joint steps, or a pose reference through IK)."""

    def __init__(self, port, pose_port=None, plate_port=None, ik=None):
        self._port, self.pose_port, self.plate_port, self.ik = port, pose_port, plate_port, ik

    def get_output_port(self):
        return self._port


def _pose_steps(scenario: Scenario) -> PiecewisePolynomial:
    """EE pose steps as a zero-order hold of 7-vectors [xyz, quaternion wxyz]."""
    from pydrake.math import RigidTransform, RollPitchYaw

    from erg_drake.references.pose import pose_vector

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


def _add_references(builder, scenario: Scenario, controller_plant):
    uses_pose = scenario.plate is not None or (
        scenario.references and scenario.references[0].pose is not None)
    if not uses_pose:
        source = builder.AddNamedSystem(REFERENCES, TrajectorySource(reference_trajectory(scenario)))
        return _References(source.get_output_port())
    from erg_drake.references.ik import InverseKinematicsSystem
    from erg_drake.references.pose import PoseReferenceSource

    plate_port = None
    if scenario.plate is not None:
        plate = builder.AddNamedSystem("plate", PoseReferenceSource(
            waypoints=[(w.t, w.xyz, w.rpy_deg) for w in scenario.plate.waypoints],
            offset=scenario.plate.offset))
        pose_port, plate_port = plate.GetOutputPort("pose"), plate.GetOutputPort("plate_pose")
    else:
        pose_port = builder.AddNamedSystem(
            "pose_references", TrajectorySource(_pose_steps(scenario))).get_output_port()
    ik = builder.AddNamedSystem(REFERENCES, InverseKinematicsSystem(
        plant=make_panda_plant(), q_initial=scenario.robot.initial_q,
        period=scenario.erg.period))
    builder.Connect(pose_port, ik.get_pose_input_port())
    LogVectorOutput(pose_port, builder, publish_period=scenario.erg.period).set_name(LOG_EE_TARGET)
    LogVectorOutput(ik.GetOutputPort("diagnostics"), builder,
                    publish_period=scenario.erg.period).set_name(LOG_IK_DIAGNOSTICS)
    return _References(ik.GetOutputPort("q_reference"), pose_port, plate_port, ik)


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


def segments_for(scenario: Scenario):
    return default_segments(scenario.robot.segment_radii)


def make_governor(scenario: Scenario, controller_plant: MultibodyPlant) -> ErgGovernor:
    """The ERG of the scenario's `erg:` block on the controller's model."""
    segments = segments_for(scenario)
    params = governor_params(scenario.erg, panda_limits(controller_plant), segments.radii)
    hypotheses = [make_panda_plant(payload=name)
                  for name in dict.fromkeys(scenario.erg.payload_hypotheses)
                  if name != controller_payload_for(scenario)]  # the model is always rolled out
    core = GovernorCore(plant=controller_plant, point_frames=segments.frames,
                        kp=scenario.controller.kp, kd=scenario.controller.kd, params=params,
                        predictor=scenario.erg.predictor, hypothesis_plants=hypotheses)
    return ErgGovernor(core=core)


def build_diagram(scenario: Scenario, meshcat: Meshcat | None = None) -> Diagram:
    """The scenario's diagram; Meshcat visualization (robot, ghost, obstacles) if given."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=scenario.plant.time_step), builder)
    plant.set_name(PLANT)
    arm = add_panda(plant, payload=scenario.robot.payload, payload_kg=scenario.robot.payload_kg,
                    position_limits=scenario.plant.position_limits)
    plant.Finalize()
    plant.SetDefaultPositions(arm, np.asarray(scenario.robot.initial_q, float))

    controller_plant = controller_plant_for(scenario)
    references = _add_references(builder, scenario, controller_plant)
    obstacle_set = ObstacleSet.from_config(scenario.obstacles)
    if scenario.humans:
        from erg_drake.humans import HumanObstacleSource
        from erg_drake.humans.config import human_model, make_motion

        human = scenario.humans[0]
        obstacles = builder.AddNamedSystem(OBSTACLES, HumanObstacleSource(
            motion=make_motion(human), model=human_model(human), static_obstacles=obstacle_set))
    else:
        obstacles = builder.AddNamedSystem(OBSTACLES, StaticObstacleSource(obstacles=obstacle_set))
    sensed = _sensed_obstacles(builder, scenario, obstacles)

    state = _measured_state(builder, scenario, plant.get_state_output_port(arm))
    q_applied = None
    if scenario.controller.type in ("pd", "erg"):
        pd = builder.AddNamedSystem(CONTROLLER, PdGravityController(
            controller_plant=controller_plant, kp=scenario.controller.kp, kd=scenario.controller.kd))
        builder.Connect(state, pd.get_state_input_port())
        actuation = pd.GetOutputPort("actuation")
        if scenario.controller.type == "pd":
            q_applied = references.get_output_port()
        else:
            governor = builder.AddNamedSystem(GOVERNOR, make_governor(scenario, controller_plant))
            builder.Connect(state, governor.get_state_input_port())
            builder.Connect(references.get_output_port(), governor.get_q_target_input_port())
            builder.Connect(sensed, governor.get_obstacles_input_port())
            q_applied = governor.GetOutputPort("q_applied")
            period = scenario.erg.period
            LogVectorOutput(q_applied, builder, publish_period=period).set_name(LOG_ERG_Q_APPLIED)
            LogVectorOutput(references.get_output_port(), builder,
                            publish_period=period).set_name(LOG_ERG_Q_TARGET)
            LogVectorOutput(governor.GetOutputPort("diagnostics"), builder,
                            publish_period=period).set_name(LOG_ERG_DIAGNOSTICS)
            builder.ExportOutput(governor.GetOutputPort("diagnostics"), "erg_diagnostics")
        builder.Connect(q_applied, pd.get_q_applied_input_port())
    elif scenario.controller.type == "braking_qp":
        actuation = _add_braking(builder, scenario, controller_plant, state, sensed,
                                 obstacles.GetOutputPort("obstacles"))
    else:  # validated in scenario.validate
        raise NotImplementedError(scenario.controller.type)
    builder.Connect(_plant_actuation(builder, scenario, actuation, plant.get_state_output_port(arm)),
                    plant.get_actuation_input_port(arm))

    step = scenario.plant.time_step
    LogVectorOutput(plant.get_state_output_port(arm), builder, publish_period=step).set_name(LOG_STATE)
    LogVectorOutput(actuation, builder, publish_period=step).set_name(LOG_ACTUATION)
    if q_applied is not None:
        LogVectorOutput(q_applied, builder, publish_period=step).set_name(LOG_Q_APPLIED)
    if any(obstacle_counts(obstacles)):
        # Moving obstacles are logged every 10 ms (the ERG's rate; evaluating a human at the
        # plant rate costs ~0.26 s per simulated second), static ones once per frame.
        period = 0.01 if scenario.humans else scenario.visualization.publish_period
        LogVectorOutput(obstacles.GetOutputPort("obstacles_vector"), builder,
                        publish_period=period).set_name(LOG_OBSTACLES)

    builder.ExportOutput(plant.get_state_output_port(arm), "state")
    builder.ExportOutput(actuation, "actuation")
    if q_applied is not None:
        builder.ExportOutput(q_applied, "q_applied")
    builder.ExportOutput(references.get_output_port(), "q_reference")
    builder.ExportOutput(obstacles.GetOutputPort("obstacles"), "obstacles")

    if meshcat is not None:
        _add_visualization(builder, scenario, scene_graph, meshcat, q_applied, obstacle_set,
                           plant.get_state_output_port(arm), obstacles)
        if getattr(references, "pose_port", None) is not None:
            from erg_drake.references.pose import PoseVisualizer

            period = scenario.visualization.publish_period
            PoseVisualizer.AddToBuilder(builder=builder, pose_port=references.pose_port,
                                        meshcat=meshcat, path="ee_target", publish_period=period)
            if references.plate_port is not None:
                PoseVisualizer.AddToBuilder(builder=builder, pose_port=references.plate_port,
                                            meshcat=meshcat, path="plate", publish_period=period,
                                            plate_size=(0.25, 0.2, 0.01), triad_length=0.0)

    diagram = builder.Build()
    diagram.set_name(scenario.name or "erg_drake")
    return diagram


def _measured_state(builder, scenario, true_state):
    """The state the controllers see: the plant's, or with measurement noise."""
    f = scenario.faults
    if f.noise_q == 0 and f.noise_v == 0:
        return true_state
    from erg_drake.sim.faults import MeasurementNoise

    noise = builder.AddNamedSystem("measurement_noise", MeasurementNoise(
        sigma_q=f.noise_q, sigma_v=f.noise_v, period=scenario.plant.time_step, seed=f.noise_seed))
    builder.Connect(true_state, noise.GetInputPort("state"))
    return noise.GetOutputPort("measured_state")


def _plant_actuation(builder, scenario, commanded, true_state):
    """The torque the plant receives: the command, delayed and/or minus joint friction."""
    from pydrake.systems.primitives import DiscreteTimeDelay

    f = scenario.faults
    port = commanded
    if f.actuation_delay_steps > 0:
        delay = builder.AddNamedSystem("actuation_delay", DiscreteTimeDelay(
            update_sec=scenario.plant.time_step, delay_time_steps=f.actuation_delay_steps,
            vector_size=commanded.size()))
        builder.Connect(port, delay.get_input_port())
        port = delay.get_output_port()
    if f.friction:
        from erg_drake.sim.faults import JointFriction

        friction = builder.AddNamedSystem("joint_friction", JointFriction(scale=f.friction_scale))
        builder.Connect(true_state, friction.GetInputPort("state"))
        builder.Connect(port, friction.GetInputPort("actuation"))
        port = friction.GetOutputPort("actuation_with_friction")
    return port


def braking_trajectory(scenario: Scenario, controller_plant: MultibodyPlant):
    """Seed 001's out-and-back task, starting at the flange pose of robot.initial_q."""
    from erg_drake.braking.systems import FlangeKinematics
    from erg_drake.braking.trajectory import y_out_and_back

    t = scenario.braking.trajectory
    p0, R0, _ = FlangeKinematics(controller_plant).pose_and_jacobian(
        np.asarray(scenario.robot.initial_q, float))
    start = p0 if t.start is None else np.asarray(t.start, float)
    return y_out_and_back(start=start, length=t.length, rotation=R0, acceleration=t.acceleration,
                          speed=t.speed, dwell=t.dwell, cyclic=t.cyclic)


def _sensed_obstacles(builder, scenario, source):
    """The obstacles the controllers see: the truth, or a faulty stream made conservative."""
    f = scenario.faults
    if f.obstacle_period <= 0:
        return source.GetOutputPort("obstacles")
    from erg_drake.obstacles.sensing import AgedObstacles, ObstacleSensor

    sensor = builder.AddNamedSystem("obstacle_sensor", ObstacleSensor(
        period=f.obstacle_period, latency=f.obstacle_latency, noise=f.obstacle_noise,
        drop_rate=f.obstacle_drop_rate, freeze_after=f.obstacle_freeze_after, seed=f.obstacle_seed))
    builder.Connect(source.GetOutputPort("obstacles"), sensor.GetInputPort("obstacles"))
    aged = builder.AddNamedSystem("aged_obstacles", AgedObstacles(
        speed=f.obstacle_speed_bound, max_age=f.obstacle_max_age,
        hold_beyond_max_age=scenario.controller.type != "braking_qp"))
    builder.Connect(sensor.GetOutputPort("obstacles"), aged.GetInputPort("obstacles"))
    builder.Connect(sensor.GetOutputPort("obstacle_age"), aged.GetInputPort("obstacle_age"))
    LogVectorOutput(sensor.GetOutputPort("obstacle_age"), builder,
                    publish_period=scenario.erg.period).set_name(LOG_OBSTACLE_AGE)
    return aged.GetOutputPort("obstacles")


def _add_braking(builder, scenario, controller_plant, state, obstacles_port, true_obstacles_port):
    """Separation sensor → braking QP (1 kHz) → joint-velocity interface; returns τ.

    With obstacle-sensing faults the sensor sees the faulty stream; a second, logging-only
    sensor on the true obstacles then records the true separation (LOG_TRUE_SEPARATION).
    """
    from erg_drake.braking.controller import BrakingControllerParams
    from erg_drake.braking.systems import (
        BrakingVelocityController, JointVelocityInterface, SeparationDistanceSource)

    b = scenario.braking
    params = BrakingControllerParams(
        period=b.period, human_speed=b.human_speed, acquisition_time=b.acquisition_time,
        response_time=b.response_time,
        kp=tuple(b.kp), k_reg=b.k_reg, omega_reg=b.omega_reg, time_scaling=b.time_scaling,
        headroom=b.headroom, range_horizon=b.range_horizon)
    def add_sensor(name, port):
        sensor = builder.AddNamedSystem(name, SeparationDistanceSource(
            plant=controller_plant, mode=b.separation, period=b.sensor_period,
            delay=b.acquisition_time if b.acquisition_time > 0 else b.sensor_period,
            segments=segments_for(scenario), cloud_points=200))
        builder.Connect(port, sensor.GetInputPort("obstacles"))
        if sensor.HasInputPort("state"):
            builder.Connect(state, sensor.GetInputPort("state"))
        return sensor

    sensor = add_sensor(SEPARATION, obstacles_port)
    if scenario.faults.obstacle_period > 0:
        truth = add_sensor(TRUE_SEPARATION, true_obstacles_port)
        LogVectorOutput(truth.GetOutputPort("measured_distance"), builder,
                        publish_period=b.period).set_name(LOG_TRUE_SEPARATION)
    controller = builder.AddNamedSystem(BRAKING, BrakingVelocityController(
        controller_plant=controller_plant, trajectory=braking_trajectory(scenario, controller_plant),
        params=params))
    builder.Connect(state, controller.get_state_input_port())
    builder.Connect(sensor.GetOutputPort("separation_distance"),
                    controller.get_separation_distance_input_port())
    interface = builder.AddNamedSystem("joint_velocity_interface", JointVelocityInterface(
        controller_plant=controller_plant, bandwidth=b.interface_bandwidth))
    builder.Connect(state, interface.GetInputPort("state"))
    builder.Connect(controller.get_velocity_command_output_port(),
                    interface.GetInputPort("velocity_command"))
    LogVectorOutput(controller.get_velocity_command_output_port(), builder,
                    publish_period=b.period).set_name(LOG_BRAKING_COMMAND)
    LogVectorOutput(controller.get_diagnostics_output_port(), builder,
                    publish_period=b.period).set_name(LOG_BRAKING_DIAGNOSTICS)
    LogVectorOutput(sensor.GetOutputPort("measured_distance"), builder,
                    publish_period=b.period).set_name(LOG_SEPARATION)
    builder.ExportOutput(controller.get_diagnostics_output_port(), "braking_diagnostics")
    builder.ExportOutput(controller.get_velocity_command_output_port(), "velocity_command")
    return interface.GetOutputPort("actuation")


def obstacle_counts(source) -> tuple[int, int, int]:
    """(walls, spheres, cylinders) that an obstacle source outputs (static + human)."""
    if hasattr(source, "human_counts"):
        nw, ns, nc = source.static_obstacles.counts
        hs, hc = source.human_counts
        return nw, ns + hs, nc + hc
    return source.obstacles.counts


def _add_visualization(builder, scenario, scene_graph, meshcat, q_applied, obstacle_set,
                       state_port, obstacle_source):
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
        builder.Connect(q_applied, to_pose.get_input_port())
        builder.Connect(to_pose.get_output_port(), scene_graph.get_source_pose_port(ghost.get_source_id()))
    params = MeshcatVisualizerParams(publish_period=period, role=Role.kIllustration)
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    visualizer.set_name(VISUALIZER)
    visualization.draw_obstacles(meshcat, obstacle_set)
    visualization.set_default_camera(meshcat)
    counts = obstacle_counts(obstacle_source)
    if any(counts):
        lines = builder.AddNamedSystem("clearance_lines", visualization.ClearanceVisualizer(
            meshcat=meshcat, segments=segments_for(scenario), obstacle_counts=counts,
            publish_period=period))
        builder.Connect(state_port, lines.GetInputPort("state"))
        builder.Connect(obstacle_source.GetOutputPort("obstacles"), lines.GetInputPort("obstacles"))
    if hasattr(obstacle_source, "human_counts"):
        from erg_drake.humans import HumanVisualizer

        HumanVisualizer.AddToBuilder(builder=builder, human_source=obstacle_source,
                                     meshcat=meshcat, publish_period=period)
