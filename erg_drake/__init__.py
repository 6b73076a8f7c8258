"""Safe human–robot coexistence controllers for a Franka Emika Panda as Drake diagrams.

Public systems and helpers; see the README for a hand-wired example.
"""

from erg_drake._cache import configure_numba_cache

# Before any module compiles a kernel: numba's cache goes to the user's cache folder, never
# beside the installed code (a read-only or later-replaced install).
configure_numba_cache()

from erg_drake.braking.systems import (
    BrakingVelocityController, JointVelocityInterface, SeparationDistanceSource)
from erg_drake.diagram import build_diagram, make_governor
from erg_drake.erg.governor import ErgGovernor, GovernorCore
from erg_drake.humans import HumanObstacleSource, HumanVisualizer
from erg_drake.ik import InverseKinematicsSystem
from erg_drake.pose_reference import PoseReferenceSource
from erg_drake.geometry import ObstacleSet
from erg_drake.obstacles import StaticObstacleSource
from erg_drake.pd_gravity import PdGravityController, lyapunov_energy, pd_gravity_torque
from erg_drake.robot import (
    PandaLimits,
    Segments,
    add_panda,
    default_segments,
    make_panda_plant,
    panda_limits,
)
from erg_drake.runlog import run_scenario
from erg_drake.scenario import Scenario, ScenarioError, load_scenario, load_scenario_text

__all__ = [
    "BrakingVelocityController", "ErgGovernor", "GovernorCore", "HumanObstacleSource",
    "HumanVisualizer", "InverseKinematicsSystem", "JointVelocityInterface",
    "PoseReferenceSource", "SeparationDistanceSource", "make_governor",
    "ObstacleSet", "PandaLimits", "PdGravityController", "Scenario", "ScenarioError",
    "Segments", "StaticObstacleSource", "add_panda", "build_diagram", "default_segments",
    "load_scenario", "load_scenario_text", "lyapunov_energy", "make_panda_plant",
    "panda_limits", "pd_gravity_torque", "run_scenario",
]
