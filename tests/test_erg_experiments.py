"""Seed 000 experiments 1–3 as shipped: convergence and constraint satisfaction."""


import numpy as np
import pytest

from erg_drake.judge.metrics import kinematic_model, enforced_violations, run_metrics
from erg_drake.model.chain import trajectory_points
from erg_drake.obstacles.geometry import wall_clearance
from erg_drake.resources import diagrams_dir
from erg_drake.scenario.load import load_scenario, scenario_from_log
from erg_drake.sim.runlog import run_scenario


def run(name, duration=None):
    scenario = load_scenario(diagrams_dir() / f"{name}.yaml")
    return scenario, run_scenario(scenario, duration=duration, quiet=True).log


@pytest.fixture(scope="module")
def exp1_long():
    # The shipped 10 s run plus a 10 s hold after the last step (t = 6.5 s).
    return run("exp1_obstacle_free", duration=16.5)


def test_exp1_reaches_every_reference_and_holds(exp1_long):
    scenario, log = exp1_long
    t, q = log["t"], log["q"]
    for ref in scenario.references:
        error = np.max(np.abs(q - np.asarray(ref.q)), axis=1)
        within = (t >= ref.t + 3.0 - 1e-9)
        first = np.argmax(within)
        assert error[first] < 0.03, f"step at {ref.t} s: error {error[first]:.4f} rad after 3 s"
    assert np.max(np.abs(q[-1] - scenario.references[-1].q)) < 1e-3
    np.testing.assert_allclose(log["q_v"][-1], scenario.references[-1].q, atol=1e-3)


def test_exp1_satisfies_every_constraint(exp1_long):
    _, log = exp1_long
    assert np.all(log["dsm"] >= 0)
    m = run_metrics(log)
    assert m["violations"] == [], m
    assert m["torque_usage"] > 0.3 and m["joint_speed_usage"] > 0.5  # the steps are not trivial


@pytest.fixture(scope="module")
def wall_runs():
    # 12 s: the shipped 8 s plus time for q_v to settle at the admissible approximation.
    return {name: run(name, duration=12.0) for name in ("exp2_wall_without_dsm", "exp3_wall_with_dsm")}


def promised_violations(log):
    """Violated constraints whose DSM term the run's ERG has on (what it promises)."""
    return enforced_violations(run_metrics(log)["violations"], scenario_from_log(log))


def q_v_wall_clearance(log):
    """The wall clearance of the applied references' own configurations (statically)."""
    frames = tuple(str(f) for f in log["segment_frames"])
    points, _ = trajectory_points(kinematic_model(frames), log["q_v"], np.zeros_like(log["q_v"]))
    return float(np.min(wall_clearance(points, log["walls"])))


def test_exp3_wall_dsm_keeps_every_segment_in_front_of_the_wall(wall_runs):
    """Exp. 3 promises every constraint whose DSM term is on: torque, joint range and speed,
    and the wall. It does not promise the EE speed: the paper leaves that term out "since it
    ... will not be violated"; here it is (100 % linear, 122 % angular), which
    analysis/reproduction.md reports beside the paper's claim."""
    scenario, log = wall_runs["exp3_wall_with_dsm"]
    m = run_metrics(log)
    print(f"exp3 minimum wall clearance {m['wall_clearance'] * 100:.2f} cm, EE speed "
          f"{m['ee_linear_speed_usage']:.3f} / {m['ee_angular_speed_usage']:.3f} of the limits")
    assert not scenario.erg.terms.ee_speed
    assert promised_violations(log) == [], m
    assert m["wall_clearance"] >= 0
    assert m["ee_angular_speed_usage"] > 1.0  # the paper's claim about the term does not hold
    # The second reference is behind the wall: q_v settles at an admissible approximation.
    final_error = np.max(np.abs(log["q_r"][-1] - log["q_v"][-1]))
    assert final_error > 0.1
    assert np.max(np.abs(log["v"][-1])) < 1e-2
    assert np.max(np.abs(log["q_v"][-1] - log["q_v"][-50])) < 1e-3


def test_exp2_navigation_field_keeps_q_v_but_not_the_robot_off_the_wall(wall_runs):
    """Exp. 2 leaves the wall out of the DSM: the NF keeps the applied reference q_v in front
    of the wall, but nothing bounds the transient between q_v and the robot, which cuts into
    the wall's influence region (on hardware the paper saw ~2 cm of penetration; this
    simulated plant keeps 5.6 cm). The constraints it does enforce hold."""
    _, log = wall_runs["exp2_wall_without_dsm"]
    m = run_metrics(log)
    reference = q_v_wall_clearance(log)
    print(f"exp2 minimum wall clearance: robot {m['wall_clearance'] * 100:.2f} cm, q_v "
          f"{reference * 100:.2f} cm")
    assert promised_violations(log) == [], m
    assert reference > 0.05
    assert m["wall_clearance"] < reference - 0.03  # the robot is well ahead of its reference
