"""Separation distance: minimum-area ellipse, ellipse–circle distance, 3D capsules, clouds."""

import numpy as np
import pytest

from erg_drake.braking import separation as sep
from erg_drake.model.body import Body, franka_body, paper_body
from erg_drake.model.robot import make_panda_plant


def ellipse_boundary(ellipse, count=200000):
    t = np.linspace(0.0, 2 * np.pi, count, endpoint=False)
    a, b = ellipse.semi_axes
    return ellipse.center + np.c_[a * np.cos(t), b * np.sin(t)] @ ellipse.axes.T


def test_points_on_a_known_ellipse_give_that_ellipse():
    known = sep.Ellipse.from_axes([0.3, -0.2], (0.5, 0.2), 0.7)
    points = ellipse_boundary(known, 37)
    found = sep.minimum_area_ellipse(points, tolerance=1e-9)
    np.testing.assert_allclose(found.center, known.center, atol=1e-6)
    np.testing.assert_allclose(found.semi_axes, known.semi_axes, rtol=1e-5)
    np.testing.assert_allclose(found.shape, known.shape, rtol=1e-4)


def test_square_and_triangle_known_optima(rng):
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    circle = sep.minimum_area_ellipse(square)
    np.testing.assert_allclose(circle.semi_axes, [np.sqrt(0.5)] * 2, rtol=1e-5)
    np.testing.assert_allclose(circle.center, [0.5, 0.5], atol=1e-6)
    for _ in range(10):  # Steiner circumellipse: area 4π/(3√3) × the triangle's
        tri = rng.normal(size=(3, 2))
        e1, e2 = tri[1] - tri[0], tri[2] - tri[0]
        area = 0.5 * abs(e1[0] * e2[1] - e1[1] * e2[0])
        found = sep.minimum_area_ellipse(tri)
        assert found.area == pytest.approx(4 * np.pi / (3 * np.sqrt(3)) * area, rel=1e-5)
        np.testing.assert_allclose(found.center, tri.mean(axis=0), atol=1e-6)


def test_ellipse_contains_every_point_and_is_locally_minimal(rng):
    for k in range(20):
        points = rng.normal(size=(rng.integers(3, 400), 2)) * rng.uniform(0.05, 1.0, 2)
        points = points @ np.linalg.qr(rng.normal(size=(2, 2)))[0] + rng.normal(size=2)
        ellipse = sep.minimum_area_ellipse(points)
        assert np.all(ellipse.contains(points, tol=1e-9))
        # No shrunken or shifted copy of it still contains the points.
        for shift in rng.normal(size=(5, 2)) * 1e-3:
            moved = sep.Ellipse(ellipse.center + shift, ellipse.shape)
            assert not np.all(moved.contains(points, tol=0.0)) or np.linalg.norm(shift) < 1e-9
        smaller = sep.Ellipse(ellipse.center, ellipse.shape * 1.001)
        assert not np.all(smaller.contains(points, tol=0.0))


def test_degenerate_inputs_are_regularised():
    one = sep.minimum_area_ellipse([[1.0, 2.0]])
    assert np.all(one.contains([[1.0, 2.0]]))
    assert one.semi_axes.max() < 1e-4
    repeated = sep.minimum_area_ellipse([[1.0, 2.0]] * 5)
    np.testing.assert_allclose(repeated.center, [1.0, 2.0])
    line = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [0.5, 0.5]])
    thin = sep.minimum_area_ellipse(line)
    assert np.all(thin.contains(line))
    np.testing.assert_allclose(thin.center, [1.0, 1.0], atol=1e-6)
    assert thin.semi_axes[0] == pytest.approx(np.sqrt(2.0), rel=1e-5)  # half the segment
    assert thin.semi_axes[1] < 1e-4
    with pytest.raises(ValueError, match="at least one point"):
        sep.minimum_area_ellipse(np.zeros((0, 2)))


def test_point_to_ellipse_distance_against_brute_force(rng):
    for eccentric in (False, True):
        ellipse = sep.Ellipse.from_axes(rng.normal(size=2), (0.8, 0.05 if eccentric else 0.5),
                                        rng.uniform(0, np.pi))
        boundary = ellipse_boundary(ellipse)
        points = ellipse.center + rng.normal(size=(60, 2)) * 1.5
        # points on the axes and near the evolute, where the closest point is least obvious
        points = np.vstack([points, ellipse.center + np.outer([0.0, 0.3, 0.81, 2.0], ellipse.axes[:, 0]),
                            ellipse.center + np.outer([0.06, 1.0], ellipse.axes[:, 1])])
        exact = sep.point_ellipse_distance(points, ellipse)
        brute = np.min(np.linalg.norm(points[:, None, :] - boundary[None, :, :], axis=2), axis=1)
        inside = ellipse.contains(points, tol=0.0)
        np.testing.assert_array_equal(exact[inside], 0.0)
        np.testing.assert_allclose(exact[~inside], brute[~inside], atol=2e-7)
        assert (~inside).sum() > 20


def test_ellipse_circle_separation_against_brute_force(rng):
    ellipse = sep.Ellipse.from_axes([1.2, 0.3], (0.35, 0.15), 0.4)
    boundary = ellipse_boundary(ellipse)
    for center, radius in (([0.0, 0.0], 0.8), ([0.0, 0.0], 0.3), ([2.0, 1.0], 0.1)):
        brute = max(np.min(np.linalg.norm(boundary - center, axis=1)) - radius, 0.0)
        assert sep.ellipse_circle_separation(ellipse, center, radius) == pytest.approx(brute, abs=1e-6)
    assert sep.ellipse_circle_separation(ellipse, [0.0, 0.0], 1.0) == 0.0   # overlapping
    assert sep.ellipse_circle_separation(ellipse, [1.2, 0.3], 0.01) == 0.0  # centre inside


def chain_body(points, radii) -> Body:
    """Capsules between consecutive points (the test's own chain, frames unused)."""
    n = len(radii)
    return Body(point_frames=("world",) * len(points), point_offsets=np.zeros((len(points), 3)),
                capsule_a=np.arange(n), capsule_b=np.arange(1, n + 1), radii=radii,
                names=tuple(f"c{i}" for i in range(n)))


def dense_segment(p0, p1, count=801):
    return p0 + np.linspace(0, 1, count)[:, None] * (p1 - p0)


def test_capsule_separation_against_brute_force(rng):
    for _ in range(10):
        points = np.cumsum(rng.normal(size=(5, 3)) * 0.3, axis=0)
        points[2] = points[1]  # a degenerate (point) segment, as on the Panda
        radii = rng.uniform(0.0, 0.08, 4)
        spheres = np.c_[rng.normal(size=(2, 3)) * 0.8, rng.uniform(0.05, 0.15, 2)]
        cylinders = np.c_[rng.normal(size=(2, 3)) * 0.8, rng.normal(size=(2, 3)) * 0.8,
                          rng.uniform(0.03, 0.1, 2)]
        links = [dense_segment(points[i], points[i + 1]) for i in range(4)]
        brute = np.inf
        for link, r in zip(links, radii):
            for c in spheres:
                brute = min(brute, np.min(np.linalg.norm(link - c[:3], axis=1)) - c[3] - r)
            for c in cylinders:
                axis = dense_segment(c[:3], c[3:6])
                d = np.linalg.norm(link[:, None, :] - axis[None, :, :], axis=2)
                brute = min(brute, d.min() - c[6] - r)
        body = chain_body(points, radii)
        exact = sep.capsule_distances(points, body, spheres, cylinders)
        assert exact.shape == (4, 4)
        assert exact.min() == pytest.approx(brute, abs=2e-3)  # brute force's resolution
        assert exact.min() <= brute + 1e-12
        assert sep.capsule_separation(points, body, spheres, cylinders) == max(exact.min(), 0.0)
    assert sep.capsule_separation(points, body, np.zeros((0, 4)), np.zeros((0, 7))) == np.inf


@pytest.mark.parametrize("body", [paper_body(), franka_body("flange_mass_2p5kg")],
                         ids=["paper", "franka"])
def test_workspace_radius_bounds_every_capsule(rng, body):
    plant = make_panda_plant()
    radius = sep.workspace_radius(plant, body)
    if body.names[0] == "segment1":
        # 0.316 + 0.0825 + √(0.0825² + 0.384²) + 0.088 + 0.107 along the chain, + 0.06 radius
        assert radius == pytest.approx(0.316 + 0.0825 + np.hypot(0.0825, 0.384) + 0.195 + 0.06)
    context = plant.CreateDefaultContext()
    frames = [plant.GetFrameByName(name) for name in body.point_frames]
    reach = 0.0
    for _ in range(300):
        plant.SetPositions(context, rng.uniform(plant.GetPositionLowerLimits(),
                                                plant.GetPositionUpperLimits()))
        xy = np.array([(f.CalcPoseInWorld(context) @ p)[:2]
                       for f, p in zip(frames, body.point_offsets)])
        capsule = np.maximum(np.linalg.norm(xy[body.capsule_a], axis=1),
                             np.linalg.norm(xy[body.capsule_b], axis=1)) + body.radii
        reach = max(reach, np.max(capsule))
    assert reach <= radius
    assert reach > 0.75 * radius  # and the bound is not loose


def test_surface_samples_are_on_the_surfaces_deterministic_and_camera_facing():
    spheres = np.array([[1.2, 0.0, 1.6, 0.1]])
    cylinders = np.array([[1.2, 0.0, 0.9, 1.2, 0.0, 1.45, 0.15], [1.1, 0.2, 1.4, 0.9, 0.5, 1.1, 0.05]])
    points = sep.sample_surface_points(spheres=spheres, cylinders=cylinders, count=3000, seed=3)
    assert points.shape == (3000, 3)
    again = sep.sample_surface_points(spheres=spheres, cylinders=cylinders, count=3000, seed=3)
    np.testing.assert_array_equal(points, again)
    other = sep.sample_surface_points(spheres=spheres, cylinders=cylinders, count=3000, seed=4)
    assert not np.array_equal(points, other)
    # Every point is on some primitive's surface.
    on_sphere = np.abs(np.linalg.norm(points - spheres[0, :3], axis=1) - 0.1)
    on_capsules = [np.abs(np.linalg.norm(points - sep.closest_on_segments(points, c[:3], c[3:6]), axis=1) - c[6])
                   for c in cylinders]
    assert np.all(np.minimum(on_sphere, np.min(on_capsules, axis=0)) < 1e-12)
    # Areas decide the shares: the big body cylinder gets most of the points.
    areas = sep.primitive_areas(spheres, cylinders)
    assert np.sum(on_capsules[0] < 1e-12) == pytest.approx(3000 * areas[1] / areas.sum(), abs=2)
    camera = np.array([0.0, 0.0, 1.5])
    seen = sep.sample_surface_points(spheres=spheres, cylinders=cylinders, count=3000, seed=3,
                                     camera=camera)
    assert 1000 < len(seen) < 2000
    assert np.all(seen[:, 0] < 1.2 + 0.15 + 1e-12)


def test_workspace_separation_of_a_standing_human():
    # A body cylinder of radius 0.15 m about x = 1.5 m: in XY a disk, so the ellipse of its
    # cloud is that disk and d_s = 1.5 − 0.15 − R.
    body = np.array([[1.5, 0.0, 0.2, 1.5, 0.0, 1.5, 0.15]])
    cloud = sep.sample_surface_points(spheres=np.zeros((0, 4)), cylinders=body, count=4000, seed=0)
    d = sep.workspace_separation(cloud, base_xy=[0.0, 0.0], radius=0.9)
    assert d == pytest.approx(1.5 - 0.15 - 0.9, abs=2e-3)
    assert sep.workspace_separation(cloud, base_xy=[0.0, 0.0], radius=1.4) == 0.0
    assert sep.workspace_separation(np.zeros((0, 3)), base_xy=[0.0, 0.0], radius=1.0) == np.inf
