"""The station, the controller subdiagrams and the scenario diagram that joins them: their
systems and ports per controller type (as manipulation tests its station)."""

import numpy as np
import pytest
from pydrake.geometry import Meshcat
from pydrake.lcm import DrakeLcm
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from erg_drake import names
from erg_drake.controllers import COMMAND_PORTS, CONTROLLER_BUILDERS, make_controller
from erg_drake.kernels import ORACLE_KERNELS
from erg_drake.model.robot import add_panda, make_panda_plant
from erg_drake.resources import diagrams_dir
from erg_drake.run.diagram import build_diagram
from erg_drake.runlog import add_logger
from erg_drake.scenario.load import load_scenario
from erg_drake.schema import CONTROLLER_TYPES, Scenario
from erg_drake.station.lcm import make_lcm_station
from erg_drake.station.station import make_station

SCENARIOS = {"pd": "pd_steps", "erg": "exp3_wall_with_dsm", "braking_qp": "braking_human_walking"}
CONTROLLER_PORTS = {  # (inputs, outputs) of each controller subdiagram
    "pd": ({"state", "q_reference"}, {"actuation", "q_applied"}),
    "erg": ({"state", "q_reference", "obstacles"},
            {"actuation", "q_applied", "diagnostics", "compute_time"}),
    "braking_qp": ({"state", "obstacles"},
                   {"velocity_command", "diagnostics", "compute_time", "separation"}),
}
STATION_OUTPUTS = {"state", "true_state", "actuation", "obstacles", "true_obstacles",
                   "obstacles_vector"}
COMMON_SYSTEMS = {names.STATION, names.CONTROLLER, names.REFERENCES, names.LOG_STATE,
                  names.LOG_ACTUATION}
COMMON_PORTS = {names.STATE_PORT, names.ACTUATION_PORT, names.Q_REFERENCE_PORT,
                names.OBSTACLES_PORT}
CASES = {  # systems anywhere in the diagram, its exported outputs
    "pd": ({names.PD_GRAVITY, names.LOG_Q_APPLIED}, {names.Q_APPLIED_PORT}),
    "erg": ({names.PD_GRAVITY, names.GOVERNOR, names.LOG_ERG_Q_APPLIED, names.LOG_ERG_Q_TARGET,
             names.LOG_ERG_DIAGNOSTICS, names.LOG_ERG_COMPUTE_TIME, names.LOG_OBSTACLES},
            {names.Q_APPLIED_PORT, names.ERG_DIAGNOSTICS_PORT}),
    "braking_qp": ({names.BRAKING, names.VELOCITY_INTERFACE, names.SEPARATION,
                    names.LOG_BRAKING_COMMAND, names.LOG_BRAKING_DIAGNOSTICS,
                    names.LOG_BRAKING_COMPUTE_TIME, names.LOG_SEPARATION, names.LOG_OBSTACLES},
                   {names.BRAKING_DIAGNOSTICS_PORT, names.VELOCITY_COMMAND_PORT}),
}
ABSENT = {  # systems another controller type adds, which this one must not have
    "pd": {names.GOVERNOR, names.BRAKING, names.LOG_OBSTACLES, names.VELOCITY_INTERFACE},
    "erg": {names.BRAKING, names.VELOCITY_INTERFACE},
    "braking_qp": {names.PD_GRAVITY, names.GOVERNOR},
}


def subsystem_names(diagram, nested=True):
    """Names of the systems of `diagram` (and of its subdiagrams)."""
    out = set()
    for s in diagram.GetSystems():
        out.add(s.get_name())
        if nested and hasattr(s, "GetSystems"):
            out |= subsystem_names(s)
    return out


def input_port_names(system):
    return {system.get_input_port(i).get_name() for i in range(system.num_input_ports())}


def output_port_names(system):
    return {system.get_output_port(i).get_name() for i in range(system.num_output_ports())}


def scenario(kind):
    return load_scenario(diagrams_dir() / f"{SCENARIOS[kind]}.yaml")


def test_every_controller_type_has_a_builder_and_a_command_port():
    assert tuple(CONTROLLER_BUILDERS) == CONTROLLER_TYPES
    assert set(COMMAND_PORTS) == set(CONTROLLER_TYPES) == set(CASES)


@pytest.mark.parametrize("kind", sorted(CONTROLLER_PORTS))
def test_each_controller_subdiagram_has_its_fixed_ports(kind):
    controller = make_controller(scenario(kind), controller_plant=make_panda_plant())
    inputs, outputs = CONTROLLER_PORTS[kind]
    assert controller.get_name() == names.CONTROLLER
    assert input_port_names(controller) == inputs
    assert output_port_names(controller) == outputs
    assert COMMAND_PORTS[kind] in outputs


@pytest.mark.parametrize("driver, command", [("torque", "actuation"),
                                             ("velocity", "velocity_command")])
def test_the_station_takes_its_driver_s_command_and_exports_the_same_outputs(driver, command):
    station = make_station(scenario("erg"), driver=driver)
    assert station.get_name() == names.STATION
    assert input_port_names(station) == {command}
    assert output_port_names(station) == STATION_OUTPUTS
    assert names.VISUALIZER not in subsystem_names(station)  # none without a Meshcat


def test_the_station_s_optional_ports_appear_with_what_needs_them():
    s = load_scenario(diagrams_dir() / "exp5_human_approach.yaml")
    s.faults.obstacle_period = 0.01
    station = make_station(s, Meshcat(), ghost=True, controllable_people=True)
    assert input_port_names(station) == {"actuation", "ghost_q", "person_motion_time",
                                         "person_offset"}
    assert output_port_names(station) == STATION_OUTPUTS | {"obstacle_age"}


@pytest.mark.parametrize("mode, kind, command", [("torque", "erg", "actuation"),
                                                 ("velocity", "braking_qp", "velocity_command")])
def test_the_lcm_station_has_the_simulated_station_s_control_ports(mode, kind, command):
    """A controller is wired to the robot over LCM exactly as to the simulated one."""
    s = scenario(kind)
    s.lcm.control_mode = mode
    station = make_lcm_station(s, DrakeLcm("memq://"))
    assert input_port_names(station) == {command} == input_port_names(
        make_station(s, driver=mode))
    assert {"state", "obstacles"} <= output_port_names(station)
    assert {"status_age", "status_counts", "outbox_counts"} <= output_port_names(station)


@pytest.mark.parametrize("kind", sorted(CASES))
def test_subsystems_ports_and_a_short_run(kind):
    s = scenario(kind)
    systems, ports = CASES[kind]
    diagram = build_diagram(s)
    assert diagram.get_name() == s.name
    assert COMMON_SYSTEMS <= subsystem_names(diagram, nested=False)
    present = subsystem_names(diagram)
    assert systems <= present, systems - present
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
    s = load_scenario(diagrams_dir() / "exp1_obstacle_free.yaml")
    present = subsystem_names(build_diagram(s, meshcat=Meshcat()))
    assert {names.VISUALIZER, "ghost_pose"} <= present


def test_pose_references_add_the_ik_and_its_loggers():
    diagram = build_diagram(load_scenario(diagrams_dir() / "exp4_plate_virtual_wall.yaml"))
    present = subsystem_names(diagram)
    assert {"plate", names.REFERENCES, names.LOG_EE_TARGET, names.LOG_IK_DIAGNOSTICS} <= present
    ik = diagram.GetSubsystemByName(names.REFERENCES)
    assert [ik.get_output_port(i).get_name() for i in range(ik.num_output_ports())] == [
        "q_reference", "diagnostics"]


def test_faults_splice_their_systems_in():
    s = load_scenario(diagrams_dir() / "exp5_human_approach.yaml")
    s.faults.noise_q = 1e-3
    s.faults.actuation_delay_steps = 1
    s.faults.obstacle_period = 0.01
    present = subsystem_names(build_diagram(s))
    assert {"measurement_noise", "actuation_delay", "obstacle_sensor", "aged_obstacles",
            names.LOG_OBSTACLE_AGE} <= present


def test_find_system_looks_inside_the_subdiagrams():
    diagram = build_diagram(scenario("erg"))
    assert names.find_system(diagram, names.GOVERNOR).get_name() == names.GOVERNOR
    assert names.find_system(diagram, names.STATION).get_name() == names.STATION
    with pytest.raises(KeyError, match="no subsystem named 'nothing'"):
        names.find_system(diagram, "nothing")


def test_a_logger_outside_the_registry_is_refused():
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantVectorSource([1.0]))
    with pytest.raises(ValueError, match="not in erg_drake.names.LOGGERS"):
        add_logger(builder, source.get_output_port(), "log_something_new", 0.01)


def test_body_capsules_are_drawn_on_request():
    scenario = load_scenario(diagrams_dir() / "exp3_wall_with_dsm_capsules.yaml")
    meshcat = Meshcat()
    assert "body_capsules" not in subsystem_names(build_diagram(scenario, meshcat=meshcat))
    scenario.visualization.body_capsules = True
    diagram = build_diagram(scenario, meshcat=meshcat)
    assert "body_capsules" in subsystem_names(diagram)
    diagram.ForcedPublish(diagram.CreateDefaultContext())
    assert all(meshcat.HasPath(f"body_capsules/{name}") for name in ("link1", "link5", "payload"))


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


def test_the_oracle_implementation_runs_the_same_scenario():
    """implementation: oracle swaps every compiled kernel for its numpy/pydrake oracle
    (erg_drake.kernels): the same closed loop to rounding."""
    from erg_drake.run.simulate import run_scenario

    s = load_scenario(diagrams_dir() / "exp3_wall_with_dsm.yaml")
    s.duration = 0.2
    s.references = s.references[1:2]  # its first step, at once
    s.references[0].t = 0.0
    compiled = run_scenario(s, quiet=True).log
    s.implementation = "oracle"
    governor = names.find_system(build_diagram(s), names.GOVERNOR)
    assert governor.core.kernels == ORACLE_KERNELS
    assert type(governor.core._predictors[0]).__name__ == "DrakePredictor"
    oracle = run_scenario(s, quiet=True).log
    assert np.abs(compiled["q_v"][-1] - compiled["q_v"][0]).max() > 1e-3  # q_v moves
    np.testing.assert_allclose(oracle["q"], compiled["q"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(oracle["q_v"], compiled["q_v"], rtol=0, atol=1e-9)


@pytest.mark.parametrize("noise", [False, True])
def test_a_hand_wired_station_and_governor_start_at_the_scenario_s_initial_q(noise):
    """Wired by hand (README, "Using the systems in your own diagram"), the station starts at
    robot.initial_q at rest (measured too, with its noise) and the governor's q_v at that
    q: not at the plant's default q = 0."""
    from erg_drake.scenario.derived import controller_plant_for
    from erg_drake.scenario.load import load_scenario_text

    q0 = [0.3, -0.5, 0.1, -2.0, 0.1, 1.8, 0.6]
    faults = "faults: {noise_q: 0.0005, noise_v: 0.001}\n" if noise else ""
    s = load_scenario_text(f"base: exp3_wall_with_dsm.yaml\nrobot: {{initial_q: {q0}}}\n{faults}")
    builder = DiagramBuilder()
    station = builder.AddSystem(make_station(s))
    controller = builder.AddSystem(make_controller(s, controller_plant=controller_plant_for(s)))
    q_r = builder.AddSystem(ConstantVectorSource(np.array(s.references[0].q)))
    builder.Connect(station.GetOutputPort("state"), controller.GetInputPort("state"))
    builder.Connect(station.GetOutputPort("obstacles"), controller.GetInputPort("obstacles"))
    builder.Connect(q_r.get_output_port(), controller.GetInputPort("q_reference"))
    builder.Connect(controller.GetOutputPort("actuation"), station.GetInputPort("actuation"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.Initialize()
    context = simulator.get_context()
    station_context = station.GetMyContextFromRoot(context)
    x = station.GetOutputPort("true_state").Eval(station_context)
    np.testing.assert_array_equal(x, np.concatenate([q0, np.zeros(7)]))
    measured = station.GetOutputPort("state").Eval(station_context)
    np.testing.assert_allclose(measured[:7], q0, atol=0.01 if noise else 0.0)
    q_v = controller.GetOutputPort("q_applied").Eval(controller.GetMyContextFromRoot(context))
    np.testing.assert_allclose(q_v, measured[:7], atol=0.0)


def test_a_hand_added_person_gets_the_human_safety_mode_when_the_controller_is_told():
    """make_governor's people=: a controller built from a scenario without `humans:` applies
    erg.human_safety to the people its obstacles input carries only when told (else the
    paper's frozen obstacles); the default follows the scenario."""
    from erg_drake import make_controller, make_governor
    from erg_drake.resources import resolve_scenario_path
    from erg_drake.scenario.derived import controller_plant_for
    from erg_drake.scenario.load import load_scenario

    exp3 = load_scenario(resolve_scenario_path("exp3_wall_with_dsm"))
    plant = controller_plant_for(exp3)
    assert make_governor(exp3, plant).core.params.human is None
    told = make_governor(exp3, plant, people=True).core.params.human
    assert told is not None and told.mode == exp3.erg.human_safety.mode == "ssm"
    hrc = load_scenario(resolve_scenario_path("hrc_pick_place_close"))
    assert make_governor(hrc, controller_plant_for(hrc)).core.params.human is not None
    assert make_controller(exp3, controller_plant=plant, people=True).HasSubsystemNamed(names.GOVERNOR)
    braking = load_scenario(resolve_scenario_path("braking_human_walking"))
    with pytest.raises(ValueError, match="erg controller only"):
        make_controller(braking, controller_plant=controller_plant_for(braking), people=True)
