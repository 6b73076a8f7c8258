"""Safe human–robot coexistence controllers for a Franka Emika Panda as Drake diagrams.

Public systems and helpers; see the README for a hand-wired example.
"""

from erg_drake._cache import configure_numba_cache

# Before any module compiles a kernel: numba's cache goes to the user's cache folder, never
# beside the installed code (a read-only or later-replaced install).
configure_numba_cache()

from erg_drake.braking.systems import (
    BrakingVelocityController, JointVelocityInterface, SeparationDistanceSource)
from erg_drake.sim.diagram import build_diagram, make_governor
from erg_drake.erg.systems import ErgGovernor
from erg_drake.erg.core import GovernorCore
from erg_drake.humans import HumanObstacleSource, HumanVisualizer
from erg_drake.references.ik import InverseKinematicsSystem
from erg_drake.references.pose import PoseReferenceSource
from erg_drake.obstacles.geometry import ObstacleSet
from erg_drake.obstacles.sources import StaticObstacleSource
from erg_drake.control.pd_gravity import PdGravityController, lyapunov_energy, pd_gravity_torque
from erg_drake.model.robot import (
    PandaLimits, Segments, add_panda, default_segments, make_panda_plant, panda_limits,
)
from erg_drake.sim.runlog import run_scenario
from erg_drake.scenario.schema import Scenario
from erg_drake.errors import InputError
from erg_drake.scenario.load import load_scenario, load_scenario_text

__all__ = [
    "BrakingVelocityController", "ErgGovernor", "GovernorCore", "HumanObstacleSource",
    "HumanVisualizer", "InverseKinematicsSystem", "JointVelocityInterface",
    "PoseReferenceSource", "SeparationDistanceSource", "make_governor",
    "ObstacleSet", "PandaLimits", "PdGravityController", "Scenario", "InputError",
    "Segments", "StaticObstacleSource", "add_panda", "build_diagram", "default_segments",
    "load_scenario", "load_scenario_text", "lyapunov_energy", "make_panda_plant",
    "panda_limits", "pd_gravity_torque", "run_scenario",
]
