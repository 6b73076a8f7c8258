"""Constraint metrics of a run log: the one function that judges a realised trajectory.

Used by tests, `erg-drake check`, the sweeps and the studies. Limits come from the model
(erg_drake.model.robot); torque is the *commanded* torque of the log. Clearances and
contacts are judged on the robot's real volume — Franka's collision hulls and the payload's
volume at pydrake's kinematics (erg_drake.judge.hulls) — independently of the body the
controller keeps off obstacles; that body's own clearances are reported beside them
(`model_*_clearance`).
"""

from __future__ import annotations

import functools

import numpy as np
from numba import njit

from erg_drake.obstacles.geometry import cylinder_distances, sphere_distances
from erg_drake.humans.model import body_region, energy_limit
from erg_drake.judge.hulls import HullKinematics, effective_mass, face_miss_bound, moving_hulls
from erg_drake.model.body import Body, paper_body
from erg_drake.model.chain import ChainModel, kinetic_energy, trajectory_points
from erg_drake.model.hull_files import base_hull, depth_in_base
from erg_drake.model.robot import PlantMismatch, arm_limits, make_panda_plant
from erg_drake.obstacles.geometry import nan_min, wall_clearance
from erg_drake.scenario.load import scenario_from_log
from erg_drake.schema import Scenario

CHUNK = 256  # plant samples per block of hull-vertex distances (memory: CHUNK × V × N)


@functools.cache
def kinematic_model(frames: tuple[str, ...]) -> ChainModel:
    # Kinematics do not depend on the payload's inertia.
    return ChainModel.from_plant(make_panda_plant(), frames)


@functools.cache
def dynamic_model(payload: str, payload_kg, frames: tuple[str, ...],
                  mismatch=None) -> ChainModel:
    """The simulated plant's dynamics (its payload and PlantMismatch)."""
    return ChainModel.from_plant(make_panda_plant(payload=payload, payload_kg=payload_kg,
                                                  mismatch=mismatch), frames)


def hardware_limits():
    return arm_limits()


@functools.cache
def _hull_kinematics(payload: str, payload_kg) -> HullKinematics:
    return HullKinematics(make_panda_plant(payload=payload, payload_kg=payload_kg),
                          moving_hulls(payload))


def logged_body(log) -> Body:
    """The body the run's controller kept off obstacles, as the log records it."""
    return Body(point_frames=tuple(str(f) for f in log["body_point_frames"]),
                point_offsets=log["body_point_offsets"],
                capsule_a=log["body_capsules"][:, 0], capsule_b=log["body_capsules"][:, 1],
                radii=log["body_radii"], names=tuple(str(n) for n in log["body_names"]))


def _regions(log, kind: str, count: int) -> list[str]:
    """Each row's label: STATIC or the person's body part (a primitive's name; its ISO/TS
    15066 region is humans.model.body_region of it)."""
    key = f"{kind}_regions"
    return [str(r) for r in log[key]] if key in log else ["unknown"] * count


def _people(log, kind: str, count: int) -> np.ndarray:
    """Each row's person (−1: static); a log without the field: every row a person's."""
    key = f"{kind}_people"
    return np.asarray(log[key], int) if key in log else np.zeros(count, int)


def _part_name(person: int, part: str, people: int) -> str:
    """"left_hand", or "person 1 left_hand" when the run has several people."""
    return f"person {person} {part}" if people > 1 else part


def _row_clearances(V, spheres, cylinders) -> np.ndarray:
    """(Ns + Nc,) the smallest clearance of hull vertices V (Nv, 3) to each row."""
    out = []
    if len(spheres):
        out.append(np.min(np.linalg.norm(spheres[None, :, :3] - V[:, None, :], axis=-1)
                          - spheres[None, :, 3], axis=0))
    if len(cylinders):
        core = _point_segment(V, cylinders[:, 0:3], cylinders[:, 3:6])
        out.append(np.min(np.linalg.norm(core - V[:, None, :], axis=-1) - cylinders[None, :, 6],
                          axis=0))
    return np.concatenate(out) if out else np.zeros(0)


def _point_segment(points, a, b):
    """Closest points on segments [a, b] (..., N, 3) to points (..., V, 3): (..., V, N, 3)."""
    ab = b[..., None, :, :] - a[..., None, :, :]
    ap = points[..., :, None, :] - a[..., None, :, :]
    lam = np.clip(np.sum(ap * ab, axis=-1) / np.maximum(np.sum(ab * ab, axis=-1), 1e-18), 0, 1)
    return a[..., None, :, :] + lam[..., None] * ab


def _contacts(V, spheres, cylinders):
    """(vertex, kind, row, unit normal toward the primitive's core) of every hull vertex V
    (Nv, 3) inside a sphere (Ns, 4) or cylinder (Nc, 7) row."""
    found = []
    for kind, rows in (("sphere", spheres), ("cylinder", cylinders)):
        if len(rows) == 0:
            continue
        if kind == "sphere":
            core = np.broadcast_to(rows[None, :, :3], (len(V), len(rows), 3))
            radius = rows[None, :, 3]
        else:
            core = _point_segment(V, rows[:, 0:3], rows[:, 3:6])
            radius = rows[None, :, 6]
        gap = core - V[:, None, :]                                   # vertex → core (V, N, 3)
        distance = np.linalg.norm(gap, axis=-1)
        for i, j in zip(*np.nonzero(distance - radius < 0)):
            found.append((i, kind, j, gap[i, j] / max(distance[i, j], 1e-12)))
    return found


def clearance_series_oracle(V, walls, spheres, cylinders):
    """Per-sample smallest clearance of hull vertices V (K, Nv, 3) to walls (Nw, 4) and the
    sample's spheres (K, Ns, 4) and cylinders (K, Nc, 7), in numpy: (wall, sphere,
    cylinder) each (K,), +inf without that kind."""
    out = [np.full(len(V), np.inf) for _ in range(3)]
    if len(walls):
        out[0] = np.min(walls[:, 3] - V @ walls[:, :3].T, axis=(1, 2))
    if spheres.shape[1]:
        out[1] = np.min(np.linalg.norm(spheres[:, None, :, :3] - V[:, :, None, :], axis=-1)
                        - spheres[:, None, :, 3], axis=(1, 2))
    if cylinders.shape[1]:
        core = _point_segment(V, cylinders[:, :, 0:3], cylinders[:, :, 3:6])
        out[2] = np.min(np.linalg.norm(core - V[:, :, None, :], axis=-1)
                        - cylinders[:, None, :, 6], axis=(1, 2))
    return tuple(out)


@njit(cache=True)
def _clearance_series(V, walls, spheres, cylinders, wall, sphere, cylinder, contact):
    """clearance_series_oracle into wall, sphere, cylinder (K,), and contact (K,): some
    vertex inside a sphere or cylinder at that sample. Every vertex, every row."""
    for k in range(V.shape[0]):
        best_w = best_s = best_c = np.inf
        for i in range(V.shape[1]):
            x, y, z = V[k, i, 0], V[k, i, 1], V[k, i, 2]
            for w in range(walls.shape[0]):
                best_w = nan_min(best_w, walls[w, 3] - (x * walls[w, 0] + y * walls[w, 1]
                                                        + z * walls[w, 2]))
            for j in range(spheres.shape[1]):
                d0, d1, d2 = spheres[k, j, 0] - x, spheres[k, j, 1] - y, spheres[k, j, 2] - z
                best_s = nan_min(best_s, np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - spheres[k, j, 3])
            for j in range(cylinders.shape[1]):
                a0, a1, a2 = cylinders[k, j, 0], cylinders[k, j, 1], cylinders[k, j, 2]
                b0, b1, b2 = cylinders[k, j, 3] - a0, cylinders[k, j, 4] - a1, cylinders[k, j, 5] - a2
                lam = ((x - a0) * b0 + (y - a1) * b1 + (z - a2) * b2) / max(
                    b0 * b0 + b1 * b1 + b2 * b2, 1e-18)
                lam = min(max(lam, 0.0), 1.0)
                d0, d1, d2 = a0 + lam * b0 - x, a1 + lam * b1 - y, a2 + lam * b2 - z
                best_c = nan_min(best_c, np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - cylinders[k, j, 6])
        wall[k], sphere[k], cylinder[k] = best_w, best_s, best_c
        contact[k] = best_s < 0.0 or best_c < 0.0  # NaN is no contact, as in numpy


def hull_metrics(log, scenario: Scenario) -> dict:
    """Clearances of the hull vertices to every obstacle, and what happens at contact.

    Returns wall/sphere/cylinder_clearance [m] (+inf without that kind), and, where a
    sphere or cylinder contains a hull vertex: contact_time [s], contact_speed (the largest
    speed of a contained vertex toward the primitive's core, i.e. toward the person) [m/s],
    contact_energy (the largest ½ m_eff v_n² there, m_eff = (nᵀ J M⁻¹ Jᵀ n)⁻¹) [J] with
    its contact_human_part (the person's primitive, e.g. left_hand; "person i ..." with
    several people), contact_human_region (that part's ISO/TS 15066 region) and
    contact_robot_region, contact_speed_part (where the speed was largest), contact_parts
    (every touched part, comma-separated), contact_energy_by_region {human region: J}, the
    in_contact sample mask and `series` {kind: per-sample clearance (K,)} for kind wall,
    sphere, cylinder and human (to any person's primitive, static ones left out; +inf
    without people). human_clearance [m]: the smallest hull clearance to any person's
    primitive (+inf without people), at closest_human_part.
    face_miss_bound [m]: how deep a primitive of the run could cut into a hull face between
    vertices unseen (erg_drake.judge.hulls).
    """
    robot = scenario.robot
    kin = _hull_kinematics(robot.payload, robot.payload_kg)
    hulls = kin.hulls
    q, v, t = log["q"], log["v"], log["t"]
    walls = np.asarray(log["walls"], float).reshape(-1, 4)
    spheres, cylinders = log["spheres"], log["cylinders"]
    ns, nc = spheres.shape[1], cylinders.shape[1]
    sphere_regions, cylinder_regions = _regions(log, "sphere", ns), _regions(log, "cylinder", nc)
    sphere_people, cylinder_people = _people(log, "sphere", ns), _people(log, "cylinder", nc)
    people = int(max(np.max(sphere_people, initial=-1), np.max(cylinder_people, initial=-1))) + 1
    person_s, person_c = sphere_people >= 0, cylinder_people >= 0
    only_people = bool(np.all(person_s) and np.all(person_c))
    index = np.clip(np.searchsorted(log["obstacle_t"], t, side="right") - 1, 0, None)
    series = {kind: np.full(len(t), np.inf) for kind in ("wall", "sphere", "cylinder")}
    human_series = np.full(len(t), np.inf)
    in_contact = np.zeros(len(t), dtype=bool)
    contacts = []  # (sample, vertex, primitive kind, primitive index, unit normal toward the person)
    base_depth, base_part = 0.0, ""
    # The fixed base is in no obstacle constraint, and nothing keeps the other links out of
    # it (self-collision is not promised): measured here. panda_link1 sits on it by design.
    not_adjacent = np.concatenate([np.full(len(v), frame != "panda_link1")
                                   for frame, v in zip(hulls.frames, hulls.vertices)])
    frame_of = np.repeat(np.arange(len(hulls.frames)), [len(v) for v in hulls.vertices])
    base_vertices, _ = base_hull()
    base_centre = base_vertices.mean(axis=0)
    base_radius = float(np.max(np.linalg.norm(base_vertices - base_centre, axis=1)))
    for start in range(0, len(t), CHUNK):
        rows = slice(start, min(start + CHUNK, len(t)))
        V = kin.trajectory_positions(q[rows])                      # (c, V, 3)
        near = (np.sum((V - base_centre) ** 2, axis=-1) < base_radius ** 2) & not_adjacent
        if near.any():
            depth = depth_in_base(V[near])
            if depth.max() > base_depth:
                base_depth = float(depth.max())
                base_part = hulls.regions[int(frame_of[np.nonzero(near)[1][int(np.argmax(depth))]])]
        o_s, o_c = spheres[index[rows]], cylinders[index[rows]]    # (c, N, 4 or 7)
        contact = np.zeros(len(V), dtype=bool)
        _clearance_series(V, walls, o_s, o_c, series["wall"][rows], series["sphere"][rows],
                          series["cylinder"][rows], contact)
        if people and only_people:
            human_series[rows] = np.minimum(series["sphere"][rows], series["cylinder"][rows])
        elif people:  # static rows too: the people's own clearance in a second pass
            scratch = [np.full(len(V), np.inf) for _ in range(3)]
            _clearance_series(V, walls[:0], o_s[:, person_s], o_c[:, person_c], *scratch,
                              np.zeros(len(V), dtype=bool))
            human_series[rows] = np.minimum(scratch[1], scratch[2])
        for k in np.flatnonzero(contact):  # rare: the contacts of a sample, in numpy
            for i, kind, j, normal in _contacts(V[k], o_s[k], o_c[k]):
                contacts.append((start + k, i, kind, j, normal))
                in_contact[start + k] = True
    out = {f"{kind}_clearance": float(np.min(values, initial=np.inf))
           for kind, values in series.items()}
    out["series"] = {**series, "human": human_series}
    out["base_penetration"], out["base_penetration_part"] = base_depth, base_part
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    out.update({"contact_time": float(np.sum(in_contact) * dt), "contact_speed": 0.0,
                "contact_energy": 0.0, "contact_human_region": "", "contact_human_part": "",
                "contact_robot_region": "", "contact_speed_part": "", "contact_parts": "",
                "contact_energy_by_region": {}, "in_contact": in_contact,
                "human_clearance": float(np.min(human_series, initial=np.inf)),
                "closest_human_part": ""})
    labels = [(int(p), r) for p, r in zip(sphere_people, sphere_regions)] + \
             [(int(p), r) for p, r in zip(cylinder_people, cylinder_regions)]
    if people and len(t):
        k = int(np.argmin(human_series))
        V = kin.trajectory_positions(q[k:k + 1])[0]
        clearance = _row_clearances(V, spheres[index[k]], cylinders[index[k]])
        clearance[~np.concatenate([person_s, person_c])] = np.inf
        out["closest_human_part"] = _part_name(*labels[int(np.argmin(clearance))], people)
    touched = set()
    smallest = [r for r in np.concatenate([spheres[..., 3].ravel(), cylinders[..., 6].ravel()])
                if r > 0] if ns + nc else []
    out["face_miss_bound"] = face_miss_bound(hulls, min(smallest)) if smallest else 0.0
    by_sample = {}
    for contact in contacts:
        by_sample.setdefault(contact[0], []).append(contact)
    for k, items in by_sample.items():
        velocities, jacobians = kin.velocities_and_jacobians(q[k], v[k])
        M_inv = np.linalg.inv(kin.mass_matrix(q[k]))
        for _, i, kind, j, normal in items:
            v_n = float(velocities[i] @ normal)  # > 0: the robot moves into the person
            m_eff = float(effective_mass(jacobians[i], M_inv, normal))
            energy = 0.5 * m_eff * max(v_n, 0.0) ** 2 if np.isfinite(m_eff) else 0.0
            row = j if kind == "sphere" else ns + j
            part = _part_name(*labels[row], people)
            region = body_region(labels[row][1])
            touched.add(part)
            by_region = out["contact_energy_by_region"]
            by_region[region] = max(by_region.get(region, 0.0), energy)
            if v_n >= out["contact_speed"]:
                out["contact_speed"] = v_n
                out["contact_speed_part"] = part
            if energy >= out["contact_energy"]:
                out["contact_energy"] = energy
                out["contact_human_region"] = region
                out["contact_human_part"] = part
                out["contact_robot_region"] = hulls.regions[hulls.region_of_vertex[i]]
    out["contact_parts"] = ",".join(sorted(touched))
    return out


def model_clearances(log, points) -> dict[str, float]:
    """Clearances [m] of the controller's own body (the log's body_*) to every obstacle."""
    body = logged_body(log)
    t = log["t"]
    walls = np.asarray(log["walls"], float).reshape(-1, 4)
    out = {"model_wall_clearance": (float(np.min(wall_clearance(points, walls, body.point_radii)))
                                    if len(walls) else np.inf)}
    index = np.clip(np.searchsorted(log["obstacle_t"], t, side="right") - 1, 0, None)
    for kind, distances in (("sphere", sphere_distances), ("cylinder", cylinder_distances)):
        rows = log[f"{kind}s"]
        out[f"model_{kind}_clearance"] = (float(np.min(distances(points, rows[index], body)))
                                          if rows.shape[1] else np.inf)
    return out


def run_metrics(log) -> dict[str, float]:
    """Worst usage ratios, margins and clearances over the whole run (plant rate).

    Ratios > 1 and margins/clearances < 0 are violations; clearances are the real hulls'
    (+inf when the run has no obstacle of that kind). Contact figures: `hull_metrics`.
    """
    limits = hardware_limits()
    scenario = scenario_from_log(log)
    q, v, tau = log["q"], log["v"], log["tau"]
    frames = paper_body().point_frames  # its last point is the flange
    _, ee = trajectory_points(kinematic_model(frames), q, v)
    body = logged_body(log)
    points, _ = trajectory_points(ChainModel.from_body(make_panda_plant(), body), q, v)
    out = {
        "torque_usage": float(np.max(np.abs(tau) / limits.tau_max)),
        "joint_speed_usage": float(np.max(np.abs(v) / limits.qd_max)),
        "ee_linear_speed_usage": float(np.max(ee[:, 0]) / limits.ee_linear_speed),
        "ee_angular_speed_usage": float(np.max(ee[:, 1]) / limits.ee_angular_speed),
        "joint_range_margin": float(np.min(np.minimum(q - limits.q_min, limits.q_max - q))),
        "max_ee_speed": float(np.max(ee[:, 0])),
    }
    hull = hull_metrics(log, scenario)
    in_contact = hull.pop("in_contact")
    hull.pop("series")
    by_region = hull.pop("contact_energy_by_region")
    out.update(hull)
    out.update({f"contact_energy_{region}": energy for region, energy in by_region.items()})
    out.update(model_clearances(log, points))
    robot = scenario.robot  # the simulated plant's payload
    energy = kinetic_energy(dynamic_model(robot.payload, robot.payload_kg, frames,
                                          PlantMismatch.of(robot)), q, v)
    out["max_kinetic_energy"] = float(np.max(energy))
    # Merckaert et al.'s claim for moving obstacles: at contact the robot is (nearly) at rest.
    out["max_kinetic_energy_in_contact"] = float(np.max(energy[in_contact], initial=0.0))
    out["max_joint_speed_in_contact"] = float(np.max(np.linalg.norm(v[in_contact], axis=1),
                                                     initial=0.0))
    out["contact_limit_ratio"] = max(
        [e / energy_limit(r) for r, e in by_region.items()], default=0.0)
    out.update(task_metrics(log))
    out["violations"] = [name for name, depth in _depths(out, "").items() if depth > 0]
    return out


TASK_TOLERANCE = 0.03  # [rad] ‖q − q_r‖∞ at which a reference counts as reached


def task_metrics(log) -> dict[str, float]:
    """task_time [s]: from the last change of the governor's target q_r until the arm is
    within TASK_TOLERANCE of it (NaN if never within the run); failsafe_ticks: ERG ticks
    spent braking (erg_drake.erg.failsafe). Empty without a governor."""
    if "q_r" not in log:
        return {}
    t, q, t_r, q_r = log["t"], log["q"], log["erg_t"], log["q_r"]
    changes = np.nonzero(np.any(np.abs(np.diff(q_r, axis=0)) > 1e-9, axis=1))[0]
    t_last = float(t_r[changes[-1] + 1]) if len(changes) else float(t_r[0])
    after = t >= t_last - 1e-9
    within = np.max(np.abs(q[after] - q_r[-1]), axis=1) < TASK_TOLERANCE
    names = [str(n) for n in log["erg_diagnostic_names"]]
    braking = (log["erg_diagnostics"][:, names.index("braking")] > 0 if "braking" in names
               else np.zeros(len(t_r), bool))
    return {"task_time": float(t[after][np.argmax(within)] - t_last) if within.any() else np.nan,
            "failsafe_ticks": float(np.sum(braking))}


# run_metrics violation name -> the ERG term (Merckaert et al. eq. 33) that enforces it.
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


OBSTACLE_CONSTRAINTS = ("wall", "sphere", "cylinder")


def _depths(m: dict, clearance_prefix: str) -> dict[str, float]:
    return {
        "torque": m["torque_usage"] - 1, "joint_speed": m["joint_speed_usage"] - 1,
        "ee_linear_speed": m["ee_linear_speed_usage"] - 1,
        "ee_angular_speed": m["ee_angular_speed_usage"] - 1,
        "joint_range": -m["joint_range_margin"],
        **{o: -m[f"{clearance_prefix}{o}_clearance"] for o in OBSTACLE_CONSTRAINTS}}


def promised_depths(m: dict, scenario: Scenario) -> dict[str, float]:
    """For each constraint the run's controller promises, by how much it was exceeded
    (> 0: violated; units as in run_metrics). Obstacle clearances are the real hulls' when
    the controller's body contains them (robot.body: franka) and the paper chain's (what
    that controller models) with robot.body: paper."""
    prefix = "model_" if scenario.robot.body == "paper" else ""
    enforced = enforced_constraints(scenario)
    return {c: d for c, d in _depths(m, prefix).items() if c in enforced}


def enforced_violations(m: dict, scenario: Scenario) -> list[str]:
    """The violated constraints the run's controller promises (`promised_depths` > 0)."""
    return [c for c, depth in promised_depths(m, scenario).items() if depth > 0]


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
    """Joseph et al.'s promises on a braking-QP run (braking ticks, 1 kHz).

    box_excess_command: max over ticks of |q̇_cmd| − |q̇_brake| (<= 0: every command in the
    safe box of eq. 6); box_excess_measured: the same for the measured q̇ at the tick;
    speed_at_contact: the largest ‖q̇‖ at any tick where the true separation is 0 (with
    obstacle-sensing faults the controller's own d_s can be 0 while the human is far);
    box_active_ticks: ticks where a joint's command sits on a bound of the box that is
    tighter than the hardware limit and open (0 < |q̇_brake,i| < q̇_max,i): the box, not the
    task, decides that joint's speed (Joseph et al. Fig. 6 ②); max/final_tracking_error [m].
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
