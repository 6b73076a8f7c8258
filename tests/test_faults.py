"""Model-mismatch faults: friction model, seeded noise, actuation delay in the diagram."""

import numpy as np
import pytest

from erg_drake.judge.metrics import run_metrics
from erg_drake.resources import diagrams_dir
from erg_drake.scenario.load import load_scenario, load_scenario_text
from erg_drake import names
from erg_drake.run.diagram import build_diagram
from erg_drake.station.faults import JointFriction, MeasurementNoise, gaz_friction
from erg_drake.run.simulate import run_scenario


def test_gaz_friction_by_hand():
    phi1, phi2, phi3 = np.array([0.5]), np.array([5.0]), np.array([0.04])
    assert gaz_friction(np.zeros(1), phi1, phi2, phi3)[0] == 0.0  # zero at rest
    v = 1.0
    expected = 0.5 / (1 + np.exp(-5 * 1.04)) - 0.5 / (1 + np.exp(-5 * 0.04))
    assert gaz_friction(np.array([v]), phi1, phi2, phi3)[0] == pytest.approx(expected)
    assert gaz_friction(np.array([-v]), phi1, phi2, phi3)[0] < 0  # opposes the motion


def test_friction_system_subtracts_from_the_command():
    system = JointFriction(scale=1.0)
    context = system.CreateDefaultContext()
    system.GetInputPort("state").FixValue(context, np.concatenate([np.zeros(7), np.ones(7)]))
    system.GetInputPort("actuation").FixValue(context, np.full(7, 10.0))
    out = system.GetOutputPort("actuation_with_friction").Eval(context)
    assert np.all(out < 10.0) and np.all(out > 8.0)


def test_noise_is_seeded_and_resampled():
    def draws(seed):
        system = MeasurementNoise(sigma_q=1e-3, sigma_v=1e-2, period=1e-3, seed=seed)
        context = system.CreateDefaultContext()
        system.GetInputPort("state").FixValue(context, np.zeros(14))
        values = []
        for _ in range(3):
            context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector())
            values.append(system.GetOutputPort("measured_state").Eval(context).copy())
        return np.array(values)
    a, b, c = draws(1), draws(1), draws(2)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c) and not np.allclose(a[0], a[1])
    assert 1e-4 < np.std(a[:, :7]) < 1e-2


def test_faults_are_spliced_into_the_diagram_and_the_run_stays_safe():
    scenario = load_scenario_text(
        "base: exp1_obstacle_free.yaml\nduration: 3.0\n"
        "faults: {friction: true, noise_q: 0.001, noise_v: 0.01, actuation_delay_steps: 1}\n")
    diagram = build_diagram(scenario)
    for name in ("joint_friction", "measurement_noise", "actuation_delay"):
        names.find_system(diagram, name)
    m = run_metrics(run_scenario(scenario, quiet=True).log)
    assert m["joint_range_margin"] > 0


def test_bad_fault_values():
    text = "base: exp1_obstacle_free.yaml\n"
    with pytest.raises(ValueError, match="faults.noise_q: must be >= 0"):
        load_scenario_text(text + "faults: {noise_q: -1.0}\n")
    with pytest.raises(ValueError, match="erg.dsm_tightening: must be in"):
        load_scenario_text(text + "erg: {dsm_tightening: 1.5}\n")


def test_static_margins_and_limit_tightening_are_separate_options():
    from erg_drake.erg.core import GovernorParams
    from erg_drake.model.body import franka_body
    from erg_drake.model.robot import make_panda_plant, panda_limits

    limits, body = panda_limits(make_panda_plant()), franka_body("flange_mass_2p5kg")
    erg = load_scenario(diagrams_dir() / "static_safety_base.yaml").erg
    plain = GovernorParams.from_config(erg, limits, body, people=False).margins
    np.testing.assert_array_equal(plain.q_min, limits.q_min)
    assert plain.obstacle_margins == (0.0, 0.0, 0.0)
    erg.dsm_tightening = 0.1
    tight = GovernorParams.from_config(erg, limits, body, people=False).margins
    np.testing.assert_allclose(tight.tau_max, 0.9 * limits.tau_max)
    np.testing.assert_allclose(tight.qd_max, 0.9 * limits.qd_max)
    assert tight.ee_angular_speed == pytest.approx(0.9 * limits.ee_angular_speed)
    np.testing.assert_array_equal(tight.q_max, limits.q_max)  # δ stay out of the DSM
    assert tight.obstacle_margins == (0.0, 0.0, 0.0)
    erg.dsm_tightening, erg.dsm_static_margins, erg.delta_c = 0.0, True, 0.03
    static = GovernorParams.from_config(erg, limits, body, people=False).margins
    np.testing.assert_allclose(static.q_min, limits.q_min + 0.1)
    np.testing.assert_allclose(static.q_max, limits.q_max - 0.1)
    assert static.obstacle_margins == (0.01, 0.01, 0.03)
    np.testing.assert_array_equal(static.tau_max, limits.tau_max)


def test_static_margins_in_the_dsm_keep_the_wall_delta_away():
    # exp. 3 comes within 3.3 cm of the wall; with δ_w = 5 cm enforced by the DSM it must
    # stay 5 cm away (the NF alone does not: δ_w only sets where its repulsion peaks).
    scenario = load_scenario_text(
        "base: exp3_wall_with_dsm.yaml\nerg: {delta_w: 0.05, dsm_static_margins: true}\n")
    assert scenario.erg.dsm_static_margins and scenario.erg.delta_w == 0.05
    m = run_metrics(run_scenario(scenario, quiet=True).log)
    assert 0.05 <= m["model_wall_clearance"] < 0.06  # the paper chain's (robot.body: paper)


def test_static_margins_need_the_initial_configuration_outside_delta():
    wall = ("base: exp3_wall_with_dsm.yaml\nobstacles: {walls: [{normal: "
            "[0.6427876096865393, -0.7660444431189781, 0.0], offset: 0.2}]}\n")  # 3 mm away
    with pytest.raises(ValueError, match=r"obstacles.walls\[0\]: is 0.003 m from the robot at "
                                         r"robot.initial_q, inside erg.delta_w = 0.05"):
        load_scenario_text(wall + "erg: {delta_w: 0.05, dsm_static_margins: true}\n")
    load_scenario_text(wall + "erg: {delta_w: 0.05}\n")  # δ in the NF only: fine
    near_limit = ("base: exp3_wall_with_dsm.yaml\nerg: {dsm_static_margins: true}\n"
                  "robot: {initial_q: [2.85, -0.785, 0, -2.356, 0, 1.571, 0.785]}\n")
    with pytest.raises(ValueError, match=r"robot.initial_q\[0\]: is 0.047 rad from its limit, "
                                         r"inside erg.delta_q = 0.1"):
        load_scenario_text(near_limit)


def test_enforced_constraints_follow_the_dsm_terms_and_the_body():
    from erg_drake.judge.metrics import CONSTRAINTS, enforced_constraints, enforced_violations

    exp3 = load_scenario(diagrams_dir() / "exp3_wall_with_dsm.yaml")
    assert "ee_linear_speed" not in enforced_constraints(exp3)
    exp2 = load_scenario(diagrams_dir() / "exp2_wall_without_dsm.yaml")
    assert "wall" not in enforced_constraints(exp2)
    assert enforced_constraints(load_scenario(diagrams_dir() / "exp1_obstacle_free.yaml")) == list(CONSTRAINTS)
    braking = load_scenario(diagrams_dir() / "braking_human_walking.yaml")
    braking.erg.terms.wall = False  # ERG terms do not matter to another controller
    assert enforced_constraints(braking) == list(CONSTRAINTS)
    # A run whose hulls cross the wall while the paper chain does not, over the EE speed limit.
    m = {"torque_usage": 0.5, "joint_speed_usage": 0.5, "ee_linear_speed_usage": 1.1,
         "ee_angular_speed_usage": 0.5, "joint_range_margin": 0.1, "wall_clearance": -0.02,
         "sphere_clearance": np.inf, "cylinder_clearance": np.inf,
         "model_wall_clearance": 0.03, "model_sphere_clearance": np.inf,
         "model_cylinder_clearance": np.inf}
    assert enforced_violations(m, exp3) == []  # paper body: its chain is promised, EE speed off
    real = load_scenario(diagrams_dir() / "exp3_wall_with_dsm_capsules.yaml")
    assert enforced_violations(m, real) == ["wall"]  # franka body: the hulls are promised
    assert enforced_violations(m, exp2) == []


def test_unknown_payload_hypothesis_is_named():
    text = "base: exp1_obstacle_free.yaml\nerg: {payload_hypotheses: [franka_hand_0p7kg, brick]}\n"
    with pytest.raises(ValueError, match=r"erg.payload_hypotheses\[1\]: unknown payload 'brick'"):
        load_scenario_text(text)
