"""Model-mismatch faults: friction model, seeded noise, actuation delay in the diagram."""

import numpy as np
import pytest

from erg_drake.diagram import build_diagram
from erg_drake.faults import JointFriction, MeasurementNoise, gaz_friction
from erg_drake.metrics import run_metrics
from erg_drake.resources import diagrams_dir
from erg_drake.runlog import run_scenario
from erg_drake.scenario import load_scenario, load_scenario_text


def test_gaz_friction_by_hand():
    phi1, phi2, phi3 = np.array([0.5]), np.array([5.0]), np.array([0.04])
    assert gaz_friction(np.zeros(1), phi1, phi2, phi3)[0] == 0.0  # zero at rest
    v = 1.0
    expected = 0.5 / (1 + np.exp(-5 * 1.04)) - 0.5 / (1 + np.exp(-5 * 0.04))
    assert gaz_friction(np.array([v]), phi1, phi2, phi3)[0] == pytest.approx(expected)
    assert gaz_friction(np.array([-v]), phi1, phi2, phi3)[0] < 0  # opposes the motion


def test_friction_system_subtracts_from_the_command():
    system = JointFriction()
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
    text = (diagrams_dir() / "exp1_obstacle_free.yaml").read_text()
    text += "faults: {friction: true, noise_q: 0.001, noise_v: 0.01, actuation_delay_steps: 1}\n"
    scenario = load_scenario_text(text.replace("duration: 10.0", "duration: 3.0"))
    diagram = build_diagram(scenario)
    for name in ("joint_friction", "measurement_noise", "actuation_delay"):
        assert diagram.HasSubsystemNamed(name)
    m = run_metrics(run_scenario(scenario, quiet=True).log)
    assert m["joint_range_margin"] > 0


def test_bad_fault_values():
    text = (diagrams_dir() / "exp1_obstacle_free.yaml").read_text()
    with pytest.raises(ValueError, match="faults.noise_q: must be >= 0"):
        load_scenario_text(text + "faults: {noise_q: -1.0}\n")
    with pytest.raises(ValueError, match="erg.dsm_tightening: must be in"):
        load_scenario_text(text.replace("  kappa_e: 7.5\n", "  kappa_e: 7.5\n  dsm_tightening: 1.5\n"))
