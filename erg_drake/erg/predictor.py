"""Prediction of the pre-stabilized robot (seed 000 eqs. 31–32) for the dynamic safety margin.

From the measured (q, q̇) and a constant applied reference q_v, the PD+g closed loop is
rolled out with symplectic Euler:

    τ̂_k   = K_P (q_v − q̂_k) − K_D q̂̇_k + g(q̂_k)
    q̂̈_k   = M(q̂_k)⁻¹ (τ̂_k − C(q̂_k, q̂̇_k) q̂̇_k − g(q̂_k))
    q̂̇_k+1 = q̂̇_k + dt q̂̈_k
    q̂_k+1  = q̂_k + dt q̂̇_k+1

With a `controller_plant` other than `plant`, g in τ̂ comes from the controller's model and
M, C and g in q̂̈ from `plant`: the prediction of a plant the controller does not model
exactly (e.g. another payload), as used by the governor's payload hypotheses.

Two implementations return the same `Prediction`:

- `DrakePredictor`: one pydrake call per quantity per step (the reference);
- `FastPredictor`: the same recursion on a serial-chain model extracted from the same
  plant, compiled with numba (tested against the reference to 1e-9).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from pydrake.multibody.plant import MultibodyPlant

from erg_drake.model.chain import (
    ChainModel, chain_dynamics, chain_gravity, chain_kinematics, dynamics_workspace,
    points_and_ee_speed, solve_spd)
from erg_drake.model.body import Body
from erg_drake.model.robot import FLANGE_FRAME


@dataclass
class Prediction:
    """Predicted samples k = 0..N (k = 0 is the measured state).

    q, v, tau: (N+1, n); points: (N+1, P, 3) segment end points in the base frame;
    ee_speed: (N+1, 2) EE linear [m/s] and angular [rad/s] speed; energy: (N+1,) the
    Lyapunov function V(q̂_k, q̂̇_k, q_v) of seed 000 eq. 42 [J].
    """

    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    points: np.ndarray
    ee_speed: np.ndarray
    energy: np.ndarray

    @property
    def energy_terminal(self) -> float:
        """V at the end of the prediction (eq. 41) [J]."""
        return float(self.energy[-1])


class DrakePredictor:
    """Reference rollout: one pydrake call per quantity per prediction step."""

    def __init__(self, *, plant: MultibodyPlant, body: Body, kp, kd, ee_frame: str = FLANGE_FRAME,
                 controller_plant: MultibodyPlant | None = None):
        self._plant = plant
        self._context = plant.CreateDefaultContext()  # scratch, overwritten on every call
        self._controller = controller_plant
        if controller_plant is not None:
            self._controller_context = controller_plant.CreateDefaultContext()
        self._frames = [plant.GetFrameByName(name) for name in body.point_frames]
        self._offsets = body.point_offsets
        self._ee = plant.GetFrameByName(ee_frame)
        self._kp = np.asarray(kp, float)
        self._kd = np.asarray(kd, float)

    def rollout(self, q, v, q_v, dt: float, steps: int) -> Prediction:
        plant, context = self._plant, self._context
        world = plant.world_frame()
        n = self._kp.size
        Q = np.empty((steps + 1, n))
        V = np.empty((steps + 1, n))
        TAU = np.empty((steps + 1, n))
        P = np.empty((steps + 1, len(self._frames), 3))
        EE = np.empty((steps + 1, 2))
        E = np.empty(steps + 1)
        q, v = np.array(q, float), np.array(v, float)
        for k in range(steps + 1):
            plant.SetPositionsAndVelocities(context, np.concatenate([q, v]))
            g = -plant.CalcGravityGeneralizedForces(context)
            g_controller = g
            if self._controller is not None:
                self._controller.SetPositions(self._controller_context, q)
                g_controller = -self._controller.CalcGravityGeneralizedForces(self._controller_context)
            tau = self._kp * (q_v - q) - self._kd * v + g_controller
            Q[k], V[k], TAU[k] = q, v, tau
            for i, (frame, offset) in enumerate(zip(self._frames, self._offsets)):
                P[k, i] = frame.CalcPoseInWorld(context) @ offset
            twist = self._ee.CalcSpatialVelocityInWorld(context)
            EE[k] = np.linalg.norm(twist.translational()), np.linalg.norm(twist.rotational())
            M = plant.CalcMassMatrix(context)
            e = q_v - q
            E[k] = 0.5 * v @ M @ v + 0.5 * e @ (self._kp * e)
            if k == steps:
                break
            bias = plant.CalcBiasTerm(context)  # C(q, q̇) q̇
            qdd = np.linalg.solve(M, tau - bias - g)
            v = v + dt * qdd
            q = q + dt * v
        return Prediction(Q, V, TAU, P, EE, E)


@njit(cache=True)
def _rollout(R_pf, p_pf, mass, com, I_com, gravity, point_body, point_offset, ee_body,
             ee_offset, kp, kd, q0, v0, q_v, dt, steps, Q, V, TAU, P, EE, E,
             mismatch, c_mass, c_com, c_I_com):
    """The rollout; with `mismatch`, τ̂'s gravity term comes from the controller's model
    (c_mass, c_com, c_I_com: same kinematics, other inertias)."""
    n = q0.shape[0]
    R, o, M, h, g, z, c, Iw, ac, ws, wds, cm, cc, Ic = dynamics_workspace(n)
    g_c = np.empty(n)
    L = np.zeros((n, n))
    qdd = np.empty(n)
    rhs = np.empty(n)
    q = q0.copy()
    v = v0.copy()
    for k in range(steps + 1):
        chain_kinematics(R_pf, p_pf, q, R, o)
        chain_dynamics(mass, com, I_com, gravity, R, o, v, M, h, g, z, c, Iw, ac, ws, wds, cm, cc, Ic)
        if mismatch:
            chain_gravity(c_mass, c_com, gravity, R, o, g_c)
        else:
            g_c[:] = g
        for i in range(n):
            TAU[k, i] = kp[i] * (q_v[i] - q[i]) - kd[i] * v[i] + g_c[i]
            Q[k, i] = q[i]
            V[k, i] = v[i]
        points_and_ee_speed(R, o, z, v, point_body, point_offset, ee_body, ee_offset, P[k], EE[k])
        energy = 0.0
        for i in range(n):
            e = q_v[i] - q[i]
            energy += 0.5 * kp[i] * e * e
            for j in range(n):
                energy += 0.5 * v[i] * M[i, j] * v[j]
        E[k] = energy
        if k == steps:
            break
        for i in range(n):
            rhs[i] = TAU[k, i] - h[i]
        solve_spd(M, rhs, L, qdd)
        for i in range(n):
            v[i] += dt * qdd[i]
            q[i] += dt * v[i]


class FastPredictor:
    """The same rollout as DrakePredictor on a ChainModel, compiled with numba."""

    def __init__(self, *, plant: MultibodyPlant, body: Body, kp, kd, ee_frame: str = FLANGE_FRAME,
                 controller_plant: MultibodyPlant | None = None):
        self._model = ChainModel.from_body(plant, body, ee_frame)
        self._kp = np.asarray(kp, float)
        self._kd = np.asarray(kd, float)
        self._controller = self._model
        if controller_plant is not None:
            self._controller = ChainModel.from_body(controller_plant, body, ee_frame)
            if not (np.allclose(self._controller.R_pf, self._model.R_pf, atol=1e-12)
                    and np.allclose(self._controller.p_pf, self._model.p_pf, atol=1e-12)):
                raise ValueError("controller_plant must have the plant's kinematics")
        self._mismatch = controller_plant is not None

    @property
    def model(self) -> ChainModel:
        return self._model

    def rollout(self, q, v, q_v, dt: float, steps: int) -> Prediction:
        m = self._model
        n = self._kp.size
        Q = np.empty((steps + 1, n))
        V = np.empty((steps + 1, n))
        TAU = np.empty((steps + 1, n))
        P = np.empty((steps + 1, len(m.point_body), 3))
        EE = np.empty((steps + 1, 2))
        E = np.empty(steps + 1)
        _rollout(m.R_pf, m.p_pf, m.mass, m.com, m.I_com, m.gravity, m.point_body,
                 m.point_offset, m.ee_body, m.ee_offset, self._kp, self._kd,
                 np.asarray(q, float), np.asarray(v, float), np.asarray(q_v, float),
                 float(dt), int(steps), Q, V, TAU, P, EE, E, self._mismatch,
                 self._controller.mass, self._controller.com, self._controller.I_com)
        return Prediction(Q, V, TAU, P, EE, E)


def make_predictor(kind: str, **kwargs):
    """'fast' (compiled chain model) or 'drake' (reference)."""
    if kind == "fast":
        return FastPredictor(**kwargs)
    if kind == "drake":
        return DrakePredictor(**kwargs)
    raise ValueError(f"unknown predictor {kind!r} (known: fast, drake)")
