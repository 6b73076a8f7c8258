"""Serial-chain kinematics and dynamics of the Panda, compiled with numba (one source for all).

`ChainModel.from_plant` extracts a fixed-base chain of revolute joints (joint frames,
composite link inertias, points of interest fixed in link frames) from a `MultibodyPlant`;
the kernels below compute on it, each tested against pydrake to 1e-9:

- `chain_kinematics`: world rotations and origins of the joint bodies;
- `chain_dynamics`: M(q) by the composite-rigid-body algorithm, C(q, q̇)q̇ + g(q) and g(q)
  by recursive Newton–Euler; `chain_gravity`: g(q) alone; `solve_spd`: Cholesky solve;
- `point_positions`, `points_and_ee_speed`: points and the flange's linear/angular speed;
- `trajectory_points`, `point_jacobians`, `kinetic_energy`: the same over numpy arrays.

The DSM rollout (erg_drake.erg.predictor), the IK (erg_drake.references.ik), the judge
(erg_drake.judge) and the scenario checks all use these, so that one implementation of
the robot's kinematics and dynamics is in force everywhere.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from erg_drake.model.robot import FLANGE_FRAME


@dataclass(frozen=True)
class ChainModel:
    """A fixed-base chain of revolute joints (about each joint frame's z), from a plant.

    For joint k: X_PF = (R_pf[k], p_pf[k]) the joint frame in its parent body's frame (the
    child body frame is the joint frame at q_k = 0). Body k carries the composite inertia
    of itself and everything welded to it: mass[k], com[k] and rotational inertia about the
    centre of mass I_com[k], in body k's frame. Point frames are given by their body and
    offset in that body.
    """

    R_pf: np.ndarray      # (n, 3, 3)
    p_pf: np.ndarray      # (n, 3)
    mass: np.ndarray      # (n,)
    com: np.ndarray       # (n, 3)
    I_com: np.ndarray     # (n, 3, 3)
    point_body: np.ndarray  # (P,) int: index of the joint body (-1: base)
    point_offset: np.ndarray  # (P, 3)
    ee_body: int
    ee_offset: np.ndarray  # (3,)
    gravity: np.ndarray    # (3,)

    @staticmethod
    def from_body(plant: MultibodyPlant, body, ee_frame: str = FLANGE_FRAME) -> "ChainModel":
        """The chain of `plant` with the points of an erg_drake.model.body.Body."""
        return ChainModel.from_plant(plant, body.point_frames, ee_frame, body.point_offsets)

    @staticmethod
    def from_plant(plant: MultibodyPlant, point_frames, ee_frame: str = FLANGE_FRAME,
                   point_offsets=None) -> "ChainModel":
        """The chain of `plant`; points at `point_offsets` [m] (default: the origins) in
        their `point_frames`."""
        context = plant.CreateDefaultContext()
        joints = [plant.get_joint(j) for j in plant.GetJointIndices()
                  if plant.get_joint(j).num_velocities() == 1]
        n = len(joints)
        if n != plant.num_velocities():
            raise ValueError("ChainModel needs a plant of 1-dof joints only")
        bodies = [j.child_body() for j in joints]
        body_index = {b.index(): k for k, b in enumerate(bodies)}
        R_pf = np.empty((n, 3, 3))
        p_pf = np.empty((n, 3))
        mass = np.empty(n)
        com = np.empty((n, 3))
        I_com = np.empty((n, 3, 3))
        for k, joint in enumerate(joints):
            if joint.type_name() != "revolute" or not np.allclose(joint.revolute_axis(), [0, 0, 1]):
                raise ValueError(f"joint {joint.name()} is not revolute about z")
            if joint.position_start() != k or (
                    k > 0 and joint.parent_body().index() != bodies[k - 1].index()):
                raise ValueError("ChainModel needs a serial chain")
            X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
            X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
            if not X_CM.IsExactlyIdentity():
                raise ValueError(f"joint {joint.name()}: child frame must be the body frame")
            if k > 0:
                R_pf[k], p_pf[k] = X_PF.rotation().matrix(), X_PF.translation()
            else:  # the base body is welded to the world
                X_WP = joint.parent_body().body_frame().CalcPoseInWorld(context)
                X = X_WP @ X_PF
                R_pf[k], p_pf[k] = X.rotation().matrix(), X.translation()
            welded = [b.index() for b in plant.GetBodiesWeldedTo(bodies[k])]
            M = plant.CalcSpatialInertia(context, bodies[k].body_frame(), welded)
            mass[k] = M.get_mass()
            com[k] = M.get_com()
            I_com[k] = M.Shift(M.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
            for b in welded:
                body_index.setdefault(b, k)

        def locate(frame, offset=np.zeros(3)):
            body = frame.body()
            k = body_index.get(body.index(), -1)
            X_WF0 = frame.CalcPoseInWorld(context)  # at q = 0 (default context)
            if k < 0:
                return -1, X_WF0 @ np.asarray(offset, float)
            X_WB0 = bodies[k].body_frame().CalcPoseInWorld(context)
            return k, (X_WB0.inverse() @ X_WF0) @ np.asarray(offset, float)

        plant.SetPositions(context, np.zeros(n))
        offsets = np.zeros((len(point_frames), 3)) if point_offsets is None else point_offsets
        located = [locate(plant.GetFrameByName(name), offset)
                   for name, offset in zip(point_frames, offsets)]
        ee_body, ee_offset = locate(plant.GetFrameByName(ee_frame))
        return ChainModel(
            R_pf=R_pf, p_pf=p_pf, mass=mass, com=com, I_com=I_com,
            point_body=np.array([k for k, _ in located], dtype=np.int64),
            point_offset=np.array([p for _, p in located]),
            ee_body=int(ee_body), ee_offset=np.asarray(ee_offset, float),
            gravity=plant.gravity_field().gravity_vector().copy())


# The per-step kernels of the rollouts may fuse multiply-adds (no other fast-math licence:
# NaN and inf keep their meaning); 12% of a DSM rollout, results within 1e-13.
ROLLOUT_FASTMATH = {"contract"}


@njit(cache=True, inline="always")
def cross3(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, fastmath=ROLLOUT_FASTMATH)
def chain_kinematics(R_pf, p_pf, q, R, o):
    """World rotations R[k] and origins o[k] of the joint bodies: X_k = X_k−1 X_PF,k Rz(q_k)."""
    n = q.shape[0]
    for k in range(n):
        c, s = np.cos(q[k]), np.sin(q[k])
        for i in range(3):
            if k == 0:
                f0, f1, f2 = R_pf[0, i, 0], R_pf[0, i, 1], R_pf[0, i, 2]
                o[0, i] = p_pf[0, i]
            else:
                f0 = f1 = f2 = 0.0
                oi = o[k - 1, i]
                for m in range(3):
                    rim = R[k - 1, i, m]
                    f0 += rim * R_pf[k, m, 0]
                    f1 += rim * R_pf[k, m, 1]
                    f2 += rim * R_pf[k, m, 2]
                    oi += rim * p_pf[k, m]
                o[k, i] = oi
            R[k, i, 0] = f0 * c + f1 * s
            R[k, i, 1] = -f0 * s + f1 * c
            R[k, i, 2] = f2


@njit(cache=True, fastmath=ROLLOUT_FASTMATH)
def chain_dynamics(mass, com, I_com, gravity, R, o, v, M, h, g, z, c, Iw, ac, ws, wds, cm, cc, Ic):
    """Mass matrix M, bias h = C(q,q̇)q̇ + g(q) and gravity g(q) from world kinematics.

    M by the composite-rigid-body algorithm, h and g by recursive Newton–Euler (q̈ = 0,
    gravity as a base acceleration), all in the world frame. The trailing arguments are
    workspaces.
    """
    n = v.shape[0]
    for k in range(n):
        for i in range(3):
            z[k, i] = R[k, i, 2]
            c[k, i] = o[k, i] + R[k, i, 0] * com[k, 0] + R[k, i, 1] * com[k, 1] + R[k, i, 2] * com[k, 2]
        # Iw = R I Rᵀ
        for i in range(3):
            for j in range(3):
                acc = 0.0
                for a in range(3):
                    ria = R[k, i, a]
                    for b in range(3):
                        acc += ria * I_com[k, a, b] * R[k, j, b]
                Iw[k, i, j] = acc
    # Composite bodies k..n−1: mass cm, centre cc, inertia Ic about cc.
    for k in range(n - 1, -1, -1):
        m = mass[k]
        if k == n - 1:
            cm[k] = m
            for i in range(3):
                cc[k, i] = c[k, i]
                for j in range(3):
                    Ic[k, i, j] = Iw[k, i, j]
            continue
        mt = m + cm[k + 1]
        cm[k] = mt
        for i in range(3):
            cc[k, i] = (m * c[k, i] + cm[k + 1] * cc[k + 1, i]) / mt
        r0, r1, r2 = c[k, 0] - cc[k, 0], c[k, 1] - cc[k, 1], c[k, 2] - cc[k, 2]
        s0, s1, s2 = cc[k + 1, 0] - cc[k, 0], cc[k + 1, 1] - cc[k, 1], cc[k + 1, 2] - cc[k, 2]
        rr = r0 * r0 + r1 * r1 + r2 * r2
        ss = s0 * s0 + s1 * s1 + s2 * s2
        r = (r0, r1, r2)
        sv = (s0, s1, s2)
        for i in range(3):
            for j in range(3):
                delta = 1.0 if i == j else 0.0
                Ic[k, i, j] = (Iw[k, i, j] + m * (rr * delta - r[i] * r[j])
                               + Ic[k + 1, i, j] + cm[k + 1] * (ss * delta - sv[i] * sv[j]))
    for j in range(n):
        # Wrench about o_j that gives subtree j a unit acceleration of joint j (at rest).
        zj0, zj1, zj2 = z[j, 0], z[j, 1], z[j, 2]
        d0, d1, d2 = cc[j, 0] - o[j, 0], cc[j, 1] - o[j, 1], cc[j, 2] - o[j, 2]
        a0, a1, a2 = cross3(zj0, zj1, zj2, d0, d1, d2)
        F0, F1, F2 = cm[j] * a0, cm[j] * a1, cm[j] * a2
        t0, t1, t2 = cross3(d0, d1, d2, F0, F1, F2)
        N0 = Ic[j, 0, 0] * zj0 + Ic[j, 0, 1] * zj1 + Ic[j, 0, 2] * zj2 + t0
        N1 = Ic[j, 1, 0] * zj0 + Ic[j, 1, 1] * zj1 + Ic[j, 1, 2] * zj2 + t1
        N2 = Ic[j, 2, 0] * zj0 + Ic[j, 2, 1] * zj1 + Ic[j, 2, 2] * zj2 + t2
        for i in range(j + 1):
            e0, e1, e2 = o[j, 0] - o[i, 0], o[j, 1] - o[i, 1], o[j, 2] - o[i, 2]
            u0, u1, u2 = cross3(e0, e1, e2, F0, F1, F2)
            value = z[i, 0] * (N0 + u0) + z[i, 1] * (N1 + u1) + z[i, 2] * (N2 + u2)
            M[i, j] = value
            M[j, i] = value
    # Forward pass (q̈ = 0): body velocities, accelerations of the centres of mass.
    w0 = w1 = w2 = 0.0
    wd0 = wd1 = wd2 = 0.0
    a0, a1, a2 = -gravity[0], -gravity[1], -gravity[2]
    for k in range(n):
        if k > 0:
            d0, d1, d2 = o[k, 0] - o[k - 1, 0], o[k, 1] - o[k - 1, 1], o[k, 2] - o[k - 1, 2]
            x0, x1, x2 = cross3(wd0, wd1, wd2, d0, d1, d2)
            y0, y1, y2 = cross3(w0, w1, w2, d0, d1, d2)
            u0, u1, u2 = cross3(w0, w1, w2, y0, y1, y2)
            a0, a1, a2 = a0 + x0 + u0, a1 + x1 + u1, a2 + x2 + u2
        vz0, vz1, vz2 = z[k, 0] * v[k], z[k, 1] * v[k], z[k, 2] * v[k]
        x0, x1, x2 = cross3(w0, w1, w2, vz0, vz1, vz2)
        wd0, wd1, wd2 = wd0 + x0, wd1 + x1, wd2 + x2
        w0, w1, w2 = w0 + vz0, w1 + vz1, w2 + vz2
        r0, r1, r2 = c[k, 0] - o[k, 0], c[k, 1] - o[k, 1], c[k, 2] - o[k, 2]
        x0, x1, x2 = cross3(wd0, wd1, wd2, r0, r1, r2)
        y0, y1, y2 = cross3(w0, w1, w2, r0, r1, r2)
        u0, u1, u2 = cross3(w0, w1, w2, y0, y1, y2)
        ac[k, 0], ac[k, 1], ac[k, 2] = a0 + x0 + u0, a1 + x1 + u1, a2 + x2 + u2
        ws[k, 0], ws[k, 1], ws[k, 2] = w0, w1, w2
        wds[k, 0], wds[k, 1], wds[k, 2] = wd0, wd1, wd2
    # Backward pass: forces and moments about each joint origin.
    f0 = f1 = f2 = 0.0
    n0 = n1 = n2 = 0.0
    fg0 = fg1 = fg2 = 0.0
    ng0 = ng1 = ng2 = 0.0
    for k in range(n - 1, -1, -1):
        if k < n - 1:
            d0, d1, d2 = o[k + 1, 0] - o[k, 0], o[k + 1, 1] - o[k, 1], o[k + 1, 2] - o[k, 2]
            x0, x1, x2 = cross3(d0, d1, d2, f0, f1, f2)
            n0, n1, n2 = n0 + x0, n1 + x1, n2 + x2
            x0, x1, x2 = cross3(d0, d1, d2, fg0, fg1, fg2)
            ng0, ng1, ng2 = ng0 + x0, ng1 + x1, ng2 + x2
        m = mass[k]
        r0, r1, r2 = c[k, 0] - o[k, 0], c[k, 1] - o[k, 1], c[k, 2] - o[k, 2]
        fk0, fk1, fk2 = m * ac[k, 0], m * ac[k, 1], m * ac[k, 2]
        w0, w1, w2 = ws[k, 0], ws[k, 1], ws[k, 2]
        Iw0 = Iw[k, 0, 0] * w0 + Iw[k, 0, 1] * w1 + Iw[k, 0, 2] * w2
        Iw1 = Iw[k, 1, 0] * w0 + Iw[k, 1, 1] * w1 + Iw[k, 1, 2] * w2
        Iw2 = Iw[k, 2, 0] * w0 + Iw[k, 2, 1] * w1 + Iw[k, 2, 2] * w2
        wd0, wd1, wd2 = wds[k, 0], wds[k, 1], wds[k, 2]
        x0, x1, x2 = cross3(w0, w1, w2, Iw0, Iw1, Iw2)
        y0, y1, y2 = cross3(r0, r1, r2, fk0, fk1, fk2)
        n0 += Iw[k, 0, 0] * wd0 + Iw[k, 0, 1] * wd1 + Iw[k, 0, 2] * wd2 + x0 + y0
        n1 += Iw[k, 1, 0] * wd0 + Iw[k, 1, 1] * wd1 + Iw[k, 1, 2] * wd2 + x1 + y1
        n2 += Iw[k, 2, 0] * wd0 + Iw[k, 2, 1] * wd1 + Iw[k, 2, 2] * wd2 + x2 + y2
        f0, f1, f2 = f0 + fk0, f1 + fk1, f2 + fk2
        gk0, gk1, gk2 = -m * gravity[0], -m * gravity[1], -m * gravity[2]
        x0, x1, x2 = cross3(r0, r1, r2, gk0, gk1, gk2)
        ng0, ng1, ng2 = ng0 + x0, ng1 + x1, ng2 + x2
        fg0, fg1, fg2 = fg0 + gk0, fg1 + gk1, fg2 + gk2
        h[k] = z[k, 0] * n0 + z[k, 1] * n1 + z[k, 2] * n2
        g[k] = z[k, 0] * ng0 + z[k, 1] * ng1 + z[k, 2] * ng2


@njit(cache=True)
def chain_gravity(mass, com, gravity, R, o, g):
    """g(q) alone (the τ that holds the chain still): for joint k, minus the moment about
    its axis of the weight of bodies k..n−1, from their composite mass and centre."""
    n = mass.shape[0]
    m_sum, c0, c1, c2 = 0.0, 0.0, 0.0, 0.0  # composite mass and mass-weighted centre
    for k in range(n - 1, -1, -1):
        m = mass[k]
        m_sum += m
        for i in range(3):
            ci = o[k, i] + R[k, i, 0] * com[k, 0] + R[k, i, 1] * com[k, 1] + R[k, i, 2] * com[k, 2]
            if i == 0:
                c0 += m * ci
            elif i == 1:
                c1 += m * ci
            else:
                c2 += m * ci
        # r × (m_sum·gravity), r = centre − o_k, projected on z_k = R[k][:, 2].
        r0, r1, r2 = c0 - m_sum * o[k, 0], c1 - m_sum * o[k, 1], c2 - m_sum * o[k, 2]
        t0 = r1 * gravity[2] - r2 * gravity[1]
        t1 = r2 * gravity[0] - r0 * gravity[2]
        t2 = r0 * gravity[1] - r1 * gravity[0]
        g[k] = -(R[k, 0, 2] * t0 + R[k, 1, 2] * t1 + R[k, 2, 2] * t2)


@njit(cache=True)
def dynamics_workspace(n):
    """Arrays chain_kinematics and chain_dynamics write into, for n joints."""
    return (np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, n)), np.empty(n), np.empty(n),
            np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3, 3)), np.empty((n, 3)),
            np.empty((n, 3)), np.empty((n, 3)), np.empty(n), np.empty((n, 3)), np.empty((n, 3, 3)))


@njit(cache=True, fastmath=ROLLOUT_FASTMATH)
def solve_spd(M, b, L, x):
    """x = M⁻¹ b by Cholesky (M symmetric positive definite); L is a workspace.

    Shared by the rollout and the IK's damped least-squares step."""
    n = b.shape[0]
    for i in range(n):
        for j in range(i + 1):
            acc = M[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            if i == j:
                L[i, i] = np.sqrt(max(acc, 1e-300))
            else:
                L[i, j] = acc / L[j, j]
    for i in range(n):
        acc = b[i]
        for k in range(i):
            acc -= L[i, k] * x[k]
        x[i] = acc / L[i, i]
    for i in range(n - 1, -1, -1):
        acc = x[i]
        for k in range(i + 1, n):
            acc -= L[k, i] * x[k]
        x[i] = acc / L[i, i]


@njit(cache=True)
def point_positions(R, o, point_body, point_offset, P):
    """Base-frame positions P (Np, 3) of points fixed in the joint bodies (-1: the base)."""
    for p in range(point_body.shape[0]):
        b = point_body[p]
        for i in range(3):
            if b < 0:
                P[p, i] = point_offset[p, i]
            else:
                P[p, i] = (o[b, i] + R[b, i, 0] * point_offset[p, 0]
                           + R[b, i, 1] * point_offset[p, 1] + R[b, i, 2] * point_offset[p, 2])


@njit(cache=True, fastmath=ROLLOUT_FASTMATH)
def points_and_ee_speed(R, o, z, v, point_body, point_offset, ee_body, ee_offset, P, EE):
    """Point positions P (Np, 3) and EE [linear, angular] speed EE (2,) at one sample."""
    point_positions(R, o, point_body, point_offset, P)
    # EE twist: ω = Σ_{j<=b} z_j q̇_j, ṗ = Σ_{j<=b} z_j × (p − o_j) q̇_j.
    b = ee_body
    pe0 = o[b, 0] + R[b, 0, 0] * ee_offset[0] + R[b, 0, 1] * ee_offset[1] + R[b, 0, 2] * ee_offset[2]
    pe1 = o[b, 1] + R[b, 1, 0] * ee_offset[0] + R[b, 1, 1] * ee_offset[1] + R[b, 1, 2] * ee_offset[2]
    pe2 = o[b, 2] + R[b, 2, 0] * ee_offset[0] + R[b, 2, 1] * ee_offset[1] + R[b, 2, 2] * ee_offset[2]
    w0 = w1 = w2 = 0.0
    l0 = l1 = l2 = 0.0
    for j in range(b + 1):
        x0, x1, x2 = cross3(z[j, 0], z[j, 1], z[j, 2], pe0 - o[j, 0], pe1 - o[j, 1], pe2 - o[j, 2])
        w0, w1, w2 = w0 + z[j, 0] * v[j], w1 + z[j, 1] * v[j], w2 + z[j, 2] * v[j]
        l0, l1, l2 = l0 + x0 * v[j], l1 + x1 * v[j], l2 + x2 * v[j]
    EE[0] = np.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
    EE[1] = np.sqrt(w0 * w0 + w1 * w1 + w2 * w2)


@njit(cache=True)
def _trajectory_points(R_pf, p_pf, point_body, point_offset, ee_body, ee_offset, Q, V, P, EE):
    n = Q.shape[1]
    R = np.empty((n, 3, 3))
    o = np.empty((n, 3))
    z = np.empty((n, 3))
    for k in range(Q.shape[0]):
        chain_kinematics(R_pf, p_pf, Q[k], R, o)
        for j in range(n):
            for i in range(3):
                z[j, i] = R[j, i, 2]
        points_and_ee_speed(R, o, z, V[k], point_body, point_offset, ee_body, ee_offset, P[k], EE[k])


def trajectory_points(model: ChainModel, Q, V):
    """Segment end points (K, Np, 3) and EE [linear, angular] speeds (K, 2) along (Q, V)."""
    Q = np.ascontiguousarray(Q, dtype=float)
    V = np.ascontiguousarray(V, dtype=float)
    P = np.empty((len(Q), len(model.point_body), 3))
    EE = np.empty((len(Q), 2))
    _trajectory_points(model.R_pf, model.p_pf, model.point_body, model.point_offset,
                       model.ee_body, model.ee_offset, Q, V, P, EE)
    return P, EE


@njit(cache=True)
def _point_jacobians(R_pf, p_pf, point_body, point_offset, q, P, J):
    """Base-frame positions P (Np, 3) and translational Jacobians J (Np, 3, n) of points."""
    n = q.shape[0]
    R = np.empty((n, 3, 3))
    o = np.empty((n, 3))
    chain_kinematics(R_pf, p_pf, q, R, o)
    J[:] = 0.0
    point_positions(R, o, point_body, point_offset, P)
    for p in range(point_body.shape[0]):
        b = point_body[p]
        for j in range(b + 1):
            x0, x1, x2 = cross3(R[j, 0, 2], R[j, 1, 2], R[j, 2, 2],
                                P[p, 0] - o[j, 0], P[p, 1] - o[j, 1], P[p, 2] - o[j, 2])
            J[p, 0, j], J[p, 1, j], J[p, 2, j] = x0, x1, x2


def point_jacobians(model: ChainModel, q):
    """Segment end points (Np, 3) and their translational Jacobians (Np, 3, n) at q."""
    n = len(q)
    P = np.empty((len(model.point_body), 3))
    J = np.empty((len(model.point_body), 3, n))
    _point_jacobians(model.R_pf, model.p_pf, model.point_body, model.point_offset,
                     np.asarray(q, float), P, J)
    return P, J


def drake_point_jacobians(plant: MultibodyPlant, context, frames, q):
    """The same as point_jacobians through pydrake (reference)."""
    plant.SetPositions(context, q)
    world = plant.world_frame()
    P = np.array([plant.GetFrameByName(f).CalcPoseInWorld(context).translation() for f in frames])
    J = np.array([plant.CalcJacobianTranslationalVelocity(
        context, JacobianWrtVariable.kV, plant.GetFrameByName(f), np.zeros(3), world, world)
        for f in frames])
    return P, J


@njit(cache=True)
def _trajectory_kinetic_energy(R_pf, p_pf, mass, com, I_com, gravity, Q, V, E):
    n = Q.shape[1]
    R, o, M, h, g, z, c, Iw, ac, ws, wds, cm, cc, Ic = dynamics_workspace(n)
    for k in range(Q.shape[0]):
        chain_kinematics(R_pf, p_pf, Q[k], R, o)
        chain_dynamics(mass, com, I_com, gravity, R, o, V[k], M, h, g, z, c, Iw, ac, ws, wds, cm, cc, Ic)
        energy = 0.0
        for i in range(n):
            for j in range(n):
                energy += 0.5 * V[k, i] * M[i, j] * V[k, j]
        E[k] = energy


def kinetic_energy(model: ChainModel, Q, V) -> np.ndarray:
    """½ q̇ᵀ M(q) q̇ along a trajectory (K,) [J]."""
    Q = np.ascontiguousarray(Q, dtype=float)
    V = np.ascontiguousarray(V, dtype=float)
    E = np.empty(len(Q))
    _trajectory_kinetic_energy(model.R_pf, model.p_pf, model.mass, model.com, model.I_com,
                               model.gravity, Q, V, E)
    return E


@njit(cache=True)
def mass_and_gravity_kernel(R_pf, p_pf, mass, com, I_com, gravity, q, M, g):
    """M(q) and g(q) of a ChainModel's arrays written into M (n, n) and g (n,)."""
    n = q.shape[0]
    R, o, M_, h, g_, z, c, Iw, ac, ws, wds, cm, cc, Ic = dynamics_workspace(n)
    chain_kinematics(R_pf, p_pf, q, R, o)
    chain_dynamics(mass, com, I_com, gravity, R, o, np.zeros(n), M_, h, g_, z, c, Iw, ac, ws,
                   wds, cm, cc, Ic)
    M[:, :] = M_
    g[:] = g_


def mass_and_gravity(model: ChainModel, q) -> tuple[np.ndarray, np.ndarray]:
    """M(q) (n, n) [kg·m²] and g(q) (n,) [N·m] (the torque that holds the arm against gravity)."""
    q = np.ascontiguousarray(q, dtype=float)
    M, g = np.empty((len(q), len(q))), np.empty(len(q))
    mass_and_gravity_kernel(model.R_pf, model.p_pf, model.mass, model.com, model.I_com,
                      model.gravity, q, M, g)
    return M, g


@njit(cache=True)
def _dynamics_terms(R_pf, p_pf, mass, com, I_com, gravity, q, v, M, g, c):
    n = q.shape[0]
    R, o, M_, h, g_, z, c_, Iw, ac, ws, wds, cm, cc, Ic = dynamics_workspace(n)
    chain_kinematics(R_pf, p_pf, q, R, o)
    chain_dynamics(mass, com, I_com, gravity, R, o, v, M_, h, g_, z, c_, Iw, ac, ws, wds, cm,
                   cc, Ic)
    M[:, :] = M_
    g[:] = g_
    for i in range(n):
        c[i] = h[i] - g_[i]


def dynamics_terms(model: ChainModel, q, v) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M(q) [kg·m²], g(q) [N·m] and the Coriolis/centrifugal torque c = C(q, q̇) q̇ [N·m]."""
    q = np.ascontiguousarray(q, dtype=float)
    n = len(q)
    M, g, c = np.empty((n, n)), np.empty(n), np.empty(n)
    _dynamics_terms(model.R_pf, model.p_pf, model.mass, model.com, model.I_com, model.gravity,
                    q, np.ascontiguousarray(v, dtype=float), M, g, c)
    return M, g, c


def mass_matrix(model: ChainModel, q) -> np.ndarray:
    return mass_and_gravity(model, q)[0]


def gravity_torques(model: ChainModel, q) -> np.ndarray:
    return mass_and_gravity(model, q)[1]


@njit(cache=True)
def _gravity_into(R_pf, p_pf, mass, com, gravity, q, g):
    n = q.shape[0]
    R, o = np.empty((n, 3, 3)), np.empty((n, 3))
    chain_kinematics(R_pf, p_pf, q, R, o)
    chain_gravity(mass, com, gravity, R, o, g)


def gravity_only(model: ChainModel, q, out=None) -> np.ndarray:
    """g(q) [N·m] without M(q) (kinematics and the composite-mass pass only)."""
    q = np.ascontiguousarray(q, dtype=float)
    g = np.empty(len(q)) if out is None else out
    _gravity_into(model.R_pf, model.p_pf, model.mass, model.com, model.gravity, q, g)
    return g


@njit(cache=True)
def _inverse_mass_diagonal(R_pf, p_pf, mass, com, I_com, gravity, q):
    n = q.shape[0]
    M, g = np.empty((n, n)), np.empty(n)
    mass_and_gravity_kernel(R_pf, p_pf, mass, com, I_com, gravity, q, M, g)
    return np.diag(np.linalg.inv(M)).copy()


def inverse_mass_diagonal(model: ChainModel, q) -> np.ndarray:
    """(M(q)⁻¹)_ii [1/(kg·m²)] (n,): the largest q̇_i of kinetic energy E is sqrt(2E (M⁻¹)_ii)
    (one compiled call)."""
    return _inverse_mass_diagonal(model.R_pf, model.p_pf, model.mass, model.com, model.I_com,
                                  model.gravity, np.ascontiguousarray(q, dtype=float))
