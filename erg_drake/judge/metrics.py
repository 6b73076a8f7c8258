"""Constraint metrics of a run log: the one function that judges a realised trajectory.

Used by tests, the benchmark/report scripts and (later) the sweeps and `erg-drake check`.
Limits come from the model (erg_drake.model.robot); torque is the *commanded* torque of the log.
"""

from __future__ import annotations

import functools

import numpy as np

from erg_drake.erg.navigation_field import point_radii
from erg_drake.erg.safety_margin import cylinder_distances, sphere_distances
from erg_drake.model.chain import ChainModel, kinetic_energy, trajectory_points
from erg_drake.model.robot import make_panda_plant, panda_limits
from erg_drake.obstacles.geometry import wall_clearance
from erg_drake.scenario.load import scenario_from_log
from erg_drake.scenario.schema import Scenario


@functools.cache
def kinematic_model(frames: tuple[str, ...]) -> ChainModel:
    # Kinematics do not depend on the payload's inertia.
    return ChainModel.from_plant(make_panda_plant(), frames)


@functools.cache
def dynamic_model(payload: str, payload_kg, frames: tuple[str, ...]) -> ChainModel:
    return ChainModel.from_plant(make_panda_plant(payload=payload, payload_kg=payload_kg), frames)


@functools.cache
def hardware_limits():
    return panda_limits(make_panda_plant())


def run_metrics(log) -> dict[str, float]:
    """Worst usage ratios, margins and clearances over the whole run (plant rate).

    Ratios > 1 and margins/clearances < 0 are violations. Clearances are +inf when the
    run has no obstacle of that kind.
    """
    limits = hardware_limits()
    q, v, tau, t = log["q"], log["v"], log["tau"], log["t"]
    frames = tuple(str(f) for f in log["segment_frames"])
    radii = np.asarray(log["segment_radii"], float)
    points, ee = trajectory_points(kinematic_model(frames), q, v)
    out = {
        "torque_usage": float(np.max(np.abs(tau) / limits.tau_max)),
        "joint_speed_usage": float(np.max(np.abs(v) / limits.qd_max)),
        "ee_linear_speed_usage": float(np.max(ee[:, 0]) / limits.ee_linear_speed),
        "ee_angular_speed_usage": float(np.max(ee[:, 1]) / limits.ee_angular_speed),
        "joint_range_margin": float(np.min(np.minimum(q - limits.q_min, limits.q_max - q))),
        "max_ee_speed": float(np.max(ee[:, 0])),
    }
    walls = log["walls"]
    out["wall_clearance"] = (float(np.min(wall_clearance(points, walls, point_radii(radii))))
                             if len(walls) else np.inf)
    # Each plant sample against the obstacle sample in force (zero-order hold).
    index = np.clip(np.searchsorted(log["obstacle_t"], t, side="right") - 1, 0, None)
    in_contact = np.zeros(len(t), dtype=bool)
    for kind, distances in (("sphere", sphere_distances), ("cylinder", cylinder_distances)):
        rows = log[f"{kind}s"]
        if rows.shape[1] == 0:
            out[f"{kind}_clearance"] = np.inf
            continue
        d = distances(points, rows[index], radii)
        out[f"{kind}_clearance"] = float(np.min(d))
        in_contact |= np.min(d, axis=(-2, -1)) < 0
    robot = scenario_from_log(log).robot  # the simulated plant's payload
    energy = kinetic_energy(dynamic_model(robot.payload, robot.payload_kg, frames), q, v)
    out["max_kinetic_energy"] = float(np.max(energy))
    # Seed 000's claim for moving obstacles: at contact the robot is (nearly) at rest.
    out["contact_time"] = float(np.sum(in_contact) * (t[1] - t[0])) if len(t) > 1 else 0.0
    out["max_kinetic_energy_in_contact"] = float(np.max(energy[in_contact], initial=0.0))
    violations = {
        "torque": out["torque_usage"] - 1, "joint_speed": out["joint_speed_usage"] - 1,
        "ee_linear_speed": out["ee_linear_speed_usage"] - 1,
        "ee_angular_speed": out["ee_angular_speed_usage"] - 1,
        "joint_range": -out["joint_range_margin"], "wall": -out["wall_clearance"],
        "sphere": -out["sphere_clearance"], "cylinder": -out["cylinder_clearance"],
    }
    out["violations"] = [name for name, depth in violations.items() if depth > 0]
    return out


# run_metrics violation name -> the ERG term (seed 000 eq. 33) that enforces it.
_ENFORCING_TERM = {"torque": "torque", "joint_range": "joint_range", "joint_speed": "joint_speed",
                   "ee_linear_speed": "ee_speed", "ee_angular_speed": "ee_speed",
                   "wall": "wall", "sphere": "sphere", "cylinder": "cylinder"}


CONSTRAINTS = tuple(_ENFORCING_TERM)


def enforced_constraints(scenario: Scenario) -> list[str]:
    """The run_metrics constraints the run's controller enforces.

    An ERG run enforces the constraints whose DSM term is on (exp. 2 turns the wall term
    off, exp. 3 the EE speed term); for other controllers every constraint counts.
    """
    if scenario.controller.type != "erg":
        return list(CONSTRAINTS)
    terms = scenario.erg.terms
    return [c for c in CONSTRAINTS if getattr(terms, _ENFORCING_TERM[c])]


def enforced_violations(violations, scenario: Scenario) -> list[str]:
    """The violations of constraints the run's controller enforces."""
    enforced = enforced_constraints(scenario)
    return [v for v in violations if v in enforced]


def _braking_columns(log):
    names = [str(n) for n in log["braking_diagnostic_names"]]
    return {n: i for i, n in enumerate(names)}


def box_active(log) -> np.ndarray:
    """Per braking tick: some joint's command sits on a bound of the safe box that is open
    and tighter than the hardware limit (0 < |q̇_brake,i| < q̇_max,i)."""
    column = _braking_columns(log)
    brake = log["braking_diagnostics"][:, [column[f"qd_brake_{j + 1}"]
                                           for j in range(log["q"].shape[1])]]
    on_bound = ((np.abs(log["qd_command"]) >= brake - 1e-9) & (brake > 1e-9)
                & (brake < hardware_limits().qd_max - 1e-9))
    return np.any(on_bound, axis=1)


def braking_metrics(log) -> dict[str, float]:
    """Seed 001's promises on a braking-QP run (braking ticks, 1 kHz).

    box_excess_command: max over ticks of |q̇_cmd| − |q̇_brake| (<= 0: every command in the
    safe box of eq. 6); box_excess_measured: the same for the measured q̇ at the tick;
    speed_at_contact: the largest ‖q̇‖ at any tick where the true separation is 0 (with
    obstacle-sensing faults the controller's own d_s can be 0 while the human is far);
    box_active_ticks: ticks where a joint's command sits on a bound of the box that is
    tighter than the hardware limit and open (0 < |q̇_brake,i| < q̇_max,i): the box, not the
    task, decides that joint's speed (seed 001 Fig. 6 ②); max/final_tracking_error [m].
    """
    diag = log["braking_diagnostics"]
    column = _braking_columns(log)
    brake = diag[:, [column[f"qd_brake_{j + 1}"] for j in range(log["q"].shape[1])]]
    ticks = slice(1, None)  # the first sample precedes any update
    index = np.clip(np.searchsorted(log["t"], log["braking_t"] - 1e-9), 0, len(log["t"]) - 1)
    v = log["v"][index]
    # The command logged at t_k was computed at t_k from the sensor state of t_k.
    command_excess = np.abs(log["qd_command"][ticks]) - brake[ticks]
    measured_excess = np.abs(v[ticks]) - brake[ticks]
    true_separation = log["true_separation_now"] if "true_separation_now" in log \
        else log["separation_now"]  # logs written before it existed: no sensing faults
    at_contact = true_separation <= 0
    return {
        "box_excess_command": float(np.max(command_excess)),
        "box_excess_measured": float(np.max(measured_excess)),
        "speed_at_contact": float(np.max(np.linalg.norm(v[at_contact], axis=1), initial=0.0)),
        "contact_ticks": int(np.sum(at_contact)),
        "min_separation": float(np.min(true_separation)),
        "min_sensed_separation": float(np.min(log["separation_now"])),
        "box_active_ticks": int(np.sum(box_active(log)[ticks])),
        "max_tracking_error": float(np.max(diag[ticks, column["tracking_error"]])),
        "final_tracking_error": float(diag[-1, column["tracking_error"]]),
        "fallbacks": float(diag[-1, column["fallback_count"]]),
    }
