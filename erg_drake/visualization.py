"""Meshcat drawing: obstacles, the ghost robot for q_v, and the recording to HTML."""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Box, Capsule, Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix

from erg_drake.geometry import ObstacleSet

WALL_RGBA = Rgba(0.9, 0.35, 0.2, 0.25)
OBSTACLE_RGBA = Rgba(0.85, 0.2, 0.2, 0.6)
GHOST_ALPHA = 0.3
# Walls are half-spaces; they are drawn as slabs of this size [m] centred nearest the base.
WALL_SIZE = 2.0
WALL_THICKNESS = 0.01


def rotation_z_to(direction) -> RotationMatrix:
    """A rotation whose z axis points along `direction`."""
    d = np.asarray(direction, float)
    return RotationMatrix.MakeFromOneVector(d / np.linalg.norm(d), 2)


def draw_obstacles(meshcat: Meshcat, obstacles: ObstacleSet, prefix: str = "obstacles") -> None:
    """Adds the static walls (translucent slabs), spheres and cylinders to the scene."""
    for i, (*c, d) in enumerate(obstacles.walls):
        c = np.asarray(c)
        path = f"{prefix}/wall_{i}"
        meshcat.SetObject(path, Box(WALL_SIZE, WALL_SIZE, WALL_THICKNESS), WALL_RGBA)
        # The slab's near face lies on the plane c·p = d.
        centre = c * (d + WALL_THICKNESS / 2)
        meshcat.SetTransform(path, RigidTransform(rotation_z_to(c), centre))
    for i, (*center, radius) in enumerate(obstacles.spheres):
        path = f"{prefix}/sphere_{i}"
        meshcat.SetObject(path, Sphere(radius), OBSTACLE_RGBA)
        meshcat.SetTransform(path, RigidTransform(np.asarray(center)))
    for i, row in enumerate(obstacles.cylinders):
        p0, p1, radius = row[:3], row[3:6], row[6]
        path = f"{prefix}/cylinder_{i}"
        axis = p1 - p0
        length = float(np.linalg.norm(axis))
        meshcat.SetObject(path, Capsule(radius, length), OBSTACLE_RGBA)
        rotation = rotation_z_to(axis) if length > 1e-9 else RotationMatrix()
        meshcat.SetTransform(path, RigidTransform(rotation, (p0 + p1) / 2))


def set_default_camera(meshcat: Meshcat) -> None:
    """Looks at the Panda's workspace from the front left."""
    meshcat.SetCameraPose(camera_in_world=[1.4, -1.2, 0.9], target_in_world=[0.3, 0.0, 0.45])
