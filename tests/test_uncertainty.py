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
