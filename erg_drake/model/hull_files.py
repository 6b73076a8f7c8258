"""Franka's collision hull files (models/hulls/*.obj) read as numbers: the judge's robot
volume (erg_drake.judge.hulls) and the fixed base every scenario's world must leave room for."""

from __future__ import annotations

import functools

import numpy as np

from erg_drake.resources import models_dir

BASE_HULL = "link0"  # panda_link0, welded to the world at the origin (model.robot.BASE_FRAME)


def read_obj(path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) and triangles (F, 3) of a Wavefront OBJ file (v and f lines)."""
    vertices, faces = [], []
    for line in open(path, encoding="utf-8"):
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            vertices.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            faces.append([int(p.split("/")[0]) - 1 for p in parts[1:4]])
    return np.array(vertices, float), np.array(faces, dtype=np.int64).reshape(-1, 3)


@functools.cache
def base_hull() -> tuple[np.ndarray, np.ndarray]:
    """The fixed base's hull in the world: vertices (V, 3) and its faces' planes (F, 4),
    rows [n, d] with n·x + d <= 0 inside (scipy's ConvexHull equations)."""
    from scipy.spatial import ConvexHull

    vertices, _ = read_obj(models_dir() / "hulls" / f"{BASE_HULL}.obj")
    return vertices, ConvexHull(vertices).equations


def depth_in_base(points) -> np.ndarray:
    """How deep [m] each point (..., 3) lies inside the base's hull (<= 0: outside; the
    largest face-plane distance, exact inside a convex hull)."""
    _, planes = base_hull()
    return -np.max(np.asarray(points, float) @ planes[:, :3].T + planes[:, 3], axis=-1)
