"""Seeded random static-obstacle scenarios for safety checks and sweeps.

Each case starts from the paper's initial configuration with walls, spheres and cylinders
placed so that the initial configuration is admissible (every capsule of the scenario's
body clears every obstacle by at least `min_clearance`), and a sequence of random joint-step references,
some outside the joint range and many behind obstacles (steady-state inadmissible).
"""

from __future__ import annotations

import copy

import numpy as np

from erg_drake.obstacles.geometry import ObstacleSet, cylinder_distances, sphere_distances
from erg_drake.model.hull_files import base_hull
from erg_drake.humans.config import human_model, make_motion
from erg_drake.humans.model import tracked_primitives
from erg_drake.model.chain import ChainModel, point_jacobians
from erg_drake.model.body import paper_body, robot_body
from erg_drake.model.robot import NUM_JOINTS, make_panda_plant, panda_limits
from erg_drake.resources import diagrams_dir
from erg_drake.schema import (
    Cylinder, HumanApproach, HumanConfig, HumanStanding, Pose, Reference, Scenario, Sphere, Wall)
from erg_drake.schema.robot import UncertaintyConfig
from erg_drake.scenario.validate import fixed_base_depths, validate


def _one(kind: str, row) -> ObstacleSet:
    """An ObstacleSet of one sphere (kind "spheres") or cylinder row."""
    rows = np.asarray(row, float)[None]
    none = {"walls": np.zeros((0, 4)), "spheres": np.zeros((0, 4)), "cylinders": np.zeros((0, 7))}
    return ObstacleSet(**{**none, kind: rows})


def _flange(chain: ChainModel, q) -> np.ndarray:
    """The flange position [m] (the paper chain's last point)."""
    return point_jacobians(chain, q)[0][-1]


def random_static_case(base: Scenario, seed: int, *, min_clearance: float = 0.03,
                       duration: float = 3.0) -> Scenario:
    """A copy of `base` (controller, ERG parameters) with random obstacles and references."""
    rng = np.random.default_rng(seed)
    scenario = copy.deepcopy(base)
    scenario.name = f"{base.name}_random_{seed}"
    scenario.duration = duration
    body = robot_body(scenario.robot)
    q0 = np.asarray(scenario.robot.initial_q, float)
    P, _ = point_jacobians(ChainModel.from_body(make_panda_plant(), body), q0)
    chain = ChainModel.from_body(make_panda_plant(), paper_body())
    reach = _flange(chain, q0)

    limits = panda_limits(make_panda_plant())
    span = limits.q_max - limits.q_min
    references = []
    t = 0.0
    for _ in range(rng.integers(1, 4)):
        t += rng.uniform(0.1, duration / 2)
        if t >= duration:
            break
        # Uniform over the joint range widened by 10 % on each side: some joints outside.
        q = limits.q_min - 0.1 * span + rng.uniform(size=7) * 1.2 * span
        references.append(Reference(t=float(t), q=q.tolist()))
    # Obstacles are aimed at the straight path from the initial end point of the arm to
    # where the references would take it, so most references are (partly) blocked.
    targets = [_flange(chain, np.clip(r.q, limits.q_min, limits.q_max)) for r in references]

    def aim():
        target = targets[rng.integers(len(targets))] if targets else reach
        return reach + rng.uniform(0.2, 1.0) * (target - reach) + rng.normal(size=3) * 0.08

    base_vertices, _ = base_hull()
    walls = []
    for _ in range(rng.integers(0, 3)):
        normal = rng.normal(size=3)
        normal[2] *= 0.3  # mostly vertical walls, some tilted
        normal /= np.linalg.norm(normal)
        offset = float(np.max(P @ normal + body.point_radii)) + rng.uniform(min_clearance, 0.35)
        # Clear of the fixed base too (no world cuts it: scenario.validate), the draw kept.
        offset = max(offset, float(np.max(base_vertices @ normal)) + min_clearance)
        walls.append(Wall(normal=normal.tolist(), offset=offset))

    def placed(make, distances, kind):
        for _ in range(100):
            rows = make()
            if (np.min(distances(P, rows[None], body)) >= min_clearance
                    and fixed_base_depths(_one(kind, rows))[kind][0] <= -min_clearance):
                return rows
        return None

    spheres = []
    for _ in range(rng.integers(0, 3)):
        def make_sphere():
            return np.array([*aim(), rng.uniform(0.05, 0.15)])
        rows = placed(make_sphere, sphere_distances, "spheres")
        if rows is not None:
            spheres.append(Sphere(center=rows[:3].tolist(), radius=float(rows[3])))

    cylinders = []
    for _ in range(rng.integers(0, 3)):
        def make_cylinder():
            middle = aim()
            axis = rng.normal(size=3)
            axis *= rng.uniform(0.1, 0.3) / np.linalg.norm(axis)
            return np.array([*(middle - axis), *(middle + axis), rng.uniform(0.03, 0.08)])
        rows = placed(make_cylinder, cylinder_distances, "cylinders")
        if rows is not None:
            cylinders.append(Cylinder(p0=rows[:3].tolist(), p1=rows[3:6].tolist(),
                                      radius=float(rows[6])))

    scenario.obstacles.walls = walls
    scenario.obstacles.spheres = spheres
    scenario.obstacles.cylinders = cylinders

    scenario.references = references
    validate(scenario, source=scenario.name)
    return scenario


def random_human_approach_case(base: Scenario, seed: int, *, duration: float = 5.0) -> Scenario:
    """`base` with one fast arm approach that ends inside the robot's links.

    A standing person 0.9–1.2 m from the base, facing it from a random direction, thrusts
    the whole arm and head toward the flange at a random peak speed of 1.6–2.0 m/s (ISO
    13855 walking speed to a fast arm motion) and far enough that the wrist passes 5–15 cm
    beyond it: faster than the robot can evade, so contact is expected.
    """

    rng = np.random.default_rng(seed)
    scenario = copy.deepcopy(base)
    scenario.name = f"{base.name}_contact_{seed}"
    scenario.duration = duration
    flange = _flange(ChainModel.from_body(make_panda_plant(), paper_body()),
                     np.asarray(scenario.robot.initial_q, float))
    angle = rng.uniform(-np.pi / 2, np.pi / 2)
    outward = np.array([np.cos(angle), np.sin(angle), 0.0])
    shoulder = flange + outward * rng.uniform(0.9, 1.2)
    shoulder[2] = flange[2] + rng.uniform(-0.05, 0.1)
    # The arm of standing_human reaches 0.57 m along `facing`; aim the wrist past the flange.
    reach = 0.57
    travel = np.linalg.norm(shoulder[:2] - flange[:2]) - reach + rng.uniform(0.05, 0.15)
    scenario.humans = [HumanConfig(
        standing=HumanStanding(shoulder=shoulder.tolist(), facing=(-outward).tolist()),
        approaches=[HumanApproach(t_start=0.5, direction=(-outward).tolist(), distance=float(travel),
                                  speed=float(rng.uniform(1.6, 2.0)), hold=1.0, retreat_speed=0.5)])]
    validate(scenario, source=scenario.name)
    return scenario


def random_braking_approach_case(base: Scenario, seed: int, *, duration: float = 9.0) -> Scenario:
    """`base` (a braking_qp scenario) with one walking approach into the workspace and back.

    Random direction (in front of the robot, ±70°), start 2.5–3.5 m from the base, peak
    speed 1.0–2.0 m/s; the controller's v_h is set to 2.0 m/s so that it bounds the human.
    """

    rng = np.random.default_rng(seed)
    scenario = copy.deepcopy(base)
    scenario.name = f"{base.name}_approach_{seed}"
    scenario.duration = duration
    scenario.braking.human_speed = 2.0
    angle = rng.uniform(-1.2, 1.2)
    outward = np.array([np.cos(angle), np.sin(angle), 0.0])
    start = rng.uniform(2.5, 3.5)
    shoulder = outward * start + np.array([0.0, 0.0, 1.4])
    speed = float(rng.uniform(1.0, 2.0))
    scenario.humans = [HumanConfig(
        standing=HumanStanding(shoulder=shoulder.tolist(), facing=(-outward).tolist(),
                               arm_direction=[0.0, 0.0, -1.0]),
        approaches=[HumanApproach(t_start=0.5, direction=(-outward).tolist(),
                                  distance=float(start - 0.9), speed=speed, hold=1.5,
                                  retreat_speed=1.0)])]
    validate(scenario, source=scenario.name)
    return scenario


# Joint configurations of the study's joint-step tasks (exp. 1's, and the paper's q0).
_TASK_CONFIGURATIONS = (
    (0.72, 0.21, 0.05, -2.47, -0.07, 2.69, 0.75),
    (0.18, 0.24, -0.85, -1.64, 0.14, 1.81, 0.85),
    (0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966,
     0.7853981633974483),
    (-0.6, 0.1, 0.3, -2.0, 0.1, 2.2, 0.6),
)
# Placements of the recorded box lift (yaw [deg], x, y [m]) where the recorded arm reaches
# 0–6 cm into the robot's hulls at q0 and starts >= 0.2 m away (measured on the recording).
BOX_LIFT_PLACEMENTS = ((0, -0.3, 0.1), (0, 0.4, 0.0), (90, -0.2, -0.4), (90, 0.5, 0.3),
                       (180, 0.0, -0.1), (180, 0.5, -0.1), (270, -0.1, -0.2), (270, 0.4, 0.2))
STUDY_LEADS = ("head", "hand", "arm")


def _task(rng, scenario, chain):
    """Two references (joint steps or flange poses) at 0.3 s and 3.0 s; the flange positions
    along the task (where the people aim)."""
    q0 = np.asarray(scenario.robot.initial_q, float)
    if rng.random() < 0.5:
        picks = rng.choice(len(_TASK_CONFIGURATIONS), size=2, replace=False)
        configurations = [np.asarray(_TASK_CONFIGURATIONS[i], float) for i in picks]
        scenario.references = [Reference(t=t, q=c.tolist()) for t, c in zip((0.3, 3.0), configurations)]
        return "joint_steps", [_flange(chain, q) for q in [q0] + configurations]
    targets = [np.array([rng.uniform(0.35, 0.6), rng.uniform(-0.35, 0.35), rng.uniform(0.25, 0.6)])
               for _ in range(2)]
    scenario.references = [Reference(t=t, pose=Pose(xyz=p.round(3).tolist(), rpy_deg=[180.0, 0.0, 0.0]))
                           for t, p in zip((0.3, 3.0), targets)]
    return "pose", [_flange(chain, q0)] + targets


def _scripted_person(rng, aim, lead, speed):
    """A standing person whose `lead` (head, hand or arm) passes 5–15 cm beyond `aim`."""
    angle = rng.uniform(-np.pi, np.pi)
    outward = np.array([np.cos(angle), np.sin(angle), 0.0])
    facing = -outward
    gap = rng.uniform(0.5, 0.9)  # the leading point's start distance from the aim
    overshoot = rng.uniform(0.05, 0.15)
    if lead == "head":  # leaning in head first, the arm hanging
        head = aim + outward * gap
        right = np.cross(facing, [0.0, 0.0, 1.0])
        shoulder = head - np.array([0.0, 0.0, 0.28]) + 0.19 * right
        standing = HumanStanding(shoulder=shoulder.tolist(), facing=facing.tolist(),
                                 arm_direction=[0.0, 0.0, -1.0])
    else:  # reaching: the arm straight at the aim, the hand leading with "hand"
        reach = 0.57 + (0.08 if lead == "hand" else 0.0)
        shoulder = aim + outward * (gap + reach)
        shoulder[2] += rng.uniform(-0.05, 0.05)
        standing = HumanStanding(shoulder=shoulder.tolist(), facing=facing.tolist(),
                                 hand=lead == "hand")
    return HumanConfig(standing=standing, approaches=[HumanApproach(
        t_start=float(rng.uniform(0.2, 4.0)), direction=facing.tolist(),
        distance=float(gap + overshoot), speed=float(speed), hold=0.5, retreat_speed=1.0)])


def _clear_at_start(human: HumanConfig, points, body, clearance: float) -> bool:
    """The person's primitives at t = 0 clear the robot's capsules by `clearance` [m]."""
    motion = make_motion(human, source="study", field="human")
    spheres, cylinders, _ = tracked_primitives(motion.sample(np.array([0.0])), human_model(human))
    d = [np.min(sphere_distances(points, spheres[0], body), initial=np.inf),
         np.min(cylinder_distances(points, cylinders[0], body), initial=np.inf)]
    return min(d) >= clearance


def _task_case(base: Scenario, seed: int, duration: float):
    """The seeded start of a human case: (rng, a copy of `base` with `_task`'s references,
    the task's name, its flange positions, the robot's body and its points at q0)."""
    rng = np.random.default_rng(seed)
    scenario = copy.deepcopy(base)
    scenario.duration = duration
    chain = ChainModel.from_body(make_panda_plant(), paper_body())
    task, flanges = _task(rng, scenario, chain)
    body = robot_body(scenario.robot)
    points, _ = point_jacobians(ChainModel.from_body(make_panda_plant(), body),
                                np.asarray(scenario.robot.initial_q, float))
    return rng, scenario, task, flanges, body, points


def _aimed_person(rng, flanges, points, body, speeds):
    """(a `_scripted_person` aimed at a flange position of the task or between two, its
    lead): peak speed uniform in `speeds`; drawn again (up to 20 times) while it starts
    within 10 cm of the robot."""
    for _ in range(20):
        k = int(rng.integers(len(flanges)))
        aim = flanges[k] if rng.random() < 0.6 else 0.5 * (flanges[k] + flanges[-1])
        aim = aim + rng.uniform(-0.05, 0.05, 3)
        lead = STUDY_LEADS[int(rng.integers(len(STUDY_LEADS)))]
        person = _scripted_person(rng, aim, lead, rng.uniform(*speeds))
        if _clear_at_start(person, points, body, 0.10):
            break
    return person, lead


def random_human_task_case(base: Scenario, seed: int, *, duration: float = 10.0) -> Scenario:
    """`base` (an ERG scenario) with a task and one or two people reaching into its path.

    The task (`_task`): two joint steps or two flange poses, at 0.3 s and 3.0 s. One person
    (two in 35 % of the cases): a scripted one leaning in head first, or reaching with the
    hand or the arm, at a peak speed of 1.6–2.5 m/s from any direction around the robot,
    aimed at the flange's start, one of the task's targets, or between them, starting
    0.2–4 s in; or, in every eighth case, the recorded box lift at one of
    BOX_LIFT_PLACEMENTS. Placements whose primitives start within 10 cm of the robot are
    drawn again. The case's name says what it is: <base>_<seed>_<task>_<people>p_<leads>."""
    rng, scenario, task, flanges, body, points = _task_case(base, seed, duration)
    people, leads = [], []
    count = 2 if rng.random() < 0.35 else 1
    if seed % 8 == 7:
        yaw, x, y = BOX_LIFT_PLACEMENTS[int(rng.integers(len(BOX_LIFT_PLACEMENTS)))]
        people.append(HumanConfig(
            file=str(diagrams_dir() / "data/humans/upper_limb_box_lift.c3d"),
            mapping=str(diagrams_dir() / "data/humans/upper_limb_box_lift.markers.yaml"), rpy_deg=[0.0, 0.0, float(yaw)],
            xyz=[float(x), float(y), 0.0], time_offset=float(rng.uniform(0.0, 1.0))))
        leads.append(f"box-lift-{yaw}")
    while len(people) < count:
        person, lead = _aimed_person(rng, flanges, points, body, (1.6, 2.5))
        people.append(person)
        leads.append(lead)
    scenario.humans = people
    scenario.name = f"{base.name}_{seed}_{task}_{len(people)}p_{'+'.join(leads)}"
    validate(scenario, source=scenario.name)
    return scenario


# The shipped scenarios whose recorded people the certification family places at random.
RECORDED_TRIALS = ("hrc_hammering", "hrc_handover", "hrc_pick_place_close", "hrc_stacking_bvh")


def _recorded_person(rng, name: str, points, body) -> HumanConfig | None:
    """The whole recorded person of a shipped hrc scenario, turned about the robot's base by
    a random yaw, moved up to 0.15 m and started 0–20 s into its recording; None if 20 such
    placements all start within 10 cm of the robot."""
    from erg_drake.scenario.load import load_scenario

    shipped = load_scenario(diagrams_dir() / f"{name}.yaml").humans[0]
    for _ in range(20):
        person = copy.deepcopy(shipped)
        yaw = rng.uniform(-np.pi, np.pi)
        c, s = np.cos(yaw), np.sin(yaw)
        x, y, z = shipped.xyz
        shift = rng.uniform(-0.15, 0.15, 2)
        person.xyz = [float(c * x - s * y + shift[0]), float(s * x + c * y + shift[1]), float(z)]
        # rpy_deg: fixed-axis roll, pitch, yaw, so a turn about world z adds to the yaw.
        person.rpy_deg = [shipped.rpy_deg[0], shipped.rpy_deg[1],
                          float(shipped.rpy_deg[2] + np.degrees(yaw))]
        person.time_offset = float(rng.uniform(0.0, 20.0))
        if _clear_at_start(person, points, body, 0.10):
            return person
    return None


def _sensing_faults(rng, scenario: Scenario) -> str:
    """Obstacle-sensing faults inside the bounds the controllers are told (faults.*): a
    capture every 10–33 ms, 0–50 ms latency, σ 0–1 cm noise (accuracy 4σ), 0–20 % captures
    lost. Returns a short label."""
    f = scenario.faults
    f.obstacle_period = float(rng.uniform(0.01, 0.033))
    f.obstacle_latency = float(rng.uniform(0.0, 0.05))
    f.obstacle_noise = float(rng.uniform(0.0, 0.01))
    f.obstacle_drop_rate = float(rng.uniform(0.0, 0.2))
    f.obstacle_seed = int(rng.integers(1 << 30))
    f.obstacle_speed_bound = max(f.obstacle_speed_bound, scenario.erg.human_safety.speed)
    return "sensing"


def random_certify_human_case(base: Scenario, seed: int, *, duration: float = 10.0) -> Scenario:
    """`base` (an ERG scenario) with a task (`_task`) and one or two people (two in 35 %):
    each a scripted person (`_scripted_person`: head first, hand or arm, from any side,
    at a peak speed drawn up to erg.human_safety.speed, the v_h the governor assumes) or,
    one in four, a recorded whole person of RECORDED_TRIALS placed at random
    (`_recorded_person`); in half the cases, sensing faults within their stated bounds
    (`_sensing_faults`). The name says what it is:
    <base>_<seed>_<task>_<people>p_<leads>[_sensing]."""
    rng, scenario, task, flanges, body, points = _task_case(base, seed, duration)
    v_h = scenario.erg.human_safety.speed
    people, leads = [], []
    count = 2 if rng.random() < 0.35 else 1
    while len(people) < count:
        if rng.random() < 0.25:
            name = RECORDED_TRIALS[int(rng.integers(len(RECORDED_TRIALS)))]
            person = _recorded_person(rng, name, points, body)
            if person is not None:
                people.append(person)
                leads.append(name.removeprefix("hrc_"))
                continue
        person, lead = _aimed_person(rng, flanges, points, body, (1.0, v_h))
        people.append(person)
        leads.append(lead)
    scenario.humans = people
    faults = f"_{_sensing_faults(rng, scenario)}" if rng.random() < 0.5 else ""
    scenario.name = f"{base.name}_{seed}_{task}_{len(people)}p_{'+'.join(leads)}{faults}"
    validate(scenario, source=scenario.name)
    return scenario


def draw_plant(scenario: Scenario, rng, scale: float = 1.0) -> None:
    """Gives `scenario`'s simulated plant (not the controller's model) a plant drawn from
    robot.uncertainty (its defaults if null), each bound times `scale` (2: beyond the set):
    an unknown tool uniform in the mass interval at a point uniform in its ball, every
    link's mass and inertia uniform within ±ε, Gaz et al.'s friction times a factor
    uniform in [0, friction_scale], an actuation delay of 0..actuation_delay_steps
    periods and measurement noise with σ uniform up to noise_q, noise_v."""
    u = scenario.robot.uncertainty or UncertaintyConfig()
    r, f = scenario.robot, scenario.faults
    low, high = (scale * x for x in u.extra_mass_kg)
    r.tool_kg = float(rng.uniform(low, high))
    direction = rng.normal(size=3)
    offset = direction / np.linalg.norm(direction) * scale * u.extra_mass_radius \
        * rng.uniform() ** (1 / 3)
    r.tool_at = (np.asarray(u.extra_mass_centre, float) + offset).tolist()
    error = min(scale * u.link_mass_error, 0.9)
    r.link_mass_scale = rng.uniform(1 - error, 1 + error, NUM_JOINTS).tolist()
    f.friction = True
    f.friction_scale = float(rng.uniform(0.0, scale * u.friction_scale))
    f.actuation_delay_steps = int(rng.integers(0, int(round(scale * u.actuation_delay_steps)) + 1))
    f.noise_q = float(rng.uniform(0.0, scale * u.noise_q))
    f.noise_v = float(rng.uniform(0.0, scale * u.noise_v))
    f.noise_seed = int(rng.integers(1 << 30))


def random_uncertain_static_case(base: Scenario, seed: int, *, scale: float = 1.0,
                                 duration: float = 3.0) -> Scenario:
    """random_static_case's case `seed` (the same obstacles and references) on a plant
    drawn from robot.uncertainty (`draw_plant`; `scale` 2: beyond the set), the controller
    keeping its model. The name says the tool's mass and the largest link error."""
    scenario = random_static_case(base, seed, duration=duration)
    rng = np.random.default_rng([seed, 25])
    draw_plant(scenario, rng, scale)
    link = max(abs(x - 1.0) for x in scenario.robot.link_mass_scale)
    scenario.name = (f"{scenario.name}_plant{'_outside' if scale > 1 else ''}"
                     f"_tool{scenario.robot.tool_kg:.2f}kg_links{link:.2f}")
    validate(scenario, source=scenario.name)
    return scenario


def random_uncertain_static_outside_case(base: Scenario, seed: int, *,
                                         duration: float = 3.0) -> Scenario:
    """random_uncertain_static_case with every bound of the set doubled: where the
    promises stop."""
    return random_uncertain_static_case(base, seed, scale=2.0, duration=duration)
