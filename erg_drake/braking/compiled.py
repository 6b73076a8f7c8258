"""The controller tick of `erg_drake.braking.controller` fused into one compiled function.

`BrakingControllerCore.update` composes the numpy functions of capability.py, trajectory.py,
task.py and velocity_qp.py: readable and inspectable, but ~70 small numpy calls cost some
150 µs per tick in Python. `compiled_tick` does the same arithmetic (eqs. 4–10, the phase
update, the fast QP with its fallback) in one numba function on preallocated arrays; the
tests check it against the composed reference tick. `CompiledTick` packs a core's
parameters and trajectory into arrays once.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from erg_drake.braking.velocity_qp import _cholesky_solve_subset, solve_box_qp_compiled

RULE_CODES = {"feasible": 0, "capability": 1, "none": 2}

# Layout of the float parameters vector.
(_V_H, _DT, _T_ACQ, _K_REG, _OMEGA, _HEADROOM, _MAX_RATE_INC, _RULE, _ACCEL, _CYCLIC, _DURATION,
 _T_RESP, _RANGE_HORIZON) = range(13)
_NUM_SCALARS = 13


@njit(cache=True)
def _rotation_vector(R, out):
    """`erg_drake.braking.task.rotation_vector` (same branches), written into out (3,)."""
    cos_theta = min(max(0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0), -1.0), 1.0)
    a0 = 0.5 * (R[2, 1] - R[1, 2])
    a1 = 0.5 * (R[0, 2] - R[2, 0])
    a2 = 0.5 * (R[1, 0] - R[0, 1])
    sin_theta = np.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    theta = np.arctan2(sin_theta, cos_theta)
    if theta < 1e-6:
        k = 1.0 + theta * theta / 6.0
        out[0], out[1], out[2] = a0 * k, a1 * k, a2 * k
        return
    if cos_theta > -0.99:
        k = theta / sin_theta
        out[0], out[1], out[2] = a0 * k, a1 * k, a2 * k
        return
    best, kk = -1.0, 0
    for i in range(3):
        uu = (R[i, i] - cos_theta) / (1.0 - cos_theta)
        if uu > best:
            best, kk = uu, i
    u = np.empty(3)
    for i in range(3):
        sym = 0.5 * (R[i, kk] + R[kk, i])
        u[i] = (sym - (cos_theta if i == kk else 0.0)) / (1.0 - cos_theta)
    scale = np.sqrt(max(best, 1e-300))
    norm = 0.0
    for i in range(3):
        u[i] /= scale
        norm += u[i] * u[i]
    norm = np.sqrt(norm)
    if u[0] * a0 + u[1] * a1 + u[2] * a2 < 0:
        norm = -norm
    for i in range(3):
        out[i] = theta * u[i] / norm


@njit(cache=True)
def _trajectory(s, scalars, waypoints, directions, starts, profiles, position, dp_ds):
    """`CartesianTrajectory.evaluate` (position, dp/ds) for the packed trajectory."""
    duration = scalars[_DURATION]
    if scalars[_CYCLIC] > 0 and duration > 0:
        s = s % duration
    s = min(max(s, 0.0), duration)
    segments = directions.shape[0]
    k = 0
    for i in range(starts.shape[0]):  # searchsorted(starts, s, "right") − 1
        if starts[i] <= s:
            k = i
    k = min(max(k, 0), segments - 1)
    t = s - starts[k]
    length, peak, ta, tc = profiles[k, 0], profiles[k, 1], profiles[k, 2], profiles[k, 3]
    a = scalars[_ACCEL]
    T = 2.0 * ta + tc
    t = min(max(t, 0.0), T)
    t_dec = max(T - t, 0.0)
    if t < ta:
        distance, speed = 0.5 * a * t * t, a * t
    elif t <= ta + tc:
        distance, speed = 0.5 * a * ta * ta + peak * (t - ta), peak
    else:
        distance, speed = length - 0.5 * a * t_dec * t_dec, a * t_dec
    for i in range(3):
        position[i] = waypoints[k, i] + distance * directions[k, i]
        dp_ds[i] = speed * directions[k, i]


@njit(cache=True)
def compiled_tick(q, separation, phase, rate, p, R, J, scalars, qd_max, qdd_max, jerk_max,
                  q_min, q_max, q_reg, kp, R_traj, waypoints, directions, starts, profiles,
                  out_command, out_brake, out_p_desired, out_error, max_iterations):
    """One controller tick; writes the command, |q̇_brake|, p_desired, the pose error.

    Returns (next_phase, rate, t_col, t_stop_available, qp_iterations, qp_status).
    """
    n = q.shape[0]
    v_h, dt, t_acq = scalars[_V_H], scalars[_DT], scalars[_T_ACQ]
    # Eqs. (4)-(5).
    d = 0.0 if np.isnan(separation) else separation
    d = max(d, 0.0)
    t_col = d / v_h
    t_avail = max(0.0, t_col - dt - t_acq - scalars[_T_RESP])
    for i in range(n):
        speed = (t_avail - 2.5 * qdd_max[i] / jerk_max[i]) * qdd_max[i]
        out_brake[i] = max(0.0, min(qd_max[i], speed))
    # Trajectory and its time scaling.
    dp_ds = np.empty(3)
    _trajectory(phase, scalars, waypoints, directions, starts, profiles, out_p_desired, dp_ds)
    rule = int(scalars[_RULE])
    if rule == 2:
        target = 1.0
    elif rule == 1:
        target = np.inf
        for i in range(n):
            target = min(target, out_brake[i] / qd_max[i])
    elif not np.all(np.isfinite(J)):
        target = 0.0
    else:
        # q̇_nom = Jᵀ (J Jᵀ + 1e-8 I)⁻¹ [dp/ds; 0].
        A = np.empty((6, 6))
        for r in range(6):
            for c in range(6):
                s = 0.0
                for k in range(n):
                    s += J[r, k] * J[c, k]
                A[r, c] = s + (1e-8 if r == c else 0.0)
        rhs = np.zeros(6)
        for r in range(3):
            rhs[r] = dp_ds[r]
        idx = np.arange(6)
        L = np.empty((6, 6))
        y = np.empty(6)
        target = np.inf
        if not _cholesky_solve_subset(A, rhs, idx, 6, L, y):
            target = 0.0
        headroom = scalars[_HEADROOM]
        for i in range(n):
            nominal = 0.0
            for r in range(6):
                nominal += J[r, i] * y[r]
            need = abs(nominal)
            brake = headroom * out_brake[i]
            if need > 0:
                ratio = brake / need
            elif brake > 0:
                ratio = np.inf
            else:
                ratio = 0.0
            target = min(target, ratio)
    target = min(max(target, 0.0), 1.0) if target == target else 0.0  # NaN: stop
    new_rate = max(min(target, rate + dt * scalars[_MAX_RATE_INC]), 0.0)
    next_phase = phase + new_rate * dt
    # Eq. (7): pose error and v_des; eq. (9): q̇_reg.
    for i in range(3):
        out_error[i] = out_p_desired[i] - p[i]
    R_err = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            s = 0.0
            for k in range(3):
                s += R_traj[r, k] * R[c, k]
            R_err[r, c] = s
    rotvec = np.empty(3)
    _rotation_vector(R_err, rotvec)
    for i in range(3):
        out_error[3 + i] = rotvec[i]
    v_des = np.empty(6)
    for r in range(6):
        v_des[r] = kp[r] * out_error[r] + (new_rate * dp_ds[r] if r < 3 else 0.0)
    omega = scalars[_OMEGA]
    # Eq. (10).
    H = np.empty((n, n))
    f = np.empty(n)
    lower = np.empty(n)
    upper = np.empty(n)
    for i in range(n):
        for j in range(n):
            s = 0.0
            for r in range(6):
                s += J[r, i] * J[r, j]
            H[i, j] = 2.0 * (s + (omega if i == j else 0.0))
        s = 0.0
        for r in range(6):
            s += J[r, i] * v_des[r]
        qd_reg = scalars[_K_REG] * (q_reg[i] - q[i])
        f[i] = -2.0 * (s + omega * qd_reg)
        horizon = scalars[_RANGE_HORIZON]
        lower[i] = max((q_min[i] - q[i]) / horizon, -out_brake[i])
        upper[i] = min((q_max[i] - q[i]) / horizon, out_brake[i])
    iterations, status = solve_box_qp_compiled(H, f, lower, upper, out_command, max_iterations)
    return next_phase, new_rate, t_col, t_avail, iterations, status


class CompiledTick:
    """A `BrakingControllerCore`'s parameters and trajectory packed for `compiled_tick`."""

    def __init__(self, core):
        params, limits, trajectory = core.params, core.limits, core.trajectory
        self.n = limits.q_min.size
        self.scalars = np.zeros(_NUM_SCALARS)
        self.scalars[_V_H] = params.human_speed
        self.scalars[_DT] = params.period
        self.scalars[_T_ACQ] = params.acquisition_time
        self.scalars[_T_RESP] = params.response_time
        self.scalars[_RANGE_HORIZON] = core.range_horizon
        self.scalars[_K_REG] = params.k_reg
        self.scalars[_OMEGA] = params.omega_reg
        self.scalars[_HEADROOM] = params.headroom
        self.scalars[_MAX_RATE_INC] = core.max_rate_increase
        self.scalars[_RULE] = RULE_CODES[params.time_scaling]
        self.scalars[_ACCEL] = trajectory.acceleration
        self.scalars[_CYCLIC] = float(trajectory.cyclic)
        self.scalars[_DURATION] = trajectory.duration
        self.arrays = tuple(np.ascontiguousarray(a, dtype=float) for a in (
            limits.qd_max, limits.qdd_max, limits.qddd_max, limits.q_min, limits.q_max,
            core.q_reg, core.kp, trajectory.rotation))
        self.waypoints, self.directions, self.starts, self.profiles = (
            np.ascontiguousarray(a, dtype=float) for a in trajectory.segment_arrays())
        self.max_iterations = 10 * self.n + 10

    def __call__(self, q, separation, phase, rate, p, R, J, qdd_max=None):
        """(command (n,), |q̇_brake| (n,), p_desired (3,), pose_error (6,), next_phase, rate,
        t_col, t_stop_available, qp_iterations, qp_status); qdd_max: the capability (None:
        the datasheet's)."""
        command = np.empty(self.n)
        brake = np.empty(self.n)
        p_desired = np.empty(3)
        error = np.empty(6)
        arrays = self.arrays
        if qdd_max is not None:
            arrays = arrays[:1] + (np.ascontiguousarray(qdd_max, dtype=float),) + arrays[2:]
        result = compiled_tick(
            np.ascontiguousarray(q, dtype=float), float(separation), float(phase), float(rate),
            np.ascontiguousarray(p, dtype=float), np.ascontiguousarray(R, dtype=float),
            np.ascontiguousarray(J, dtype=float), self.scalars, *arrays, self.waypoints,
            self.directions, self.starts, self.profiles, command, brake, p_desired, error,
            self.max_iterations)
        return (command, brake, p_desired, error) + tuple(result)
