"""The Panda model: plant loading and limits read from the model files.

Joint position, velocity and effort limits come from the URDF (via the plant); acceleration,
jerk and Cartesian limits come from models/panda_parameters.yaml, as do the bodies of
erg_drake.model.body. No other module repeats these numbers.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.math import RigidTransform
from pydrake.multibody.tree import ModelInstanceIndex, SpatialInertia

from erg_drake.resources import models_dir

NUM_JOINTS = 7
BASE_FRAME = "panda_link0"
FLANGE_FRAME = "panda_link8"
NO_PAYLOAD = "none"


@functools.cache
def model_parameters() -> dict:
    """The parsed models/panda_parameters.yaml (read once)."""
    return yaml.safe_load((models_dir() / "panda_parameters.yaml").read_text())


@functools.cache
def arm_limits() -> PandaLimits:
    """panda_limits of the bare arm (built once: the limits do not depend on the payload)."""
    return panda_limits(make_panda_plant())


def first_outside_range(q, limits: PandaLimits) -> int | None:
    """The first joint of q outside [q_min, q_max], or None."""
    outside = (np.asarray(q) < limits.q_min) | (np.asarray(q) > limits.q_max)
    return int(np.argmax(outside)) if np.any(outside) else None


def payload_names() -> list[str]:
    """Payload variants shipped in models/payloads/ (plus "none")."""
    return sorted(p.stem for p in (models_dir() / "payloads").glob("*.urdf")) + [NO_PAYLOAD]


@dataclass(frozen=True)
class PandaLimits:
    """Hardware limits. Units: rad, rad/s, rad/s², rad/s³, N·m, m/s, rad/s."""

    q_min: np.ndarray
    q_max: np.ndarray
    qd_max: np.ndarray
    tau_max: np.ndarray
    qdd_max: np.ndarray
    qddd_max: np.ndarray
    ee_linear_speed: float
    ee_angular_speed: float

    def __post_init__(self):
        for name in ("q_min", "q_max", "qd_max", "tau_max", "qdd_max", "qddd_max"):
            getattr(self, name).setflags(write=False)


def panda_limits(plant: MultibodyPlant, model: ModelInstanceIndex | None = None) -> PandaLimits:
    """Limits of the arm in `plant` (parsed with position limits) and the data file."""
    q_min = plant.GetPositionLowerLimits()[:NUM_JOINTS].copy()
    q_max = plant.GetPositionUpperLimits()[:NUM_JOINTS].copy()
    if not (np.all(np.isfinite(q_min)) and np.all(np.isfinite(q_max))):
        raise ValueError("panda_limits needs a plant parsed with its joint position limits")
    data = model_parameters()["limits"]
    return PandaLimits(
        q_min=q_min,
        q_max=q_max,
        qd_max=plant.GetVelocityUpperLimits()[:NUM_JOINTS].copy(),
        tau_max=plant.GetEffortUpperLimits()[:NUM_JOINTS].copy(),
        qdd_max=np.array(data["qdd_max"], float),
        qddd_max=np.array(data["qddd_max"], float),
        ee_linear_speed=float(data["cartesian"]["velocity"][0]),
        ee_angular_speed=float(data["cartesian"]["velocity"][1]),
    )


def _payload_urdf_text(payload: str, payload_kg: float | None) -> str:
    path = models_dir() / "payloads" / f"{payload}.urdf"
    if not path.exists():
        raise ValueError(f"unknown payload {payload!r}; known: {payload_names()}")
    text = path.read_text()
    if payload_kg is None:
        return text
    nominal = float(re.search(r'<mass value="([^"]+)"', text).group(1))
    scale = payload_kg / nominal
    # Same shape and density distribution, scaled mass: the inertia scales with the mass.
    text = re.sub(r'<mass value="[^"]+"', f'<mass value="{payload_kg:.10g}"', text)
    return re.sub(
        r'(i[xyz]{2})="([^"]+)"',
        lambda m: f'{m.group(1)}="{float(m.group(2)) * scale:.10g}"', text)


def _with_alpha(urdf_text: str, alpha: float) -> str:
    return re.sub(r'rgba="([^ ]+) ([^ ]+) ([^ ]+) [^"]+"', rf'rgba="\1 \2 \3 {alpha:g}"', urdf_text)


def add_panda(
    plant: MultibodyPlant,
    *,
    payload: str = NO_PAYLOAD,
    payload_kg: float | None = None,
    position_limits: bool = True,
    model_name_prefix: str = "",
    alpha: float | None = None,
    mismatch: "PlantMismatch | None" = None,
) -> ModelInstanceIndex:
    """Adds the Panda, welded at its base, and a payload welded to the flange.

    With `position_limits=False` the joints get no position limits, so a simulated plant
    shows a joint-range violation instead of hiding it behind a hard stop (SAP) or a
    spring (TAMSI). `alpha` overrides the visual opacity (a translucent "ghost").
    `mismatch`: a simulated plant that differs from the model (PlantMismatch).
    Returns the arm's model instance.
    """
    parser = Parser(plant=plant, model_name_prefix=model_name_prefix)
    parser.package_map().AddPackageXml(str(models_dir() / "package.xml"))
    scales = None if mismatch is None else mismatch.link_mass_scale
    if alpha is None and scales is None:
        (arm,) = parser.AddModels(str(urdf_path()))
    else:
        text = urdf_path().read_text()
        text = text if scales is None else _scaled_links(text, scales)
        text = text if alpha is None else _with_alpha(text, alpha)
        (arm,) = parser.AddModelsFromString(text, "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(BASE_FRAME, arm))
    if payload != NO_PAYLOAD:
        text = _payload_urdf_text(payload, payload_kg)
        (load,) = parser.AddModelsFromString(
            text if alpha is None else _with_alpha(text, alpha), "urdf")
        plant.WeldFrames(
            plant.GetFrameByName(FLANGE_FRAME, arm),
            plant.GetBodyByName(payload, load).body_frame())
    elif payload_kg:
        raise ValueError("payload_kg needs a payload variant")
    if mismatch is not None and mismatch.tool_kg > 0:
        # A small solid sphere: its inertia about its centre is negligible at the arm.
        tool = plant.AddRigidBody(f"{model_name_prefix}unknown_tool", arm,
                                  SpatialInertia.SolidSphereWithMass(mismatch.tool_kg, 0.01))
        plant.WeldFrames(plant.GetFrameByName(FLANGE_FRAME, arm), tool.body_frame(),
                         RigidTransform(np.asarray(mismatch.tool_at, float)))
    if not position_limits:
        for index in plant.GetJointIndices(arm):
            joint = plant.get_joint(index)
            if joint.num_positions() == 1:
                joint.set_position_limits([-np.inf], [np.inf])
    return arm


def make_panda_plant(
    *,
    payload: str = NO_PAYLOAD,
    payload_kg: float | None = None,
    time_step: float = 0.0,
    mismatch: "PlantMismatch | None" = None,
) -> MultibodyPlant:
    """A finalized plant holding only the Panda: a controller's internal model (or, with
    `mismatch`, a simulated plant that differs from it)."""
    plant = MultibodyPlant(time_step=time_step)
    add_panda(plant, payload=payload, payload_kg=payload_kg, mismatch=mismatch)
    plant.Finalize()
    return plant


@dataclass(frozen=True)
class PlantMismatch:
    """How a simulated plant differs from the controller's model beyond its payload: a
    point mass `tool_kg` [kg] welded at `tool_at` [m] in the flange frame (an unknown tool),
    and `link_mass_scale` multiplying link k's mass and rotational inertia (k = 1..7)."""

    tool_kg: float = 0.0
    tool_at: tuple[float, float, float] = (0.0, 0.0, 0.1)
    link_mass_scale: tuple[float, ...] | None = None

    @staticmethod
    def of(robot) -> "PlantMismatch | None":
        """From a scenario's `robot:` (erg_drake.schema.RobotConfig); None: none."""
        scale = None if robot.link_mass_scale is None else tuple(map(float, robot.link_mass_scale))
        if not robot.tool_kg and (scale is None or all(x == 1.0 for x in scale)):
            return None
        return PlantMismatch(tool_kg=float(robot.tool_kg),
                             tool_at=tuple(map(float, robot.tool_at)), link_mass_scale=scale)


def _scaled_links(urdf_text: str, scales) -> str:
    """The arm's URDF with link k's mass and inertia multiplied by scales[k − 1]."""
    parts = re.split(r'(<link name="panda_link(\d+)")', urdf_text)
    out = [parts[0]]
    for i in range(1, len(parts), 3):
        head, k, body = parts[i], int(parts[i + 1]), parts[i + 2]
        if 1 <= k <= len(scales):
            f = float(scales[k - 1])
            end = body.find("</inertial>")
            inertial = re.sub(r'<mass value="([^"]+)"',
                              lambda m: f'<mass value="{float(m.group(1)) * f:.10g}"', body[:end])
            inertial = re.sub(r'(i[xyz]{2})="([^"]+)"',
                              lambda m: f'{m.group(1)}="{float(m.group(2)) * f:.10g}"', inertial)
            body = inertial + body[end:]
        out += [head, body]
    return "".join(out)


def urdf_path() -> Path:
    return models_dir() / "panda_arm.urdf"
