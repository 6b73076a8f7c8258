"""The ERG (100 Hz) → q_v → PD+g (at the plant rate): Merckaert et al.'s two layers.

.. pydrake_system::

    name: controller (erg)
    input_ports:
    - state
    - q_reference
    - obstacles
    - state_age (pd_on_robot)
    - state_time (pd_on_robot)
    - q_in_force (pd_on_robot)
    output_ports:
    - actuation (not pd_on_robot)
    - q_applied
    - diagnostics
    - compute_time

With `pd_on_robot` (drake-franka-driver's position mode) the robot runs the PD+g: the
controller is the governor alone, its q_applied the command, `state_age` [s] says how old
the state is (the status's age; the governor advances it by that plus the command's
latency, erg_drake.erg.core), `state_time` [s] when it was measured (the status's utime)
and `q_in_force` the q the robot executes (the last command sent).
"""

from __future__ import annotations

from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder

from erg_drake import names
from erg_drake.controllers.pd import add_pd_gravity, export_input
from erg_drake.erg.core import GovernorCore, GovernorParams
from erg_drake.erg.systems import ErgGovernor
from erg_drake.kernels import Kernels
from erg_drake.model.robot import PlantMismatch, make_panda_plant, panda_limits
from erg_drake.scenario.derived import body_for, controller_payload_for, controller_plant_for
from erg_drake.schema import Scenario, UncertaintyConfig


def make_governor(scenario: Scenario, controller_plant: MultibodyPlant,
                  kernels: Kernels | None = None,
                  state_age_offset: float | None = None,
                  people: bool | None = None) -> ErgGovernor:
    """The ERG of the scenario's `erg:` block on the controller's model; `kernels`: the
    implementations (default: the scenario's `implementation` for all of them);
    `state_age_offset` [s]: the governor takes a state_age input and adds this to it;
    `people`: whether people who move reach its obstacles input, so that the human-safety
    mode (erg.human_safety) applies to their primitives — default: the scenario has
    `humans:`. A diagram that wires its own person source to a scenario without people
    must say people=True, else the person counts as Merckaert et al.'s frozen obstacle."""
    body = body_for(scenario)
    people = bool(scenario.humans) if people is None else people
    params = GovernorParams.from_config(scenario.erg, panda_limits(controller_plant), body,
                                        people=people)
    hypotheses = [make_panda_plant(payload=name)
                  for name in dict.fromkeys(scenario.erg.payload_hypotheses)
                  if name != controller_payload_for(scenario)]  # the model is always rolled out
    if scenario.erg.verify_uncertainty:
        hypotheses += uncertainty_vertices(scenario)
    core = GovernorCore(plant=controller_plant, body=body,
                        kp=scenario.controller.kp, kd=scenario.controller.kd, params=params,
                        kernels=Kernels.every(scenario.implementation) if kernels is None
                        else kernels, hypothesis_plants=hypotheses)
    return ErgGovernor(core=core, state_age=state_age_offset is not None,
                       state_age_offset=state_age_offset or 0.0)


def uncertainty_vertices(scenario: Scenario) -> list[MultibodyPlant]:
    """The controller's model carrying robot.uncertainty's lightest and heaviest unknown
    tool (a tool of 0 kg is the model itself, rolled out anyway)."""
    u = scenario.robot.uncertainty or UncertaintyConfig()
    return [controller_plant_for(scenario, PlantMismatch(tool_kg=float(m),
                                                         tool_at=tuple(u.extra_mass_centre)))
            for m in dict.fromkeys(u.extra_mass_kg) if m > 0]


def make_erg_controller(scenario: Scenario, *, controller_plant: MultibodyPlant,
                        aged_obstacles: bool = False, pd_on_robot: bool = False,
                        command_latency: float = 0.0, people: bool | None = None) -> Diagram:
    """The erg controller subdiagram (module docstring). The governor ages nothing itself:
    `aged_obstacles` does not change it (AgedObstacles in the station makes old data
    conservative, erg_drake.obstacles.sensing). `command_latency` [s] (pd_on_robot): from
    the send to the robot's use of a command. `people`: as make_governor's."""
    builder = DiagramBuilder()
    governor = builder.AddNamedSystem(names.GOVERNOR, make_governor(
        scenario, controller_plant, state_age_offset=command_latency if pd_on_robot else None,
        people=people))
    q_applied = governor.GetOutputPort("q_applied")
    if pd_on_robot:
        builder.ExportInput(governor.get_state_input_port(), names.STATE_PORT)
        builder.ExportInput(governor.GetInputPort("state_age"), names.STATE_AGE_PORT)
        builder.ExportInput(governor.GetInputPort("state_time"), names.STATE_TIME_PORT)
        builder.ExportInput(governor.GetInputPort("q_in_force"), names.Q_IN_FORCE_PORT)
    else:
        pd = add_pd_gravity(builder, scenario, controller_plant, q_applied)
        export_input(builder, names.STATE_PORT, governor.get_state_input_port(),
                     pd.get_state_input_port())
    builder.ExportInput(governor.get_q_target_input_port(), names.Q_REFERENCE_PORT)
    builder.ExportInput(governor.get_obstacles_input_port(), names.OBSTACLES_PORT)
    builder.ExportOutput(q_applied, names.Q_APPLIED_PORT)
    builder.ExportOutput(governor.GetOutputPort("diagnostics"), names.DIAGNOSTICS_PORT)
    builder.ExportOutput(governor.GetOutputPort("compute_time"), names.COMPUTE_TIME_PORT)
    diagram = builder.Build()
    diagram.set_name(names.CONTROLLER)
    return diagram
