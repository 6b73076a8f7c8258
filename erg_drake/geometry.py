"""Obstacle primitives and closest points between them and robot link segments.

Seed 000 Appendix A (sphere–segment, eqs. 44–47) and Appendix B (segment–segment, eqs.
48–52, Algorithms 1–2). The appendix's Algorithm 2 is exact except in its last branch
(both parameters outside [0, 1]), where it only tries the link's end points; the
functions here return the exact minimiser in every case (Ericson, *Real-Time Collision
Detection* §5.1.9), which gives the same points wherever the appendix is exact.
All functions broadcast over leading axes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_EPS = 1e-12


@dataclass(frozen=True)
class ObstacleSet:
    """The obstacles the governor sees at one instant, in the robot base frame [m].

    walls:     (Nw, 4) rows [c, d]: unit normal c into the forbidden side, c·p <= d allowed.
    spheres:   (Ns, 4) rows [center, radius].
    cylinders: (Nc, 7) rows [p0, p1, radius] (capsule-ended, as seed 000 eq. 8 measures).
    """

    walls: np.ndarray
    spheres: np.ndarray
    cylinders: np.ndarray

    def __post_init__(self):
        for name, width in (("walls", 4), ("spheres", 4), ("cylinders", 7)):
            array = np.array(getattr(self, name), dtype=float).reshape(-1, width)
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        norms = np.linalg.norm(self.walls[:, :3], axis=1)
        if np.any(norms < 1e-9):
            raise ValueError("a wall normal is zero")
        if not np.allclose(norms, 1.0):
            walls = self.walls / norms[:, None]
            walls.setflags(write=False)
            object.__setattr__(self, "walls", walls)

    @staticmethod
    def empty() -> "ObstacleSet":
        return ObstacleSet(np.zeros((0, 4)), np.zeros((0, 4)), np.zeros((0, 7)))

    @staticmethod
    def from_config(obstacles) -> "ObstacleSet":
        """From a scenario's `obstacles` block (erg_drake.scenario.Obstacles)."""
        return ObstacleSet(
            walls=[[*w.normal, w.offset] for w in obstacles.walls],
            spheres=[[*s.center, s.radius] for s in obstacles.spheres],
            cylinders=[[*c.p0, *c.p1, c.radius] for c in obstacles.cylinders],
        )

    @property
    def counts(self) -> tuple[int, int, int]:
        return len(self.walls), len(self.spheres), len(self.cylinders)

    def flat(self) -> np.ndarray:
        """All rows concatenated: walls, spheres, cylinders (for logging)."""
        return np.concatenate([self.walls.ravel(), self.spheres.ravel(), self.cylinders.ravel()])

    def is_finite(self) -> bool:
        return bool(np.all(np.isfinite(self.flat())))


def closest_point_on_segment(p0, p1, c):
    """λ in [0, 1] and point p0 + λ(p1 − p0) closest to c (seed 000 eqs. 44–47).

    A degenerate segment (p0 = p1, as where two Panda joint origins coincide) gives λ = 0.
    """
    a = p1 - p0
    aa = np.einsum("...i,...i", a, a)
    num = np.einsum("...i,...i", a, c - p0)
    lam = np.clip(np.where(aa > _EPS, num / np.where(aa > _EPS, aa, 1.0), 0.0), 0.0, 1.0)
    return lam, p0 + lam[..., None] * a


def closest_points_segments(p0, p1, q0, q1):
    """Closest points between segments [p0, p1] (link) and [q0, q1] (cylinder axis).

    Returns (λ, μ, p, t) with p = p0 + λ(p1 − p0), t = q0 + μ(q1 − q0), the exact
    minimiser of ‖p − t‖ (seed 000 eqs. 48–52). Parallel segments (Algorithm 1) and
    degenerate ones (points) are handled; for parallel overlapping segments any minimiser
    has the same distance and the same direction p − t.
    """
    d1 = p1 - p0  # a in the paper
    d2 = q1 - q0  # b in the paper
    r = p0 - q0
    a = np.einsum("...i,...i", d1, d1)
    e = np.einsum("...i,...i", d2, d2)
    f = np.einsum("...i,...i", d2, r)
    c = np.einsum("...i,...i", d1, r)
    b = np.einsum("...i,...i", d1, d2)
    a_ok, e_ok = a > _EPS, e > _EPS
    a_safe, e_safe = np.where(a_ok, a, 1.0), np.where(e_ok, e, 1.0)
    denom = a * e - b * b
    # General case: λ from the infinite-line solution (eq. 50), clamped; parallel: λ = 0.
    lam = np.where(denom > _EPS * np.maximum(a * e, _EPS),
                   np.clip((b * f - c * e) / np.where(denom > 0, denom, 1.0), 0.0, 1.0), 0.0)
    mu = (b * lam + f) / e_safe
    # μ outside [0, 1]: clamp it and recompute λ for the clamped μ.
    lam = np.where(mu < 0.0, np.clip(-c / a_safe, 0.0, 1.0),
                   np.where(mu > 1.0, np.clip((b - c) / a_safe, 0.0, 1.0), lam))
    mu = np.clip(mu, 0.0, 1.0)
    # Degenerate link (a point): project it onto the cylinder axis.
    lam = np.where(a_ok, lam, 0.0)
    mu = np.where(a_ok, mu, np.clip(f / e_safe, 0.0, 1.0))
    # Degenerate axis (a sphere): project it onto the link.
    lam = np.where(e_ok, lam, np.clip(-c / a_safe, 0.0, 1.0) * a_ok)
    mu = np.where(e_ok, mu, 0.0)
    p = p0 + lam[..., None] * d1
    t = q0 + mu[..., None] * d2
    return lam, mu, p, t


def wall_clearance(points, walls, radii=0.0):
    """Signed clearance d − c·p − r of points (..., 3) to walls (Nw, 4): (..., Nw).

    Seed 000 eq. 38 prints |d − c·p|; the constraint (6) needs the signed margin.
    """
    return walls[:, 3] - np.einsum("...i,wi->...w", points, walls[:, :3]) - np.asarray(radii)[..., None]
