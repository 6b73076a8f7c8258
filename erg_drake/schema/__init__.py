"""The scenario schema: dataclasses only (loaded by erg_drake.scenario.load).

Each field's docstring says what it means and its unit; the default is the value in force
when a scenario file does not set the field. The ERG defaults are Merckaert et al.'s printed
parameters (§V-B..E), the braking defaults Joseph et al.'s (§IV, eq. 11): a paper scenario
states only what its experiment changes. `diagrams/REFERENCE.md` is generated from this
package (`python -m erg_drake.scenario.field_docs`).

No `from __future__ import annotations` here: Drake's typed YAML loader reads the field
types themselves.
"""

import dataclasses as dc
import typing  # noqa: F401

from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig

from erg_drake.schema.braking import BrakingConfig, BrakingTrajectory  # noqa: F401
from erg_drake.schema.erg import (  # noqa: F401
    Envelope, ErgConfig, ErgTerms, FailsafeConfig, GuardMargins, HumanSafetyConfig)
from erg_drake.schema.faults import FaultsConfig  # noqa: F401
from erg_drake.schema.lcm import DriverConfig, LcmConfig  # noqa: F401
from erg_drake.schema.robot import (  # noqa: F401
    PAPER_Q0, ControllerConfig, RobotConfig, UncertaintyConfig)
from erg_drake.schema.world import (  # noqa: F401
    Cylinder, HumanApproach, HumanConfig, HumanKeyframe, HumanStanding, Obstacles, PlateConfig,
    PlateWaypoint, Pose, Reference, Sphere, Wall)

CONTROLLER_TYPES = ("pd", "erg", "braking_qp")
"""controller.type (the keys of erg_drake.controllers.CONTROLLER_BUILDERS)."""
LCM_CONTROL_MODES = ("auto", "position", "velocity", "torque")
"""lcm.control_mode: drake-franka-driver's --control_mode (position with
--use_torque_for_position); auto is position for pd and erg, velocity for braking_qp."""


@dc.dataclass
class VisualizationConfig:
    """The Meshcat drawing of a run (a recording with --html, or `erg-drake live`)."""

    publish_period: float = 0.02
    """Publish period of the Meshcat recording [s]."""
    ghost: bool = True
    """Draw the applied reference q_v as a translucent robot."""
    body_capsules: bool = False
    """Also draw the capsules the controller keeps off obstacles (robot.body) on the robot,
    whose visual is Franka's collision hulls."""


def _plant_config() -> MultibodyPlantConfig:
    # Unsampled output ports: a 1 kHz discrete controller updating at t_k then reads x_k
    # (with sampled ports it read the post-step x_k+1, a look-ahead no real controller
    # has), and the plant skips computing its contact outputs every step (~5 µs of ~19).
    return MultibodyPlantConfig(time_step=0.001, use_sampled_output_ports=False)


@dc.dataclass
class Scenario:
    """One simulated run: the robot, its controller, references, obstacles, people and
    faults, and Drake's plant and simulator settings."""

    name: str = "scenario"
    """The diagram's name, in logs and sweep tables."""
    description: str = ""
    """One line for a reader (the paper experiment, the variant)."""
    duration: float = 5.0
    """Simulated time [s]."""
    robot: RobotConfig = dc.field(default_factory=RobotConfig)
    controller: ControllerConfig = dc.field(default_factory=ControllerConfig)
    erg: ErgConfig = dc.field(default_factory=ErgConfig)
    braking: BrakingConfig = dc.field(default_factory=BrakingConfig)
    references: list[Reference] = dc.field(default_factory=list)
    """Joint or EE pose steps (one kind); with joint steps, robot.initial_q until the first."""
    plate: typing.Optional[PlateConfig] = None
    """A moving end-effector pose reference; replaces `references` (turned into q_r by IK)."""
    ik_period: float = 0.01
    """[s] between IK solves of a pose reference (`references` with pose, or `plate`)."""
    obstacles: Obstacles = dc.field(default_factory=Obstacles)
    humans: list[HumanConfig] = dc.field(default_factory=list)
    faults: FaultsConfig = dc.field(default_factory=FaultsConfig)
    lcm: LcmConfig = dc.field(default_factory=LcmConfig)
    plant: MultibodyPlantConfig = dc.field(default_factory=_plant_config)
    """Drake's MultibodyPlantConfig of the simulated plant (discrete, time_step 1 ms,
    use_sampled_output_ports false so that controllers read the state at their tick)."""
    simulator: SimulatorConfig = dc.field(default_factory=SimulatorConfig)
    """Drake's SimulatorConfig (target_realtime_rate 0: as fast as possible)."""
    visualization: VisualizationConfig = dc.field(default_factory=VisualizationConfig)
    implementation: str = "compiled"
    """"compiled" (numba kernels) or "oracle" (the numpy/pydrake code they are tested
    against, 2-45× slower; the same behaviour to rounding): erg_drake.kernels."""
