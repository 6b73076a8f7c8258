"""The scenario diagram's structure per controller type (as manipulation tests its station)."""

import numpy as np
import pytest
from pydrake.geometry import Meshcat
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from erg_drake.model.robot import add_panda
from erg_drake.resources import diagrams_dir
from erg_drake.scenario.load import load_scenario
from erg_drake.scenario.schema import CONTROLLER_TYPES, Scenario
from erg_drake.sim import names
from erg_drake.sim.diagram import CONTROLLER_BUILDERS, build_diagram

COMMON_SYSTEMS = {names.PLANT, names.REFERENCES, names.OBSTACLES, names.LOG_STATE,
                  names.LOG_ACTUATION}
COMMON_PORTS = {names.STATE_PORT, names.ACTUATION_PORT, names.Q_REFERENCE_PORT,
                names.OBSTACLES_PORT}
CASES = {
    "pd": ("pd_steps", {names.CONTROLLER, names.LOG_Q_APPLIED}, {names.Q_APPLIED_PORT}),
    "erg": ("exp3_wall_with_dsm",
            {names.CONTROLLER, names.GOVERNOR, names.LOG_ERG_Q_APPLIED, names.LOG_ERG_Q_TARGET,
             names.LOG_ERG_DIAGNOSTICS, names.LOG_ERG_COMPUTE_TIME, names.LOG_OBSTACLES},
            {names.Q_APPLIED_PORT, names.ERG_DIAGNOSTICS_PORT}),
    "braking_qp": ("braking_human_walking",
                   {names.BRAKING, names.VELOCITY_INTERFACE, names.SEPARATION,
                    names.LOG_BRAKING_COMMAND, names.LOG_BRAKING_DIAGNOSTICS,
                    names.LOG_BRAKING_COMPUTE_TIME, names.LOG_SEPARATION, names.LOG_OBSTACLES},
                   {names.BRAKING_DIAGNOSTICS_PORT, names.VELOCITY_COMMAND_PORT}),
}
ABSENT = {  # systems another controller type adds, which this one must not have
    "pd": {names.GOVERNOR, names.BRAKING, names.LOG_OBSTACLES},
    "erg": {names.BRAKING, names.VELOCITY_INTERFACE},
    "braking_qp": {names.CONTROLLER, names.GOVERNOR},
}


def subsystem_names(diagram):
    return {s.get_name() for s in diagram.GetSystems()}


def output_port_names(diagram):
    return {diagram.get_output_port(i).get_name() for i in range(diagram.num_output_ports())}


def test_every_controller_type_has_a_builder():
    assert set(CONTROLLER_BUILDERS) == set(CONTROLLER_TYPES)
    assert set(CASES) == set(CONTROLLER_TYPES)


@pytest.mark.parametrize("kind", sorted(CASES))
def test_subsystems_ports_and_a_short_run(kind):
    name, systems, ports = CASES[kind]
    scenario = load_scenario(diagrams_dir() / f"{name}.yaml")
    diagram = build_diagram(scenario)
    assert diagram.get_name() == scenario.name
    present = subsystem_names(diagram)
    assert COMMON_SYSTEMS | systems <= present, (COMMON_SYSTEMS | systems) - present
    assert not ABSENT[kind] & present, ABSENT[kind] & present
    assert output_port_names(diagram) == COMMON_PORTS | ports
    assert names.VISUALIZER not in present  # no visualizer without a Meshcat
    loggers = {s.get_name() for s in diagram.GetSystems() if isinstance(s, VectorLogSink)}
    assert loggers <= set(names.LOGGERS), loggers - set(names.LOGGERS)
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.05)
    x = diagram.GetOutputPort(names.STATE_PORT).Eval(simulator.get_context())
    assert x.shape == (14,)


def test_a_meshcat_adds_the_visualizer_and_the_ghost():
    scenario = load_scenario(diagrams_dir() / "exp1_obstacle_free.yaml")
    present = subsystem_names(build_diagram(scenario, meshcat=Meshcat()))
    assert {names.VISUALIZER, "ghost_pose"} <= present


def test_pose_references_add_the_ik_and_its_loggers():
    diagram = build_diagram(load_scenario(diagrams_dir() / "exp4_plate_virtual_wall.yaml"))
    present = subsystem_names(diagram)
    assert {"plate", names.REFERENCES, names.LOG_EE_TARGET, names.LOG_IK_DIAGNOSTICS} <= present
    ik = diagram.GetSubsystemByName(names.REFERENCES)
    assert [ik.get_output_port(i).get_name() for i in range(ik.num_output_ports())] == [
        "q_reference", "diagnostics"]


def test_faults_splice_their_systems_in():
    scenario = load_scenario(diagrams_dir() / "exp5_human_approach.yaml")
    scenario.faults.noise_q = 1e-3
    scenario.faults.actuation_delay_steps = 1
    scenario.faults.obstacle_period = 0.01
    present = subsystem_names(build_diagram(scenario))
    assert {"measurement_noise", "actuation_delay", "obstacle_sensor", "aged_obstacles",
            names.LOG_OBSTACLE_AGE} <= present


def test_a_logger_outside_the_registry_is_refused():
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from erg_drake.sim.diagram import _log

    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantVectorSource([1.0]))
    with pytest.raises(ValueError, match="not in erg_drake.sim.names.LOGGERS"):
        _log(builder, source.get_output_port(), "log_something_new", 0.01)


def test_body_capsules_are_drawn_on_request():
    scenario = load_scenario(diagrams_dir() / "exp3_wall_with_dsm_capsules.yaml")
    meshcat = Meshcat()
    assert "body_capsules" not in subsystem_names(build_diagram(scenario, meshcat=meshcat))
    scenario.visualization.body_capsules = True
    diagram = build_diagram(scenario, meshcat=meshcat)
    assert "body_capsules" in subsystem_names(diagram)
    diagram.ForcedPublish(diagram.CreateDefaultContext())
    assert all(meshcat.HasPath(f"body_capsules/{name}") for name in ("link0", "link5", "payload"))


class _StateProbe(LeafSystem):
    """Latches its `state` input at every 1 kHz tick."""

    def __init__(self):
        super().__init__()
        self.state = self.DeclareVectorInputPort(name="state", size=14)
        self.seen = self.DeclareDiscreteState(14)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=0.001, offset_sec=0.0,
            update=lambda context, state: state.set_value(self.seen, self.state.Eval(context)))


def test_a_discrete_controller_reads_the_state_at_its_own_tick():
    """With the scenario's plant config, a 1 kHz update at t_k sees x(t_k), not the post-step
    x(t_k+1) that sampled output ports hand to a simultaneous update."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(Scenario().plant, builder)
    arm = add_panda(plant)
    plant.Finalize()
    torque = builder.AddSystem(ConstantVectorSource(np.full(7, 5.0)))
    builder.Connect(torque.get_output_port(), plant.get_actuation_input_port(arm))
    probe = builder.AddSystem(_StateProbe())
    builder.Connect(plant.get_state_output_port(arm), probe.state)
    simulator = Simulator(builder.Build())
    root = simulator.get_mutable_context()
    for k in range(1, 4):
        before = plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(root)).copy()
        simulator.AdvanceTo(k * 0.001)
        seen = probe.GetMyContextFromRoot(root).get_discrete_state(probe.seen).get_value()
        np.testing.assert_array_equal(seen, before)
    assert np.abs(before[7:]).max() > 1e-3  # the arm moves, so a look-ahead would show
