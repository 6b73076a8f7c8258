"""One controller subdiagram per controller type, with fixed ports (erg_drake.names):

    pd:          state, q_reference             → actuation, q_applied
    erg:         state, q_reference, obstacles  → actuation, q_applied, diagnostics, compute_time
    braking_qp:  state, obstacles               → velocity_command, diagnostics, compute_time,
                                                  separation

`make_controller(scenario, controller_plant=..., aged_obstacles=...)` builds the scenario's;
it is wired to a station (erg_drake.station) from outside, by port name.
"""

from erg_drake.controllers.braking_qp import make_braking_controller
from erg_drake.controllers.erg import make_erg_controller, make_governor
from erg_drake.controllers.pd import make_pd_controller
from erg_drake.schema import CONTROLLER_TYPES, Scenario

CONTROLLER_BUILDERS = {"pd": make_pd_controller, "erg": make_erg_controller,
                       "braking_qp": make_braking_controller}
"""controller.type → the builder of its subdiagram."""
assert tuple(CONTROLLER_BUILDERS) == CONTROLLER_TYPES

COMMAND_PORTS = {"pd": "actuation", "erg": "actuation", "braking_qp": "velocity_command"}
"""controller.type → the station input its command goes to."""


def make_controller(scenario: Scenario, *, controller_plant, aged_obstacles: bool = False,
                    pd_on_robot: bool = False, command_latency: float = 0.0,
                    command_delay: float = 0.0, people: bool | None = None):
    """The scenario's controller subdiagram (named "controller"); `pd_on_robot` (pd, erg):
    the robot runs the PD+g on q_applied (drake-franka-driver's position mode), the
    commands used by it `command_latency` [s] after the update; `command_delay`
    (braking_qp) [s]: how long the robot may go on with a command after the state it was
    computed from. `people` (erg): people who move reach the obstacles input although the
    scenario has none (a person source of your own; see make_governor)."""
    kwargs = dict(controller_plant=controller_plant, aged_obstacles=aged_obstacles)
    if people is not None:
        if scenario.controller.type != "erg":
            raise ValueError("people= applies to the erg controller only")
        kwargs.update(people=people)
    if pd_on_robot:
        kwargs.update(pd_on_robot=True, command_latency=command_latency)
    if command_delay:
        kwargs.update(command_delay=command_delay)
    return CONTROLLER_BUILDERS[scenario.controller.type](scenario, **kwargs)


__all__ = ["CONTROLLER_BUILDERS", "COMMAND_PORTS", "make_controller", "make_governor"]
