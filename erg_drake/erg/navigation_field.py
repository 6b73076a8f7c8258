"""Navigation field ρ(q_v, q_r) of the trajectory-based ERG (seed 000 eqs. 13–30).

All functions take numpy arrays: q_v, q_r (n,), the body's points P (P, 3) and their
translational Jacobians J (P, 3, n) at q_v, the robot's `Body` (capsules between points,
erg_drake.model.body), and obstacle rows as in erg_drake.obstacles.geometry.ObstacleSet.
Seed 000's link i is the segment between joint origins i and i + 1; a body's capsule k joins
points a[k] and b[k] with radius r[k] (the paper's chain is the body whose capsules are
those segments, radius 0). Footnotes 2–3 interpolate the end points' pseudo-inverses along
the capsule, (1 − λ) J_a† + λ J_b†.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from erg_drake.model.body import Body
from erg_drake.obstacles.geometry import closest_point_on_segment, closest_points_segments

# Singular values below this (relative) are treated as zero in J†: the joint-1 and
# joint-2 origins of the Panda lie on the joint-1 axis, so their Jacobians are exactly 0.
PINV_RCOND = 1e-10


@dataclass(frozen=True)
class NavigationFieldParams:
    eta: float
    delta_q: float
    zeta_q: float
    q_min: np.ndarray
    q_max: np.ndarray
    eta_w: float
    delta_w: float
    zeta_w: float
    eta_s: float
    delta_s: float
    zeta_s: float
    eta_c: float
    delta_c: float
    zeta_c: float


def attraction(q_v, q_r, eta):
    """ρ_att = (q_r − q_v) / max(‖q_r − q_v‖, η) (eq. 14); ‖ρ_att‖ <= 1."""
    e = q_r - q_v
    return e / max(np.linalg.norm(e), eta)


def joint_range_repulsion(q_v, q_min, q_max, delta, zeta):
    """ρ_q (eqs. 16–17): pushes each joint away from a limit closer than ζ; 1 at δ."""
    lower = np.maximum((zeta - np.abs(q_v - q_min)) / (zeta - delta), 0.0)
    upper = np.maximum((zeta - np.abs(q_v - q_max)) / (zeta - delta), 0.0)
    return lower - upper


def _unit_in_joint_space(J_pinv, v, eta):
    """J† v / max(‖J† v‖, η) (eqs. 20, 24, 28), over leading axes."""
    w = np.einsum("...ij,...j->...i", J_pinv, v)
    return w / np.maximum(np.linalg.norm(w, axis=-1), eta)[..., None]


def _amplitude(distance, delta, zeta):
    """max((ζ − distance) / (ζ − δ), 0) (eqs. 21, 25, 29)."""
    return np.maximum((zeta - distance) / (zeta - delta), 0.0)


def wall_repulsion(P, J_pinv, body: Body, walls, eta_w, delta_w, zeta_w):
    """ρ_w (eqs. 19–22) over the body's points; the clearance of a point is d − c·p − r (r
    the largest radius of its capsules). A point fixed to the base (the paper's first joint
    origin, eq. 22) has J = 0 and adds nothing."""
    if len(walls) == 0:
        return np.zeros(J_pinv.shape[1])
    c, d = walls[:, :3], walls[:, 3]
    clearance = d[None, :] - P @ c.T - body.point_radii[:, None]              # (P, Nw)
    v = np.broadcast_to(-c[None, :, :], (P.shape[0], len(walls), 3))
    unit = _unit_in_joint_space(J_pinv[:, None], v, eta_w)                    # (P, Nw, n)
    return np.einsum("iw,iwk->k", _amplitude(clearance, delta_w, zeta_w), unit)


def _interpolated_pinv(J_pinv, body: Body, lam):
    """(1 − λ) J_a† + λ J_b† for capsule k (footnotes 2–3): lam (C, N) -> (C, N, n, 3)."""
    return ((1 - lam)[..., None, None] * J_pinv[body.capsule_a][:, None]
            + lam[..., None, None] * J_pinv[body.capsule_b][:, None])


def sphere_repulsion(P, J_pinv, body: Body, spheres, eta_s, delta_s, zeta_s):
    """ρ_s (eqs. 23–26) with the closest points of Appendix A."""
    if len(spheres) == 0:
        return np.zeros(J_pinv.shape[1])
    A, B = body.capsule_ends(P)
    centers, r_obs = spheres[:, :3], spheres[:, 3]
    lam, p = closest_point_on_segment(A[:, None], B[:, None], centers[None])   # (C, Ns)
    v = p - centers[None]
    distance = np.linalg.norm(v, axis=-1) - r_obs[None] - body.radii[:, None]
    unit = _unit_in_joint_space(_interpolated_pinv(J_pinv, body, lam), v, eta_s)
    return np.einsum("ij,ijk->k", _amplitude(distance, delta_s, zeta_s), unit)


def cylinder_repulsion(P, J_pinv, body: Body, cylinders, eta_c, delta_c, zeta_c):
    """ρ_c (eqs. 27–30) with the closest points of Appendix B."""
    if len(cylinders) == 0:
        return np.zeros(J_pinv.shape[1])
    A, B = body.capsule_ends(P)
    lam, _, p, t = closest_points_segments(
        A[:, None], B[:, None], cylinders[None, :, 0:3], cylinders[None, :, 3:6])
    v = p - t
    distance = np.linalg.norm(v, axis=-1) - cylinders[None, :, 6] - body.radii[:, None]
    unit = _unit_in_joint_space(_interpolated_pinv(J_pinv, body, lam), v, eta_c)
    return np.einsum("ij,ijk->k", _amplitude(distance, delta_c, zeta_c), unit)


def navigation_field(q_v, q_r, P, J, body: Body, obstacles, params: NavigationFieldParams):
    """ρ = ρ_att + ρ_q + ρ_w + ρ_s + ρ_c (eqs. 13, 15) and its parts, by name."""
    J_pinv = np.linalg.pinv(J, rcond=PINV_RCOND)  # (P, n, 3)
    parts = {
        "attraction": attraction(q_v, q_r, params.eta),
        "joint_range": joint_range_repulsion(q_v, params.q_min, params.q_max,
                                             params.delta_q, params.zeta_q),
        "wall": wall_repulsion(P, J_pinv, body, obstacles.walls,
                               params.eta_w, params.delta_w, params.zeta_w),
        "sphere": sphere_repulsion(P, J_pinv, body, obstacles.spheres,
                                   params.eta_s, params.delta_s, params.zeta_s),
        "cylinder": cylinder_repulsion(P, J_pinv, body, obstacles.cylinders,
                                       params.eta_c, params.delta_c, params.zeta_c),
    }
    return sum(parts.values()), parts
