"""Seed 001 on the full diagram: shipped experiments and seeded approaches."""

import numpy as np
import pytest

from erg_drake.metrics import braking_metrics, run_metrics
from erg_drake.random_cases import random_braking_approach_case
from erg_drake.resources import diagrams_dir
from erg_drake.runlog import run_scenario
from erg_drake.scenario import load_scenario

# Measured velocities lag the command through the joint-velocity interface (bandwidth λ):
# at most q̈_max (1/λ + 2Δt) = 20 · (1/250 + 0.002) = 0.12 rad/s beyond the box.
MEASURED_LAG = 0.12


def check_braking_run(log):
    b = braking_metrics(log)
    assert b["box_excess_command"] <= 1e-12, b
    assert b["box_excess_measured"] <= MEASURED_LAG, b
    assert b["speed_at_contact"] < 1e-2, b
    assert b["final_tracking_error"] < 1e-3, b
    m = run_metrics(log)
    assert not {"torque", "joint_speed", "joint_range"} & set(m["violations"]), m
    return b


@pytest.mark.parametrize("name", ["braking_human_walking", "braking_human_close"])
def test_shipped_braking_experiments(name):
    log = run_scenario(load_scenario(diagrams_dir() / f"{name}.yaml"), quiet=True).log
    b = check_braking_run(log)
    print(f"{name}: {b}")
    if name == "braking_human_walking":
        assert b["contact_ticks"] > 0  # the human does reach the workspace


@pytest.mark.slow
def test_seeded_approaches_stop_before_contact_and_resume():
    base = load_scenario(diagrams_dir() / "braking_human_walking.yaml")
    worst = {}
    for seed in range(8):
        b = check_braking_run(run_scenario(random_braking_approach_case(base, seed), quiet=True).log)
        for key, value in b.items():
            worst[key] = max(worst.get(key, -np.inf), value)
    print("worst over the approaches:", worst)
