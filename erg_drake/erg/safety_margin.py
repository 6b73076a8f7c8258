"""Dynamic safety margin Δ of the trajectory-based ERG (Merckaert et al. eqs. 33–43).

Each margin is the smallest distance to its constraint over the predicted samples
(erg_drake.erg.predictor.Prediction); the DSM is the smallest κ-scaled margin, and
Δ = max(min(Δ_T, Δ_V), 0) (eq. 43). Robot links are capsules of radius r (r = 0: the
paper's segments).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numba import njit

from erg_drake.kernels import COMPILED, ORACLE
from erg_drake.model.body import Body
from erg_drake.obstacles.geometry import (
    cylinder_distances, min_capsule_distances, nan_min, sphere_distances,
    wall_clearance)

TERMS = ("torque", "joint_range", "joint_speed", "ee_speed", "wall", "sphere", "cylinder",
         "terminal_energy", "human")
"""The DSM's terms; `human` is the people's reachable sets (erg_drake.erg.human_safety),
+inf unless a person is present and erg.human_safety.mode is ssm or pfl."""


@dataclass(frozen=True)
class SafetyMarginParams:
    """κ per term (already multiplied by any common scale), limits, and enabled terms."""

    kappa: dict            # term name -> κ
    enabled: dict          # term name -> bool
    e_term: float          # [J]
    tau_max: np.ndarray    # [N·m], τ_min = −τ_max
    q_min: np.ndarray      # [rad]
    q_max: np.ndarray
    qd_max: np.ndarray     # [rad/s], q̇_min = −q̇_max
    ee_linear_speed: float   # [m/s]
    ee_angular_speed: float  # [rad/s]
    body: Body             # the robot's capsules (erg_drake.model.body)
    # Subtracted from the wall, sphere and cylinder clearances [m] (robustness margins).
    obstacle_margins: tuple

    @staticmethod
    def from_config(config, limits, body: Body) -> "SafetyMarginParams":
        """From a scenario's `erg:` block (erg_drake.schema.ErgConfig), the arm's limits and
        the body kept off obstacles: κ × kappa_scale, the enabled terms, the limits
        tightened by dsm_tightening and, with dsm_static_margins, shrunk by δ."""
        e = config
        tight, static = e.dsm_tightening, e.dsm_static_margins
        kappa = {
            "torque": e.kappa_tau, "joint_range": e.kappa_q, "joint_speed": e.kappa_qd,
            "ee_speed": e.kappa_ee, "wall": e.kappa_w, "sphere": e.kappa_s,
            "cylinder": e.kappa_c, "terminal_energy": e.kappa_e, "human": e.human_safety.kappa,
        }
        return SafetyMarginParams(
            kappa={k: v * e.kappa_scale for k, v in kappa.items()},
            enabled={t: bool(getattr(e.terms, t)) for t in TERMS},
            e_term=e.e_term, tau_max=limits.tau_max * (1 - tight),
            q_min=limits.q_min + (e.delta_q if static else 0.0),
            q_max=limits.q_max - (e.delta_q if static else 0.0),
            qd_max=limits.qd_max * (1 - tight),
            ee_linear_speed=limits.ee_linear_speed * (1 - tight),
            ee_angular_speed=limits.ee_angular_speed * (1 - tight),
            body=body,
            obstacle_margins=(e.delta_w, e.delta_s, e.delta_c) if static else (0.0, 0.0, 0.0))

    @functools.cached_property
    def enabled_mask(self) -> np.ndarray:
        """enabled, in TERMS order."""
        return np.array([bool(self.enabled[t]) for t in TERMS])

    @functools.cached_property
    def kappa_vector(self) -> np.ndarray:
        """κ of the enabled terms, in TERMS order (the others are not used)."""
        return np.array([float(self.kappa[t]) if self.enabled[t] else 0.0 for t in TERMS])

    def scaled(self, raw) -> np.ndarray:
        """κ·raw per term, +inf where disabled."""
        out = np.full(len(TERMS), np.inf)
        mask = self.enabled_mask
        out[mask] = self.kappa_vector[mask] * np.asarray(raw, float)[mask]
        return out


def torque_margin(tau, tau_max):
    """Δ^τ (eq. 34): min over samples and joints of τ − τ_min and τ_max − τ."""
    return float(np.min(tau_max - np.abs(tau)))


def joint_range_margin(q, q_min, q_max):
    """Δ^q (eq. 35). Joint 7 included (the authors' code skips it)."""
    return float(np.min(np.minimum(q - q_min, q_max - q)))


def joint_speed_margin(v, qd_max):
    """Δ^q̇ (eq. 36)."""
    return float(np.min(qd_max - np.abs(v)))


def ee_speed_margin(ee_speed, linear_max, angular_max):
    """Δ^ẋe (eq. 37) on the norms of the EE linear and angular velocity (Franka's limits)."""
    return float(np.min(np.minimum(linear_max - ee_speed[:, 0], angular_max - ee_speed[:, 1])))


def wall_margin(points, walls, body: Body):
    """Δ^w (eq. 38) with the signed clearance d − c·p − r (the print has |d − c·p|).

    The farthest point of a capsule beyond a plane is at one of its end points.
    """
    if len(walls) == 0:
        return np.inf
    return float(np.min(wall_clearance(points, walls, body.point_radii)))


def sphere_margin(points, spheres, body: Body):
    """Δ^s (eq. 39): ‖p_ij − c_j‖ − r_j − r_i over samples, capsules, spheres."""
    if len(spheres) == 0:
        return np.inf
    return float(np.min(sphere_distances(points, spheres, body)))


def cylinder_margin(points, cylinders, body: Body):
    """Δ^c (eq. 40): ‖p_ij − t_ij‖ − r_j − r_i over samples, capsules, cylinders."""
    if len(cylinders) == 0:
        return np.inf
    return float(np.min(cylinder_distances(points, cylinders, body)))


def terminal_energy_margin(energy_terminal, e_term):
    """E_term − V(q̂_T, q̂̇_T, q_v) (eqs. 41–42)."""
    return float(e_term - energy_terminal)


def raw_margins(prediction, obstacles, params: SafetyMarginParams, terminal_index: int = -1,
                implementation: str = COMPILED) -> np.ndarray:
    """Every margin of TERMS, unscaled, for one prediction (+inf where nothing constrains).

    The terminal energy is taken at sample `terminal_index` (the horizon T, eq. 41).
    Compiled (erg_drake.kernels): one pass (`_raw_margins`); the oracle,
    `raw_margins_oracle`, calls the per-term functions above.
    """
    if implementation == ORACLE:
        return raw_margins_oracle(prediction, obstacles, params, terminal_index)
    return _margins(prediction, obstacles, params, terminal_index)[1]


def _margins(prediction, obstacles, params: SafetyMarginParams, terminal_index: int = -1):
    """(κ-scaled terms, raw margins) in one compiled call."""
    body = params.body
    raw, scaled = np.empty(len(TERMS)), np.empty(len(TERMS))
    d_w, d_s, d_c = params.obstacle_margins
    _raw_margins(prediction.tau, prediction.q, prediction.v, prediction.ee_speed,
                 prediction.energy, prediction.points, int(terminal_index), params.tau_max,
                 params.q_min, params.q_max, params.qd_max, float(params.ee_linear_speed),
                 float(params.ee_angular_speed), float(params.e_term), body.point_radii,
                 body.capsule_a, body.capsule_b, body.radii, obstacles.walls, obstacles.spheres,
                 obstacles.cylinders, float(d_w), float(d_s), float(d_c), params.kappa_vector,
                 params.enabled_mask, raw, scaled)
    return scaled, raw


def raw_margins_oracle(prediction, obstacles, params: SafetyMarginParams,
                          terminal_index: int = -1) -> np.ndarray:
    """`raw_margins` from the per-term functions (eqs. 34–41), in numpy."""
    body = params.body
    d_w, d_s, d_c = params.obstacle_margins
    return np.array([
        torque_margin(prediction.tau, params.tau_max),
        joint_range_margin(prediction.q, params.q_min, params.q_max),
        joint_speed_margin(prediction.v, params.qd_max),
        ee_speed_margin(prediction.ee_speed, params.ee_linear_speed, params.ee_angular_speed),
        wall_margin(prediction.points, obstacles.walls, body) - d_w,
        sphere_margin(prediction.points, obstacles.spheres, body) - d_s,
        cylinder_margin(prediction.points, obstacles.cylinders, body) - d_c,
        terminal_energy_margin(prediction.energy[terminal_index], params.e_term),
        np.inf,  # human: erg_drake.erg.human_safety (GovernorCore fills it in)
    ])


@njit(cache=True)
def _joint_terms(TAU, Q, V, k, tau_max, q_min, q_max, qd_max, torque, joint_range,
                 joint_speed):
    """Eqs. 34-36 at sample k, folded into the running minima given."""
    for i in range(Q.shape[1]):
        torque = nan_min(torque, tau_max[i] - abs(TAU[k, i]))
        joint_range = nan_min(nan_min(joint_range, Q[k, i] - q_min[i]), q_max[i] - Q[k, i])
        joint_speed = nan_min(joint_speed, qd_max[i] - abs(V[k, i]))
    return torque, joint_range, joint_speed


@njit(cache=True)
def _wall_term(P, k, walls, point_radii, wall):
    """Eq. 38's clearance (n·p <= d less the point's radius) at sample k, folded into wall."""
    for p in range(P.shape[1]):
        for w in range(walls.shape[0]):
            clearance = (walls[w, 3] - (P[k, p, 0] * walls[w, 0] + P[k, p, 1] * walls[w, 1]
                                        + P[k, p, 2] * walls[w, 2]) - point_radii[p])
            wall = nan_min(wall, clearance)
    return wall


@njit(cache=True)
def _raw_margins(TAU, Q, V, EE, E, P, terminal_index, tau_max, q_min, q_max, qd_max,
                 linear_max, angular_max, e_term, point_radii, capsule_a, capsule_b, radii,
                 walls, spheres, cylinders, d_w, d_s, d_c, kappa, enabled, out, scaled):
    """raw_margins_oracle's terms in one pass over the samples (out: (len(TERMS),)), and
    scaled: κ·out where enabled, else +inf."""
    S = Q.shape[0]
    torque = joint_range = joint_speed = ee = wall = np.inf
    for k in range(S):  # nan_min: a NaN sample gives NaN, as numpy's min does
        torque, joint_range, joint_speed = _joint_terms(
            TAU, Q, V, k, tau_max, q_min, q_max, qd_max, torque, joint_range, joint_speed)
        ee = nan_min(nan_min(ee, linear_max - EE[k, 0]), angular_max - EE[k, 1])
        wall = _wall_term(P, k, walls, point_radii, wall)
    sphere, cylinder = min_capsule_distances(P, capsule_a, capsule_b, radii, spheres, cylinders)
    out[0] = torque
    out[1] = joint_range
    out[2] = joint_speed
    out[3] = ee
    out[4] = wall - d_w
    out[5] = sphere - d_s
    out[6] = cylinder - d_c
    out[7] = e_term - E[terminal_index]
    out[8] = np.inf
    for t in range(out.shape[0]):
        scaled[t] = kappa[t] * out[t] if enabled[t] else np.inf


def dynamic_safety_margin(prediction, obstacles, params: SafetyMarginParams,
                          implementation: str = COMPILED):
    """Δ (eq. 43), the κ-scaled terms (+inf when disabled) and the raw margins."""
    if implementation == ORACLE:
        raw = raw_margins_oracle(prediction, obstacles, params)
        scaled = params.scaled(raw)
    else:
        scaled, raw = _margins(prediction, obstacles, params)
    delta = max(float(np.min(scaled)), 0.0)
    return delta, scaled, raw


def all_enabled_margins_nonnegative(raw, params: SafetyMarginParams) -> bool:
    return all(m >= 0 for name, m in zip(TERMS, raw) if params.enabled[name])
