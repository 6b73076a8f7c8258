"""The robot's real volume for the judge: Franka's collision hulls, on pydrake's kinematics.

The hulls (models/hulls/, Franka's own convex collision meshes of every link; the payload
variants' volumes) are what a claim of safety is judged on — not the capsules the
controller keeps off obstacles (erg_drake.model.body), and not the controller's compiled
kinematics: vertex positions, velocities and Jacobians come from pydrake's
`MultibodyPlant`.

Clearances are measured at the hull vertices. A hull is convex, so the smallest clearance
to a wall (a half-space) is at a vertex and is exact. Against a sphere or capsule of
radius ρ, a primitive can cut into a face between vertices; the depth it reaches without
covering a vertex is at most R²/(2ρ) for a face of circumradius R (`face_miss_bound`), which
the judge reports beside its figures.

Payload volumes: `flange_mass_2p5kg` is the model's solid cylinder (r 0.04 m, 0..0.06 m
along the flange's z), its rim circles sampled every 5.6°; `franka_hand_0p7kg` is the hand
hull and both finger hulls at the closed and the fully open position (by convexity every
opening in between lies inside their hull).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numba import njit
from pydrake.math import RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from erg_drake.model.robot import FLANGE_FRAME, NO_PAYLOAD
from erg_drake.model.body import FIXED_FRAMES
from erg_drake.model.hull_files import read_obj
from erg_drake.resources import models_dir

ARM_HULLS = tuple(f"link{i}" for i in range(8))
HAND_ROTATION = RotationMatrix.MakeZRotation(-np.pi / 4)  # panda_hand in panda_link8
FINGER_ORIGIN = np.array([0.0, 0.0, 0.0584])              # finger joints in panda_hand [m]
FINGER_OPENINGS = (0.0, 0.04)                               # [m] per finger
FLANGE_MASS_RADIUS, FLANGE_MASS_LENGTH = 0.04, 0.06         # [m], models/generate_panda_urdf.py
RIM_POINTS = 64


@dataclass(frozen=True)
class HullSet:
    """Hull vertices grouped by the frame they are fixed in.

    frames (G,): frame names; vertices: G arrays (V_g, 3) in those frames [m]; regions (G,):
    the robot region of each group (link3, hand, payload, ...); face_radius (G,): the largest
    circumradius of a group's faces [m] (for `face_miss_bound`).
    """

    frames: tuple[str, ...]
    vertices: tuple[np.ndarray, ...]
    regions: tuple[str, ...]
    face_radius: tuple[float, ...]

    @functools.cached_property
    def region_of_vertex(self) -> np.ndarray:
        """(V,) index into `regions` of every vertex, in the stacked order."""
        return np.concatenate([np.full(len(v), g) for g, v in enumerate(self.vertices)])

    @property
    def num_vertices(self) -> int:
        return sum(len(v) for v in self.vertices)


def _circumradius(vertices, faces) -> float:
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    ab, ac = b - a, c - a
    cross = np.cross(ab, ac)
    denom = 2 * np.sum(cross * cross, axis=1)
    ok = denom > 1e-18
    num = np.cross(np.sum(ab * ab, axis=1)[:, None] * ac - np.sum(ac * ac, axis=1)[:, None] * ab,
                   cross)
    radius = np.linalg.norm(num[ok], axis=1) / denom[ok]
    return float(np.max(radius)) if radius.size else 0.0


@functools.cache
def robot_hulls(payload: str = NO_PAYLOAD) -> HullSet:
    """The arm's hulls (panda_link0..7) and the volume of `payload`'s variant."""
    folder = models_dir() / "hulls"
    frames, vertices, regions, radius = [], [], [], []
    for name in ARM_HULLS:
        v, f = read_obj(folder / f"{name}.obj")
        frames.append(f"panda_{name}")
        vertices.append(v)
        regions.append(name)
        radius.append(_circumradius(v, f))
    if payload == "franka_hand_0p7kg":
        R = HAND_ROTATION.matrix()
        v, f = read_obj(folder / "hand.obj")
        frames.append(FLANGE_FRAME)
        vertices.append(v @ R.T)
        regions.append("hand")
        radius.append(_circumradius(v, f))
        finger, finger_faces = read_obj(folder / "finger.obj")
        flip = RotationMatrix.MakeZRotation(np.pi).matrix()  # the right finger's mesh
        points = []
        for d in FINGER_OPENINGS:
            points.append(finger + FINGER_ORIGIN + [0.0, d, 0.0])
            points.append(finger @ flip.T + FINGER_ORIGIN - [0.0, d, 0.0])
        frames.append(FLANGE_FRAME)
        vertices.append(np.concatenate(points) @ R.T)
        regions.append("fingers")
        radius.append(_circumradius(finger, finger_faces))
    elif payload == "flange_mass_2p5kg":
        angle = np.linspace(0.0, 2 * np.pi, RIM_POINTS, endpoint=False)
        rim = np.stack([FLANGE_MASS_RADIUS * np.cos(angle), FLANGE_MASS_RADIUS * np.sin(angle)], 1)
        frames.append(FLANGE_FRAME)
        vertices.append(np.concatenate([np.column_stack([rim, np.full(RIM_POINTS, z)])
                                        for z in (0.0, FLANGE_MASS_LENGTH)]))
        regions.append("payload")
        # The rim's chord: a sphere can cut between two rim points by at most this.
        radius.append(float(FLANGE_MASS_RADIUS * np.sin(np.pi / RIM_POINTS)))
    elif payload != NO_PAYLOAD:
        raise ValueError(f"no hull for payload {payload!r}")
    for v in vertices:
        v.setflags(write=False)
    return HullSet(tuple(frames), tuple(vertices), tuple(regions), tuple(radius))


@functools.cache
def moving_hulls(payload: str = NO_PAYLOAD) -> HullSet:
    """robot_hulls(payload) without the hulls fixed to the world (model.body.FIXED_FRAMES):
    what the judge measures, as the controller keeps only the moving part clear."""
    hulls = robot_hulls(payload)
    keep = [g for g, frame in enumerate(hulls.frames) if frame not in FIXED_FRAMES]
    return HullSet(*(tuple(field[g] for g in keep) for field in
                     (hulls.frames, hulls.vertices, hulls.regions, hulls.face_radius)))


def face_miss_bound(hulls: HullSet, primitive_radius: float) -> float:
    """How deep [m] a sphere or capsule of radius ρ can cut into a hull face without
    covering one of its vertices: R²/(2ρ) for the largest face circumradius R."""
    R = max(hulls.face_radius)
    return R * R / (2.0 * primitive_radius) if primitive_radius > 0 else np.inf


class HullKinematics:
    """Hull vertex positions, velocities and Jacobians of a plant, through pydrake."""

    def __init__(self, plant: MultibodyPlant, hulls: HullSet):
        self._plant = plant
        self._context = plant.CreateDefaultContext()  # scratch, overwritten on every call
        self._hulls = hulls
        self._frames = [plant.GetFrameByName(name) for name in hulls.frames]
        self._world = plant.world_frame()
        # For trajectory_positions: each hull's body and its vertices in that body's frame.
        self._bodies = [int(frame.body().index()) for frame in self._frames]
        in_body = []
        for frame, vertices in zip(self._frames, hulls.vertices):
            X_BF = frame.GetFixedPoseInBodyFrame()
            in_body.append(vertices @ X_BF.rotation().matrix().T + X_BF.translation())
        self._in_body = np.concatenate(in_body)
        self._link_of = np.repeat(np.arange(len(in_body)), [len(v) for v in in_body])

    @property
    def hulls(self) -> HullSet:
        return self._hulls

    def positions(self, q) -> np.ndarray:
        """Every vertex in the world frame at q: (V, 3) [m]."""
        self._plant.SetPositions(self._context, q)
        out = []
        for frame, vertices in zip(self._frames, self._hulls.vertices):
            X = frame.CalcPoseInWorld(self._context)
            out.append(vertices @ X.rotation().matrix().T + X.translation())
        return np.concatenate(out)

    def trajectory_positions(self, Q) -> np.ndarray:
        """(K, V, 3) along the configurations Q (K, n): `positions` at each, the link poses
        from pydrake per sample, the vertices moved per link for all samples at once."""
        plant, context = self._plant, self._context
        port = plant.get_body_poses_output_port()
        X = np.empty((len(Q), len(self._bodies), 3, 4))
        for k, q in enumerate(Q):
            plant.SetPositions(context, q)
            poses = port.Eval(context)
            for link, body in enumerate(self._bodies):
                X[k, link] = poses[body].GetAsMatrix34()
        out = np.empty((len(Q), self._hulls.num_vertices, 3))
        _move_vertices(X, self._in_body, self._link_of, out)
        return out

    def velocities_and_jacobians(self, q, v):
        """Vertex velocities (V, 3) [m/s] and translational Jacobians (V, 3, n) at (q, q̇)."""
        plant, context = self._plant, self._context
        plant.SetPositionsAndVelocities(context, np.concatenate([q, v]))
        velocities, jacobians = [], []
        for frame, vertices in zip(self._frames, self._hulls.vertices):
            X = frame.CalcPoseInWorld(context)
            J = plant.CalcJacobianSpatialVelocity(
                context, JacobianWrtVariable.kV, frame, np.zeros(3), self._world, self._world)
            offset = vertices @ X.rotation().matrix().T  # p − o, in the world frame
            J_w, J_v = J[:3], J[3:]
            # J_p = J_v,o − [p − o]× J_ω (the point's translational Jacobian).
            Jp = J_v[None] - np.cross(offset[:, :, None], J_w[None], axis=1)
            jacobians.append(Jp)
            velocities.append(Jp @ v)
        return np.concatenate(velocities), np.concatenate(jacobians)

    def mass_matrix(self, q) -> np.ndarray:
        self._plant.SetPositions(self._context, q)
        return self._plant.CalcMassMatrix(self._context)


@njit(cache=True)
def _move_vertices(X, vertices, link_of, out):
    """out[k, v] = X[k, link_of[v]] · [vertices[v]; 1] for poses X (K, L, 3, 4)."""
    for k in range(X.shape[0]):
        for v in range(vertices.shape[0]):
            T = X[k, link_of[v]]
            for i in range(3):
                out[k, v, i] = (T[i, 0] * vertices[v, 0] + T[i, 1] * vertices[v, 1]
                                + T[i, 2] * vertices[v, 2] + T[i, 3])


def effective_mass(J, M_inv, n) -> np.ndarray:
    """m_eff = (nᵀ J M⁻¹ Jᵀ n)⁻¹ [kg] of points with Jacobians J (..., 3, n) along n (..., 3)."""
    Jn = np.einsum("...i,...ij->...j", n, J)          # nᵀ J, (..., n)
    inverse = np.einsum("...i,ij,...j->...", Jn, M_inv, Jn)
    with np.errstate(divide="ignore"):
        return np.where(inverse > 1e-12, 1.0 / np.maximum(inverse, 1e-300), np.inf)
