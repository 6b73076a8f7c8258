"""What a scenario implies beyond its fields: the controller's model, its body, how fast
aged obstacle data grow. One definition each, for the station, the controllers and the judge.
"""

from __future__ import annotations

from pydrake.multibody.plant import MultibodyPlant

from erg_drake.model.body import Body, robot_body
from erg_drake.model.robot import make_panda_plant
from erg_drake.schema import Scenario


def controller_payload_for(scenario: Scenario) -> str:
    """The payload of the controller's model: the simulated one unless the scenario says otherwise."""
    r = scenario.robot
    return r.payload if r.controller_payload is None else r.controller_payload


def controller_plant_for(scenario: Scenario, mismatch=None) -> MultibodyPlant:
    """The controller's own model: the simulated payload unless the scenario says otherwise
    (with `mismatch`, a PlantMismatch, that model carrying it: a plant hypothesis)."""
    r = scenario.robot
    payload_kg = r.controller_payload_kg
    if payload_kg is None and r.controller_payload is None:  # the simulated payload's mass
        payload_kg = r.payload_kg
    return make_panda_plant(payload=controller_payload_for(scenario), payload_kg=payload_kg,
                            mismatch=mismatch)


def body_for(scenario: Scenario) -> Body:
    """The body the scenario's controller keeps off obstacles (robot.body)."""
    return robot_body(scenario.robot)


def aging_speed(scenario: Scenario) -> float:
    """[m/s] how fast old obstacle data grow: faults.obstacle_speed_bound, for the ERG in
    modes ssm and pfl at least erg.human_safety.speed (the sets must contain the person)."""
    speed = scenario.faults.obstacle_speed_bound
    if scenario.controller.type == "erg" and scenario.erg.human_safety.mode != "paper":
        speed = max(speed, scenario.erg.human_safety.speed)
    return speed
