"""Seed 000 experiments 1–3 as shipped: convergence and constraint satisfaction."""

import dataclasses

import numpy as np
import pytest

from erg_drake.metrics import run_metrics
from erg_drake.resources import diagrams_dir
from erg_drake.runlog import run_scenario
from erg_drake.scenario import load_scenario

HARD_LIMITS = ("torque", "joint_speed", "joint_range")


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


def test_exp3_wall_dsm_keeps_every_segment_in_front_of_the_wall(wall_runs):
    scenario, log = wall_runs["exp3_wall_with_dsm"]
    m = run_metrics(log)
    print(f"exp3 minimum wall clearance {m['wall_clearance'] * 100:.2f} cm")
    assert m["wall_clearance"] >= 0
    assert not set(HARD_LIMITS) & set(m["violations"])
    # The second reference is behind the wall: q_v settles at an admissible approximation.
    final_error = np.max(np.abs(log["q_r"][-1] - log["q_v"][-1]))
    assert final_error > 0.1
    assert np.max(np.abs(log["v"][-1])) < 1e-2
    assert np.max(np.abs(log["q_v"][-1] - log["q_v"][-50])) < 1e-3


def test_exp2_reports_its_clearance(wall_runs):
    _, log = wall_runs["exp2_wall_without_dsm"]
    m = run_metrics(log)
    # Recorded in the closing note; the paper measured ~2 cm of penetration on hardware.
    print(f"exp2 minimum wall clearance {m['wall_clearance'] * 100:.2f} cm")
    assert np.isfinite(m["wall_clearance"])
