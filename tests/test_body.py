"""The fitted body (models/panda_parameters.yaml `body`) against Franka's collision hulls.

The containment tests place the hull vertices and the capsules in the world with the plant
(the frames as the URDF defines them), independently of models/fit_body.py; only the
regeneration tests use that script. The hulls are read here from the OBJ files; the
capsules both from the data file (the fit's figures) and as the loader builds the body a
scenario's controller keeps off obstacles (erg_drake.model.body.robot_body).
"""

import importlib.util
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from pydrake.geometry import Mesh, Meshcat, MeshcatVisualizer, Role
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder
from scipy.spatial import ConvexHull

from erg_drake.model.body import robot_body
from erg_drake.model.robot import add_panda, make_panda_plant
from erg_drake.resources import models_dir
from erg_drake.schema import RobotConfig

HULLS = models_dir() / "hulls"
FIT_SCRIPT = models_dir() / "fit_body.py"
PAYLOADS = ("flange_mass_2p5kg", "franka_hand_0p7kg")
CLEARANCE = 0.001        # [m] every vertex at least this far inside a capsule
YAML_PRECISION = 0.5e-6  # [m] the block's numbers have 6 decimals
CONFIGURATIONS = 1000
# Measured: the largest ratio is link0's, 2.42 (one capsule around the base's wide box).
VOLUME_FACTOR = 2.5

# franka_description's hand: the hand frame is panda_link8 turned by -pi/4 about z; the
# fingers sit at z = 0.0584 m in it and open along +y (left) / -y (right) by 0 ... 0.04 m;
# the right finger's mesh is turned by pi about z.
X_FLANGE_HAND = RigidTransform(RotationMatrix.MakeZRotation(-np.pi / 4), [0, 0, 0])
FINGER_Z, FINGER_TRAVEL = 0.0584, 0.04
# The flange mass: a cylinder of radius 0.04 m from z = 0 to 0.06 m in panda_link8.
CYLINDER_RADIUS, CYLINDER_LENGTH, RIM_POINTS = 0.04, 0.06, 64


def read_obj(name: str) -> np.ndarray:
    lines = (HULLS / f"{name}.obj").read_text().splitlines()
    return np.array([[float(x) for x in line.split()[1:]] for line in lines
                     if line.startswith("v ")])


def body() -> dict:
    return yaml.safe_load((models_dir() / "panda_parameters.yaml").read_text())["body"]


def transformed(X: RigidTransform, points: np.ndarray) -> np.ndarray:
    return (X.GetAsMatrix4()[:3, :3] @ points.T).T + X.translation()


def rim_points(count: int = RIM_POINTS) -> np.ndarray:
    angle = 2 * np.pi * np.arange(count) / count
    circle = np.column_stack([CYLINDER_RADIUS * np.cos(angle), CYLINDER_RADIUS * np.sin(angle),
                              np.zeros(count)])
    return np.vstack([circle, circle + [0, 0, CYLINDER_LENGTH]])


def finger_poses() -> list[RigidTransform]:
    """Both fingers at both extreme openings, in panda_link8."""
    poses = []
    for d in (0.0, FINGER_TRAVEL):
        poses.append(X_FLANGE_HAND @ RigidTransform([0, d, FINGER_Z]))
        poses.append(X_FLANGE_HAND @ RigidTransform(RotationMatrix.MakeZRotation(np.pi),
                                                    [0, -d, FINGER_Z]))
    return poses


def regions(payload: str) -> list[tuple[str, str, list[np.ndarray], list[dict]]]:
    """(name, frame, convex parts as vertex arrays in frame, capsules) of every region."""
    data = body()
    out = []
    for i in range(8):
        frame = f"panda_link{i}"
        capsules = [c for c in data["arm"] if c["frame"] == frame]
        out.append((f"link{i}", frame, [read_obj(f"link{i}")], capsules))
    capsules = data["payloads"][payload]
    assert {c["frame"] for c in capsules} == {"panda_link8"}
    if payload == "flange_mass_2p5kg":
        parts = [rim_points()]
    else:
        finger = read_obj("finger")
        at = [transformed(X, finger) for X in finger_poses()]
        # The hand, and each finger swept from closed to open (convex hull of both ends).
        parts = [transformed(X_FLANGE_HAND, read_obj("hand")),
                 np.vstack([at[0], at[2]]), np.vstack([at[1], at[3]])]
    out.append((payload, "panda_link8", parts, capsules))
    return out


def segment_distance(points, a, b):
    """Distances (..., n, C) of points (..., n, 3) from segments a, b (..., C, 3)."""
    p = points[..., :, None, :]
    a, b = a[..., None, :, :], b[..., None, :, :]
    u = b - a
    uu = np.einsum("...k,...k->...", u, u)
    t = np.einsum("...k,...k->...", p - a, u) / np.where(uu > 0, uu, 1.0)
    t = np.clip(np.where(uu > 0, t, 0.0), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * u), axis=-1)


def slack(points, capsules, a=None, b=None):
    """radius - distance (..., n, C) of points from every capsule (ends a, b if given)."""
    if a is None:
        a = np.array([c["p0"] for c in capsules], float)
        b = np.array([c["p1"] for c in capsules], float)
    radii = np.array([c["radius"] for c in capsules], float)
    return radii - segment_distance(points, a, b)


def per_capsule_margin(s: np.ndarray) -> np.ndarray:
    """Per capsule, the least slack over the vertices deepest inside it."""
    s = s.reshape(-1, s.shape[-1])
    best, owner = s.max(axis=1), s.argmax(axis=1)
    return np.array([best[owner == k].min() if np.any(owner == k) else np.nan
                     for k in range(s.shape[1])])


def fit_module():
    spec = importlib.util.spec_from_file_location("fit_body", FIT_SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules["fit_body"] = module   # dataclasses need the module registered
    spec.loader.exec_module(module)
    return module


def test_block_lists_every_link_and_payload():
    data = body()
    frames = [c["frame"] for c in data["arm"]]
    assert sorted(set(frames)) == [f"panda_link{i}" for i in range(8)]
    assert set(data["payloads"]) == set(PAYLOADS)
    for capsule in data["arm"] + [c for cs in data["payloads"].values() for c in cs]:
        assert set(capsule) == {"name", "frame", "p0", "p1", "radius", "margin"}
        assert capsule["margin"] >= CLEARANCE and capsule["radius"] > capsule["margin"]


def test_obj_files_hold_the_stl_triangles():
    """Every OBJ triangle is the STL's (read here with struct), to the OBJ's 9 digits."""
    for stl in sorted(HULLS.glob("*.stl")):
        data = stl.read_bytes()
        (count,) = struct.unpack_from("<I", data, 80)
        corners = np.array([struct.unpack_from("<9f", data, 84 + 50 * i + 12)
                            for i in range(count)]).reshape(count, 3, 3)
        text = stl.with_suffix(".obj").read_text().splitlines()
        faces = np.array([[int(i) - 1 for i in line.split()[1:]] for line in text
                          if line.startswith("f ")])
        vertices = read_obj(stl.stem)
        assert len(np.unique(vertices, axis=0)) == len(vertices)
        np.testing.assert_allclose(vertices[faces], corners, rtol=0, atol=1e-9)


def test_committed_obj_files_are_the_fit_script_output():
    for path, text in fit_module().obj_files().items():
        assert path.read_text() == text, f"{path.name} is stale: run models/fit_body.py"


@pytest.mark.slow
def test_committed_body_block_is_the_fit_script_output():
    """Runs the fit (about 20 s) and compares; the rest of panda_parameters.yaml is kept.

    In a fresh interpreter: the script keeps OpenBLAS to one thread (many tiny problems),
    which only works before scipy loads it; this process has loaded it already."""
    script = (
        "import importlib.util, sys\n"
        f"spec = importlib.util.spec_from_file_location('fit_body', {str(FIT_SCRIPT)!r})\n"
        "fit = importlib.util.module_from_spec(spec)\n"
        "sys.modules['fit_body'] = fit\n"
        "spec.loader.exec_module(fit)\n"
        "sys.stdout.write(fit.generated_files(fit.fit_all())[fit.PARAMETERS])\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          check=False)
    assert done.returncode == 0, done.stderr
    path = models_dir() / "panda_parameters.yaml"
    assert path.read_text() == done.stdout, "the body block is stale: run models/fit_body.py"


@pytest.mark.parametrize("payload", PAYLOADS)
def test_every_hull_vertex_is_inside_its_capsules_at_random_configurations(payload):
    plant = make_panda_plant(payload=payload)
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(20261215)
    q = rng.uniform(plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits(),
                    (CONFIGURATIONS, plant.num_positions()))
    frames = [f"panda_link{i}" for i in range(9)]
    rotation = np.empty((len(frames), CONFIGURATIONS, 3, 3))
    translation = np.empty((len(frames), CONFIGURATIONS, 3))
    for j, qj in enumerate(q):
        plant.SetPositions(context, qj)
        for i, frame in enumerate(frames):
            X = plant.GetFrameByName(frame).CalcPoseInWorld(context)
            rotation[i, j], translation[i, j] = X.rotation().matrix(), X.translation()

    def in_world(frame, points):   # (Q, n, 3)
        i = frames.index(frame)
        return np.einsum("qij,nj->qni", rotation[i], points) + translation[i][:, None, :]

    for name, frame, parts, capsules in regions(payload):
        points = np.vstack(parts)
        a = np.stack([in_world(c["frame"], np.array([c["p0"]], float))[:, 0] for c in capsules], 1)
        b = np.stack([in_world(c["frame"], np.array([c["p1"]], float))[:, 0] for c in capsules], 1)
        s = slack(in_world(frame, points), capsules, a, b)           # (Q, n, C)
        assert np.all(s.max(axis=-1) >= CLEARANCE - 1e-9), f"{name}: a vertex is outside"
        worst = per_capsule_margin(s)
        # Containment is the same at every configuration: the worst margin over all of them
        # is the one in the link frame, from the capsules as written...
        np.testing.assert_allclose(worst, per_capsule_margin(slack(points, capsules)),
                                   rtol=0, atol=1e-9, err_msg=name)
        # ... and the written margins are those figures to the block's 6 decimals.
        np.testing.assert_allclose(worst, [c["margin"] for c in capsules], rtol=0,
                                   atol=YAML_PRECISION + 1e-9, err_msg=name)


@pytest.mark.parametrize("payload", PAYLOADS)
def test_the_loaded_body_contains_every_hull_vertex(payload):
    """The Body a scenario's controller gets (robot_body: capsule ends and radii as loaded,
    the payload's capsules added), placed by the plant at random configurations, holds
    every vertex of every moving hull and payload part 1 mm inside one of its capsules (the
    base, panda_link0, stands on its mounting: left out of the controller's body)."""
    body = robot_body(RobotConfig(payload=payload))
    plant = make_panda_plant(payload=payload)
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(20261216)
    parts = [(frame, np.vstack(points)) for _, frame, points, _ in regions(payload)
             if frame != "panda_link0"]
    for q in rng.uniform(plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits(),
                         (40, plant.num_positions())):
        plant.SetPositions(context, q)
        pose = {f: plant.GetFrameByName(f).CalcPoseInWorld(context)
                for f in set(body.point_frames) | {frame for frame, _ in parts}}
        points = np.array([pose[f] @ o for f, o in zip(body.point_frames, body.point_offsets)])
        a, b = body.capsule_ends(points)
        vertices = np.vstack([transformed(pose[frame], v) for frame, v in parts])
        s = body.radii - segment_distance(vertices, a, b)  # (n, C)
        worst = s.max(axis=-1)
        assert worst.min() >= CLEARANCE - 1e-9, (
            f"a vertex {worst.min() * 1e3:.2f} mm inside the body at q = {q.round(3)}")


def surface_samples(points: np.ndarray, n: int = 12) -> np.ndarray:
    """Points on every triangle of the convex hull of `points` (a barycentric grid)."""
    hull = ConvexHull(points)
    weights = np.array([(i, j, n - i - j) for i in range(n + 1) for j in range(n + 1 - i)]) / n
    return np.einsum("kb,tbx->tkx", weights, points[hull.simplices]).reshape(-1, 3)


@pytest.mark.parametrize("payload", PAYLOADS)
def test_capsules_contain_the_hulls_not_only_their_vertices(payload):
    """Two capsules can hold all of a hull's vertices and miss the hull between them: every
    point sampled on each convex part's surface is 1 mm inside a capsule too."""
    for name, _, parts, capsules in regions(payload):
        for part in parts:
            s = slack(surface_samples(part), capsules).max(axis=-1)
            assert s.min() >= CLEARANCE - 1e-9, f"{name}: {s.min():.6f} m"


def test_flange_mass_cylinder_is_contained_between_the_rim_samples():
    """The fit sees 64 points per rim; the cylinder's rims are contained all round."""
    _, _, _, capsules = regions("flange_mass_2p5kg")[-1]
    assert slack(rim_points(3600), capsules).max(axis=-1).min() >= CLEARANCE - 1e-6


@pytest.mark.parametrize("payload", PAYLOADS)
def test_capsules_are_not_trivially_large(payload):
    """The capsules of a region hold at most VOLUME_FACTOR times its hull's volume."""
    for name, _, parts, capsules in regions(payload):
        hull = ConvexHull(np.vstack(parts)).volume
        volume = sum(np.pi * c["radius"] ** 2 * np.linalg.norm(np.subtract(c["p1"], c["p0"]))
                     + 4 / 3 * np.pi * c["radius"] ** 3 for c in capsules)
        assert volume <= VOLUME_FACTOR * hull, f"{name}: {volume / hull:.2f} x its hull"


@pytest.mark.parametrize("payload", PAYLOADS)
def test_hull_visuals_load_and_show_in_meshcat(payload):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    add_panda(plant, payload=payload)
    add_panda(plant, payload=payload, model_name_prefix="ghost", alpha=0.3)
    plant.Finalize()
    meshcat = Meshcat()
    MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)
    diagram = builder.Build()
    diagram.ForcedPublish(diagram.CreateDefaultContext())
    inspector = scene_graph.model_inspector()
    shapes = [inspector.GetShape(g) for g in inspector.GetAllGeometryIds(Role.kIllustration)]
    meshes = {Path(shape.source().path()) for shape in shapes if isinstance(shape, Mesh)}
    expected = {f"link{i}.obj" for i in range(8)}
    if payload == "franka_hand_0p7kg":
        expected |= {"hand.obj", "finger.obj"}
    assert meshes == {HULLS / name for name in expected}
