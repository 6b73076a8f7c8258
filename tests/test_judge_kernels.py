"""The judge's fast paths against its plain ones: hull vertex positions (batched against one
pydrake pose at a time) and the per-sample clearance series (compiled against numpy); and
what the judge measures (hull_metrics) against an independent reading of Franka's hulls
(the OBJ files as tests/test_body.py reads and places them) and pydrake's kinematics."""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from erg_drake.judge import metrics
from erg_drake.judge.hulls import HullKinematics, robot_hulls
from erg_drake.model.robot import make_panda_plant
from erg_drake.resources import diagrams_dir
from erg_drake.scenario.load import load_scenario
from test_body import PAYLOADS, regions, transformed

Q0 = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])


@pytest.fixture(scope="module")
def kinematics():
    return HullKinematics(make_panda_plant(payload="franka_hand_0p7kg"),
                          robot_hulls("franka_hand_0p7kg"))


def test_trajectory_positions_are_the_per_sample_positions(kinematics, rng):
    Q = rng.uniform(-2.0, 2.0, size=(12, 7))
    batched = kinematics.trajectory_positions(Q)
    for k, q in enumerate(Q):
        np.testing.assert_allclose(batched[k], kinematics.positions(q), rtol=0, atol=1e-12)
    assert kinematics.trajectory_positions(Q[:0]).shape == (0, kinematics.hulls.num_vertices, 3)


def test_compiled_clearance_series_equals_numpy(kinematics, rng):
    """Walls, spheres and cylinders (one set per sample, a degenerate cylinder among them)
    near the hulls, some cutting into them: the same minima per sample, and the samples
    with a vertex inside a primitive flagged."""
    V = kinematics.trajectory_positions(rng.uniform(-2.0, 2.0, size=(20, 7)))
    K = len(V)
    near = V[np.arange(K)[:, None], rng.integers(V.shape[1], size=(K, 3))]
    spheres = np.concatenate([near[:, :2] + rng.normal(scale=0.1, size=(K, 2, 3)),
                              rng.uniform(0.02, 0.1, (K, 2, 1))], axis=-1)
    axis = near[:, 2:] + rng.normal(scale=0.1, size=(K, 1, 3))
    cylinders = np.concatenate([axis, axis + rng.normal(scale=0.3, size=(K, 1, 3)),
                                rng.uniform(0.02, 0.1, (K, 1, 1))], axis=-1)
    cylinders = np.concatenate([cylinders, np.concatenate(
        [axis, axis, np.full((K, 1, 1), 0.05)], axis=-1)], axis=1)  # a point "cylinder"
    normal = rng.normal(size=(2, 3))
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    walls = np.column_stack([normal, rng.uniform(0.2, 0.8, 2)])
    for w, s, c in ((walls, spheres, cylinders), (walls[:0], spheres[:, :0], cylinders),
                    (walls, spheres, cylinders[:, :0])):
        out = [np.empty(K) for _ in range(3)]
        contact = np.zeros(K, dtype=bool)
        metrics._clearance_series(V, w, s, c, *out, contact)
        for got, want in zip(out, metrics.clearance_series_oracle(V, w, s, c)):
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(contact, (out[1] < 0) | (out[2] < 0))
        assert all(bool(metrics._contacts(V[k], s[k], c[k])) == contact[k] for k in range(K))
    assert 0 < contact.sum() < K  # both kinds of sample were compared


def reference_vertices(plant, context, payload, q):
    """Every hull vertex of the moving robot in the world at q: (V, 3) and each one's frame
    name, from the OBJ files and the hand's and payload's parts as tests/test_body.py
    builds them; the base (panda_link0) stands on its mounting and is not judged."""
    plant.SetPositions(context, q)
    points, frames = [], []
    for _, frame, parts, _ in regions(payload):
        if frame == "panda_link0":
            continue
        X = plant.GetFrameByName(frame).CalcPoseInWorld(context)
        for part in parts:
            points.append(transformed(X, part))
            frames += [frame] * len(part)
    return np.vstack(points), frames


def judged(scenario, q, v, walls=np.zeros((0, 4)), spheres=None, regions_=("head",)):
    """hull_metrics of a log holding the samples q, v (K, 7) and the given obstacles."""
    K = len(q)
    log = {"t": np.arange(K) * 1e-3, "q": q, "v": v, "walls": walls, "obstacle_t": np.zeros(1),
           "spheres": np.zeros((1, 0, 4)) if spheres is None else spheres[None],
           "cylinders": np.zeros((1, 0, 7)), "sphere_regions": np.array(regions_),
           "cylinder_regions": np.array([], dtype=str)}
    return metrics.hull_metrics(log, scenario)


def scenario_with(payload):
    scenario = load_scenario(diagrams_dir() / "exp1_obstacle_free.yaml")
    scenario.robot.payload = payload
    return scenario


@pytest.mark.parametrize("payload", PAYLOADS)
def test_the_judge_measures_every_hull_of_the_robot(payload, rng):
    """A wall's clearance as the judge gives it is the independent hull list's own, d − max
    n·p over every vertex of every link, hand, finger (closed and open) and payload part, for
    walls all round at random configurations."""
    scenario = scenario_with(payload)
    plant = make_panda_plant(payload=payload)
    context = plant.CreateDefaultContext()
    Q = Q0 + rng.uniform(-1.5, 1.5, (4, 7))
    vertices = [reference_vertices(plant, context, payload, q)[0] for q in Q]
    normals = np.vstack([np.eye(3), -np.eye(3), rng.normal(size=(24, 3))])
    for normal in normals / np.linalg.norm(normals, axis=1)[:, None]:
        series = judged(scenario, Q, np.zeros_like(Q), walls=np.array([[*normal, 0.0]]))["series"]
        expected = [-np.max(V @ normal) for V in vertices]
        np.testing.assert_allclose(series["wall"], expected, rtol=0, atol=1e-9,
                                   err_msg=f"normal {normal.round(3)}")


def test_contact_speed_and_energy_by_hand(rng):
    """A sphere that holds one hull vertex p of a moving arm: the contact speed is p's velocity
    toward the sphere's centre, J_p q̇ · n (pydrake's Jacobian of that point), and with q̇ =
    M⁻¹J_pᵀn (the motion that puts all its kinetic energy along n) the contact energy
    ½ m_eff v_n² is the arm's whole kinetic energy ½ q̇ᵀMq̇."""
    payload = "franka_hand_0p7kg"
    scenario = scenario_with(payload)
    plant = make_panda_plant(payload=payload)
    context = plant.CreateDefaultContext()
    checked = 0
    while checked < 4:
        q = Q0 + rng.uniform(-0.8, 0.8, 7)
        V, frames = reference_vertices(plant, context, payload, q)
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        i = int(np.argmax(V @ n))  # the vertex farthest along n: the only one inside
        if frames[i] in ("panda_link0", "panda_link1"):
            continue  # a point the arm's motion hardly moves
        checked += 1
        frame = plant.GetFrameByName(frames[i])
        X = frame.CalcPoseInWorld(context)
        J = plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, frame, X.inverse() @ V[i], plant.world_frame(),
            plant.world_frame())
        M = plant.CalcMassMatrix(context)
        qd = np.linalg.solve(M, J.T @ n)
        qd *= 0.3 / np.linalg.norm(J @ qd)  # 0.3 m/s along n
        radius = 0.2
        sphere = np.array([[*(V[i] + n * (radius - 1e-6)), radius]])
        m = judged(scenario, np.stack([q, q]), np.stack([qd, qd]), spheres=sphere)
        assert m["contact_time"] > 0
        assert m["contact_speed"] == pytest.approx(float(n @ J @ qd), rel=1e-6)
        assert m["contact_energy"] == pytest.approx(0.5 * qd @ M @ qd, rel=1e-6)
        assert m["contact_human_region"] == "head"


def test_the_human_series_is_the_clearance_to_the_people_alone():
    """hull_metrics' series["human"]: per sample, the hulls' clearance to the people's
    primitives, a nearer static sphere left out (what a robot–person plot draws); +inf
    without people."""
    scenario = scenario_with("flange_mass_2p5kg")
    q = np.tile(Q0, (3, 1))
    V = metrics._hull_kinematics(scenario.robot.payload, scenario.robot.payload_kg) \
        .trajectory_positions(q[:1])[0]
    top = V[np.argmax(V[:, 2])]
    spheres = np.array([[*(top + [0, 0, 0.2]), 0.05], [*(top + [0, 0, 0.6]), 0.1]])  # static, head
    log = {"t": np.arange(3) * 1e-3, "q": q, "v": np.zeros_like(q), "walls": np.zeros((0, 4)),
           "obstacle_t": np.zeros(1), "spheres": spheres[None], "cylinders": np.zeros((1, 0, 7)),
           "sphere_regions": np.array(["static", "head"]), "cylinder_regions": np.array([], dtype=str),
           "sphere_people": np.array([-1, 0]), "cylinder_people": np.array([], dtype=int)}
    m = metrics.hull_metrics(log, scenario)
    to_person = np.min(np.linalg.norm(V - spheres[1, :3], axis=1)) - 0.1
    np.testing.assert_allclose(m["series"]["human"], to_person, rtol=0, atol=1e-12)
    assert m["human_clearance"] == pytest.approx(to_person, abs=1e-12)
    assert np.all(m["series"]["sphere"] < m["series"]["human"] - 0.1)  # the static one is nearer
    alone = dict(log, sphere_people=np.array([-1, -1]))
    assert np.all(np.isinf(metrics.hull_metrics(alone, scenario)["series"]["human"]))


def test_the_judge_reports_how_deep_the_moving_hulls_reach_into_the_fixed_base():
    """Against the independent hull list: vertices of every moving part but panda_link1
    (which stands on the base) inside the base's hull — a Delaunay test, not the face
    planes — and the deepest one's distance to the hull's faces."""
    from scipy.spatial import ConvexHull, Delaunay
    from test_body import read_obj as base_part

    payload = "franka_hand_0p7kg"
    scenario = scenario_with(payload)
    plant = make_panda_plant(payload=payload)
    context = plant.CreateDefaultContext()
    folded = np.array([[0.0, 1.66, 0.0, -2.43, 0.0, 1.5, 0.785],  # the wrist beside the base
                       [1.5, 1.7, 0.0, -2.6, 0.0, 1.5, 0.785],
                       [0.0, 1.7, 0.0, -2.7, 0.0, 3.0, 0.785]])
    Q = np.vstack([Q0, folded])
    base = base_part("link0")
    inside, faces = Delaunay(base), ConvexHull(base).equations
    expected = []
    for q in Q:
        V, frames = reference_vertices(plant, context, payload, q)
        V = V[np.array([f != "panda_link1" for f in frames])]
        deep = V[inside.find_simplex(V) >= 0]
        expected.append(np.max(-(deep @ faces[:, :3].T + faces[:, 3]).max(axis=1), initial=0.0))
    assert expected[0] == 0.0 and max(expected) > 0.01  # q0 clear; a fold reaches in
    for k, q in enumerate(Q):
        m = judged(scenario, q[None], np.zeros((1, 7)))
        assert m["base_penetration"] == pytest.approx(expected[k], abs=1e-6), k
