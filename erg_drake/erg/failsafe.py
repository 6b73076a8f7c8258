"""The step guard's failsafe: hold the new q_v for one period, brake to rest, stay there
(or, for a robot that holds its last command, hold the new q_v for ever).

Every ERG tick the governor accepts a new q_v only if the *failsafe* from the measured
state passes: keep the new q_v for one period T, then every period set q_v to
`erg_drake.erg.predictor.braking_setpoint` (the PD+g reference that takes the fraction β
of every mode's velocity per period, within `torque_fraction` of the torque limits) until
V = ½q̇ᵀMq̇ + ½eᵀK_Pe <= E_rest, then hold that q_v. The failsafe passes when every sample
keeps every enabled static margin (torque, joint range and speed, EE speed, walls, spheres,
cylinders) above its guard threshold plus the rest bounds below, any human-safety condition
holds (erg_drake.erg.human_safety), and V <= E_rest is reached within `steps` samples.

Why "for all time", not only over a horizon:
  after the failsafe. With q_v held, the exact PD+g closed loop has V̇ = −q̇ᵀK_Dq̇ <= 0, so
    V(t) <= E_rest for ever: |q_i − q_v,i| <= δ_i = sqrt(2E_rest/K_P,i), hence every later q
    is within 2δ_i of the failsafe's last sample and every body point within
    b = Σ_i 2δ_i·R_i of where it was (R_i: `lever_arms`, a bound on the distance of any
    body point moved by joint i from that joint's origin, whatever the configuration).
    E_rest is chosen for a given b (`rest_energy_for`, 0.5 mm by default) and the guard's
    thresholds grow by b (obstacles), 2δ (joint range) and the torque and speed those
    bounds allow (`rest_bounds`): |q̇_i| <= sqrt(2E_rest·(M⁻¹)_ii), the largest q̇_i of
    kinetic energy E_rest (`joint_mobility`).
  recursion. The failsafe verified at tick k, continued from tick k+1, brakes at once. If
    no candidate passes at k+1 (not even holding q_v one more period), the governor executes
    that verified failsafe (`braking` diagnostic): with the exact model the plant follows the
    verified samples, so some verified failsafe is always being followed. Once the braking
    has lasted the failsafe's horizon the governor holds its q_v (on the exact model the
    verified failsafe is at rest by then and holds it too); on a heavier plant, whose V never
    reaches E_rest, that stops the braking setpoint's creep (erg_drake.erg.core, past_horizon),
    and a hold whose failsafe passes ends the braking.
Holding (`braking` false: a robot side that holds the last command for ever, as
drake-franka-driver's position mode does): the failsafe is "hold the new q_v for ever". It
passes when the held rollout keeps every margin above its threshold until V <= E_rest about
q_v (within `hold_horizon`), and the terminal set {V <= E_rest} about q_v fits every margin
(`terminal_set_fits`, joint by joint: |q_i − q_v,i| <= δ_i, |q̇_i| <= ω_i, the torque
K_P δ + K_D ω + L δ from g(q_v)). V̇ <= 0 keeps the arm in that set for ever, so the hold
needs no later tick: whenever no new q_v arrives (late, lost, the governor stopped), the
robot is executing the last verified failsafe. The verification's rollouts per tick are
capped (FailsafeParams.budget); a tick that spends it keeps q_v, verified the tick before.
Assumptions: the exact model (a payload hypothesis is rolled out too, erg.payload_hypotheses,
vertices only; erg.verify_uncertainty rolls out robot.uncertainty's tool vertices, the rest
of that set is covered by measured guard margins: analysis/uncertainty.md); the 2 ms prediction against the 1 kHz plant and the plant's one-tick delay
before a new q_v acts, covered by the guard's margins (measured, not proven); static
obstacles (moving people: erg_drake.erg.human_safety adds the reachable sets); the speed
bound after the failsafe uses (M⁻¹)_ii at one configuration (the measured one; a holding
failsafe's q_v, which the resting arm is within δ of), doubled (M changes little over
what remains).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from erg_drake.model.body import Body
from erg_drake.model.chain import ChainModel, inverse_mass_diagonal


@dataclass(frozen=True)
class FailsafeParams:
    """beta: the fraction of velocity the braking takes per ERG period; torque_fraction: of
    τ_max the braking may use; steps: prediction samples within which the failsafe must come
    to rest; rest_displacement b [m]: how far any body point may still move once at rest;
    budget: samples a holding failsafe's guard may roll out per tick (None: no limit)."""

    beta: float
    torque_fraction: float
    steps: int
    rest_displacement: float
    braking: bool  # False: the failsafe holds the new q_v (a robot that holds the last command)
    budget: int | None

    @staticmethod
    def from_config(config, prediction_dt: float) -> "FailsafeParams":
        """From a scenario's `erg.failsafe:` block (erg_drake.schema.FailsafeConfig) and the
        prediction step [s] (its horizon becomes a number of samples)."""
        f = config
        horizon = f.horizon if f.braking else f.hold_horizon
        return FailsafeParams(beta=f.beta, torque_fraction=f.torque_fraction,
                              steps=int(round(horizon / prediction_dt)),
                              rest_displacement=f.rest_displacement, braking=f.braking,
                              budget=None if f.braking else int(round(f.hold_budget
                                                                      / prediction_dt)))


def lever_arms(model: ChainModel, body: Body) -> np.ndarray:
    """R_i [m] (n,): a configuration-independent bound on the distance from joint i's origin
    of every body point joint i moves, capsule radius included.

    A point fixed in link b >= i is reached from joint i's origin through the joint origins
    i+1..b and its offset: at most the sum of those translations' lengths plus |offset|.
    """
    n = model.R_pf.shape[0]
    steps = np.linalg.norm(model.p_pf, axis=1)  # joint k's origin in link k−1's frame
    radius = float(np.max(body.radii, initial=0.0))
    arms = np.zeros(n)
    for point, link in enumerate(model.point_body):
        offset = float(np.linalg.norm(model.point_offset[point]))
        for i in range(link + 1):
            arms[i] = max(arms[i], float(np.sum(steps[i + 1:link + 1])) + offset + radius)
    return arms


def rest_energy_for(displacement: float, kp, arms) -> float:
    """E_rest [J] such that V <= E_rest moves no body point by more than `displacement` [m]:
    Σ_i 2 sqrt(2E/K_P,i) R_i = b."""
    total = float(np.sum(np.asarray(arms, float) / np.sqrt(np.asarray(kp, float))))
    return 0.5 * (displacement / (2.0 * total)) ** 2 if total > 0 else np.inf


def joint_mobility(model: ChainModel, q) -> np.ndarray:
    """2·(M(q)⁻¹)_ii (n,): the rest bounds' per-joint bound on (M⁻¹)_ii near q (doubled: M
    changes little over the rest set, module docstring)."""
    return 2.0 * inverse_mass_diagonal(model, q)


def rest_bounds(energy: float, kp, kd, arms, mobility, gravity_lipschitz):
    """What can still change once V <= energy with q_v held (module docstring), as a dict of
    raw-margin terms → bound: joint_range 2δ_max [rad]; wall/sphere/cylinder Σ 2δ_i R_i [m];
    joint_speed max_i ω_i with ω_i = sqrt(2E·mobility_i) [rad/s]; ee_speed the larger of
    Σ R_i ω_i [m/s] and Σ ω_i [rad/s] (the EE's linear and angular speeds);
    torque, per joint K_P,i δ_i + K_D,i ω_i + Σ_j L_ij 2δ_j, the largest [N·m].

    mobility (n,): upper bounds of (M⁻¹)_ii (`joint_mobility`); gravity_lipschitz L
    (n, n) [N·m/rad] (`gravity_lipschitz`).
    """
    torque, joint_range, speed, ee_speed, travel = _rest_bounds(
        float(energy), np.asarray(kp, float), np.asarray(kd, float), np.asarray(arms, float),
        np.asarray(mobility, float), np.asarray(gravity_lipschitz, float))
    return {"torque": torque, "joint_range": joint_range, "joint_speed": speed,
            "ee_speed": ee_speed, "wall": travel, "sphere": travel, "cylinder": travel}


def rest_bounds_vector(energies, kp, kd, arms, mobility, gravity_lipschitz,
                       terms) -> np.ndarray:
    """rest_bounds of each of `energies` (K,), as rows (K, len(terms)) in `terms` order (a
    term without a bound, 0)."""
    reach = 2.0
    energies = np.maximum(np.asarray(energies, float), 0.0)
    kp, kd, arms, mobility = (np.asarray(a, float) for a in (kp, kd, arms, mobility))
    delta = np.sqrt(2.0 * energies[:, None] / kp)  # (K, n)
    travel = reach * delta @ arms
    speed = np.sqrt(2.0 * energies[:, None] * mobility)  # (K, n): ω_i
    torque = np.max(kp * delta + kd * speed + reach * delta @ np.asarray(gravity_lipschitz).T,
                    axis=1)
    # The EE's linear speed is at most Σ R_i ω_i, its angular speed Σ ω_i (eq. 37 has both).
    ee_speed = np.maximum(speed @ arms, speed.sum(axis=1))
    columns = {"torque": torque, "joint_range": reach * delta.max(axis=1),
               "joint_speed": speed.max(axis=1), "ee_speed": ee_speed, "wall": travel,
               "sphere": travel, "cylinder": travel}
    zero = np.zeros(len(energies))
    return np.column_stack([columns.get(t, zero) for t in terms])


def terminal_set_fits(energies, *, kp, kd, arms, mobility, gravity_lipschitz, q_v, tau_rest,
                      limits_room, ee_room: float, obstacle_room: float) -> np.ndarray:
    """Whether {V <= E} about a held q_v keeps every margin, for each of `energies` (K,):
    the holding failsafe's terminal certificate. There |q_i − q_v,i| <= δ_i =
    sqrt(2E/K_P,i) and |q̇_i| <= ω_i = sqrt(2E·mobility_i), so joint by joint
    |τ_i| <= |τ_rest,i| + K_P,i δ_i + K_D,i ω_i + Σ_j L_ij δ_j (τ_rest = g(q_v), the torque at
    rest), the joint range and speed keep δ_i and ω_i, the EE's speeds are at most
    max(Σ R_i ω_i, Σ ω_i) and every body point is within Σ δ_i R_i of where it is at q_v.

    limits_room: (torque, joint range, joint speed) each (n,), the room at rest joint by
    joint — τ_max − threshold, the distance of q_v to the range less its threshold, q̇_max
    less its threshold (+inf where a term is off); ee_room, obstacle_room: the EE-speed and
    the smallest obstacle margin at rest less their thresholds (+inf: off). Each joint is
    held to its own room (not the smallest room against the largest bound)."""
    energies = np.maximum(np.asarray(energies, float), 0.0)[:, None]
    kp, kd, arms, mobility = (np.asarray(a, float) for a in (kp, kd, arms, mobility))
    torque_room, range_room, speed_room = (np.asarray(r, float) for r in limits_room)
    delta = np.sqrt(2.0 * energies / kp)  # (K, n)
    speed = np.sqrt(2.0 * energies * mobility)
    torque = np.abs(np.asarray(tau_rest, float)) + kp * delta + kd * speed \
        + delta @ np.asarray(gravity_lipschitz, float).T
    return (np.all(torque <= torque_room, axis=1) & np.all(delta <= range_room, axis=1)
            & np.all(speed <= speed_room, axis=1)
            & (np.maximum(speed @ arms, speed.sum(axis=1)) <= ee_room)
            & (delta @ arms <= obstacle_room))


@njit(cache=True)
def _rest_bounds(energy, kp, kd, arms, mobility, gravity_lipschitz):
    """(torque, joint_range, joint_speed, ee_speed, travel) of rest_bounds."""
    n = kp.shape[0]
    delta = np.sqrt(2.0 * energy / kp)
    speed = np.sqrt(2.0 * energy * mobility)  # ω_i
    travel = 0.0
    linear = 0.0
    for i in range(n):
        travel += 2.0 * delta[i] * arms[i]
        linear += arms[i] * speed[i]
    torque = -np.inf
    for i in range(n):
        change = 0.0  # |Δg_i| <= Σ_j L_ij 2δ_j
        for j in range(n):
            change += gravity_lipschitz[i, j] * 2.0 * delta[j]
        torque = max(torque, kp[i] * delta[i] + kd[i] * speed[i] + change)
    # The EE's linear speed is at most Σ R_i ω_i, its angular speed Σ ω_i (eq. 37 has both).
    return torque, 2.0 * np.max(delta), np.max(speed), max(linear, np.sum(speed)), travel


def gravity_lipschitz(model: ChainModel) -> np.ndarray:
    """L [N·m/rad] (n, n): |∂g_i/∂q_j| <= L_ij = |gravity|·Σ_{k>=m} m_k·d_mk with m = max(i, j)
    and d_mk = Σ_{l=m+1..k} |p_pf,l| + |com_k| >= |c_k − o_m| (link k's centre of mass
    from joint m's origin). (g_i = −Σ_{k>=i} m_k gᵀ(a_i × (c_k − o_i)); joint j <= i turns
    that moment arm rigidly, j > i moves c_k about a_j: either way by at most |c_k − o_m|.)
    So |g_i(q') − g_i(q)| <= (L |q' − q|)_i."""
    n = model.mass.shape[0]
    steps = np.linalg.norm(model.p_pf, axis=1)
    moment = np.zeros(n)  # Σ_{k>=m} m_k d_mk
    for m in range(n):
        for k in range(m, n):
            moment[m] += model.mass[k] * (np.sum(steps[m + 1:k + 1])
                                          + np.linalg.norm(model.com[k]))
    index = np.arange(n)
    return np.linalg.norm(model.gravity) * moment[np.maximum.outer(index, index)]
