"""The stated model uncertainty (robot.uncertainty) and the random plants drawn from it."""

import numpy as np
import pytest

from erg_drake.resources import diagrams_dir
from erg_drake.scenario.load import load_scenario
from erg_drake.schema.robot import UncertaintyConfig
from erg_drake.sweep.random_cases import (
    random_static_case, random_uncertain_static_case, random_uncertain_static_outside_case)


@pytest.fixture(scope="module")
def base():
    return load_scenario(diagrams_dir() / "static_safety_base.yaml")


def _within(case, u: UncertaintyConfig, scale: float) -> None:
    r, f = case.robot, case.faults
    assert scale * u.extra_mass_kg[0] <= r.tool_kg <= scale * u.extra_mass_kg[1]
    offset = np.asarray(r.tool_at) - np.asarray(u.extra_mass_centre)
    assert np.linalg.norm(offset) <= scale * u.extra_mass_radius + 1e-12
    assert np.all(np.abs(np.asarray(r.link_mass_scale) - 1) <= scale * u.link_mass_error)
    assert f.friction and 0 <= f.friction_scale <= scale * u.friction_scale
    assert 0 <= f.actuation_delay_steps <= scale * u.actuation_delay_steps
    assert 0 <= f.noise_q <= scale * u.noise_q and 0 <= f.noise_v <= scale * u.noise_v


def test_each_drawn_plant_is_in_the_set_and_the_controller_keeps_its_model(base):
    """The plant (tool, links, friction, delay, noise) is drawn inside the defaults' set;
    the obstacles, references and the controller's model are random_static_case's."""
    u = UncertaintyConfig()
    tools, delays = [], set()
    for seed in range(40):
        case = random_uncertain_static_case(base, seed)
        _within(case, u, 1.0)
        tools.append(case.robot.tool_kg)
        delays.add(case.faults.actuation_delay_steps)
        plain = random_static_case(base, seed)
        assert case.obstacles == plain.obstacles and case.references == plain.references
        assert case.robot.controller_payload == plain.robot.controller_payload
        assert case.robot.controller_payload_kg == plain.robot.controller_payload_kg
        assert case.controller == plain.controller and case.erg == plain.erg
    assert max(tools) > 0.8 and min(tools) < 0.2 and delays == {0, 1}  # the set is spanned
    again = random_uncertain_static_case(base, 7)
    assert again.robot.tool_kg == random_uncertain_static_case(base, 7).robot.tool_kg


def test_the_outside_family_draws_beyond_the_set(base):
    u = UncertaintyConfig()
    cases = [random_uncertain_static_outside_case(base, seed) for seed in range(30)]
    for case in cases:
        _within(case, u, 2.0)
    assert any(c.robot.tool_kg > u.extra_mass_kg[1] for c in cases)
    assert any(c.faults.actuation_delay_steps == 2 for c in cases)


def test_a_scenario_s_own_set_is_what_is_drawn(base):
    import copy

    narrow = copy.deepcopy(base)
    narrow.robot.uncertainty = UncertaintyConfig(extra_mass_kg=[0.2, 0.3], link_mass_error=0.0,
                                                 actuation_delay_steps=0)
    for seed in range(10):
        case = random_uncertain_static_case(narrow, seed)
        assert 0.2 <= case.robot.tool_kg <= 0.3
        assert case.robot.link_mass_scale == [1.0] * 7 and case.faults.actuation_delay_steps == 0



def _executed(scenario, core, q, v, q_v, duration, mismatch):
    """A Drake simulation (1 ms) of the plant with `mismatch` under the controller's PD+g
    executing the failsafe from (q, q̇): q_v for one period, then every period the
    governor's braking step from the measured state, held once past the horizon (as the
    governor does, GovernorCore.past_horizon): q every millisecond."""
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder, LeafSystem
    from pydrake.systems.primitives import LogVectorOutput

    from erg_drake.control.pd_gravity import PdGravityController
    from erg_drake.model.robot import add_panda
    from erg_drake.obstacles.geometry import ObstacleSet
    from erg_drake.scenario.derived import controller_plant_for

    class Executed(LeafSystem):
        def __init__(self):
            super().__init__()
            self._state = self.DeclareVectorInputPort("state", 14)
            self._q_v = self.DeclareDiscreteState(np.asarray(q_v, float))
            self._ticks = self.DeclareDiscreteState(1)
            period = core.params.period
            self.DeclarePeriodicDiscreteUpdateEvent(period, period, self._brake)
            self.DeclareStateOutputPort("q_v", self._q_v)

        def _brake(self, context, state):
            x = self._state.Eval(context)
            ticks = int(context.get_discrete_state(self._ticks).get_value()[0])
            state.set_value(self._ticks, [ticks + 1])
            if not core.past_horizon(ticks):
                now = context.get_discrete_state(self._q_v).get_value()
                rest = core.rest_energy(x[:7], ObstacleSet.empty())
                state.set_value(self._q_v, core.braking_step(x[:7], x[7:], now, rest)[0])

    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    arm = add_panda(plant, payload=scenario.robot.payload, position_limits=False,
                    mismatch=mismatch)
    plant.Finalize()
    pd = builder.AddSystem(PdGravityController(controller_plant=controller_plant_for(scenario),
                                               kp=scenario.controller.kp, kd=scenario.controller.kd))
    reference = builder.AddSystem(Executed())
    builder.Connect(plant.get_state_output_port(arm), reference.get_input_port())
    builder.Connect(plant.get_state_output_port(arm), pd.get_state_input_port())
    builder.Connect(reference.get_output_port(), pd.get_q_applied_input_port())
    builder.Connect(pd.GetOutputPort("actuation"), plant.get_actuation_input_port(arm))
    log = LogVectorOutput(plant.get_state_output_port(arm), builder, 1e-3)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant.SetPositionsAndVelocities(plant.GetMyContextFromRoot(context), np.concatenate([q, v]))
    simulator.AdvanceTo(duration)
    return log.FindLog(context).data()[:7].T


def test_the_tool_vertex_refuses_a_failsafe_the_heavier_plant_would_break():
    """Joint 4 43 mrad above its lower limit, sinking at 53 mrad/s: holding q_v = q, then
    braking, passes the failsafe on the model; on a plant with the set's heaviest tool (1 kg)
    the executed failsafe takes joint 4 past its limit (a Drake simulation of that plant,
    the judge), and erg.verify_uncertainty, which rolls that vertex out, refuses it."""
    import dataclasses

    from erg_drake.controllers import make_governor
    from erg_drake.model.robot import PlantMismatch
    from erg_drake.obstacles.geometry import ObstacleSet
    from erg_drake.scenario.derived import controller_plant_for

    scenario = load_scenario(diagrams_dir() / "exp1_obstacle_free.yaml")
    scenario.robot.payload = "franka_hand_0p7kg"
    robust = dataclasses.replace(scenario, erg=dataclasses.replace(scenario.erg,
                                                                    verify_uncertainty=True))
    nominal = make_governor(scenario, controller_plant_for(scenario)).core
    vertex = make_governor(robust, controller_plant_for(robust)).core
    assert nominal.hypotheses == 0 and vertex.hypotheses == 1
    q = np.array([0.0, 0.3302, 0.0, -3.0282, 0.0, 2.0945, 0.7854])
    v = np.zeros(7)
    v[3] = -0.0527
    none = ObstacleSet.empty()
    rest = nominal.rest_energy(q, none)
    assert nominal.failsafe_holds(q, v, q, none, none, rest)
    assert not vertex.failsafe_holds(q, v, q, none, none, rest)
    q_min = nominal.params.margins.q_min[3]
    u = UncertaintyConfig()
    heavy = _executed(scenario, nominal, q, v, q, 1.5, PlantMismatch(
        tool_kg=u.extra_mass_kg[1], tool_at=tuple(u.extra_mass_centre)))
    exact = _executed(scenario, nominal, q, v, q, 1.5, None)
    assert np.min(heavy[:, 3]) < q_min < np.min(exact[:, 3]) - 0.03


@pytest.mark.slow
@pytest.mark.parametrize("seed", [16, 30])
def test_random_plants_that_break_the_model_only_failsafe_keep_the_promise_when_verified(
        base, seed):
    """Two plants of the set on which the model-only failsafe broke the static promise
    (case 16: joint 4 12 mrad past its limit, a 0.57 kg tool; case 30: joint speed 1.006 ×
    q̇_max, 0.79 kg): with the tool's vertices rolled out and the set's guard margins
    (diagrams/uncertain_static_base.yaml) the same plant keeps it (judged on the hulls)."""
    from erg_drake.run.simulate import run_scenario
    from erg_drake.sweep.worker import metrics_row

    verified = load_scenario(diagrams_dir() / "uncertain_static_base.yaml")
    verdicts = {}
    for name, scenario in (("model only", base), ("verified", verified)):
        case = random_uncertain_static_case(scenario, seed)
        row = metrics_row(run_scenario(case, quiet=True).log)
        verdicts[name] = row["promise_static"]
    assert verdicts["model only"] > 0 and verdicts["verified"] == 0, verdicts
