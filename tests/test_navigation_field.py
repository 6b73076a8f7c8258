"""Navigation field terms (seed 000 eqs. 13–30)."""

import numpy as np
import pytest

from erg_drake.erg import navigation_field as nf
from erg_drake.erg.predictor import ChainModel, point_jacobians
from erg_drake.geometry import ObstacleSet
from erg_drake.robot import default_segments, make_panda_plant

Q0 = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])


@pytest.fixture(scope="module")
def chain():
    return ChainModel.from_plant(make_panda_plant(), default_segments().frames)


def test_attraction_is_a_unit_vector_smoothed_near_the_target(rng):
    eta = 0.05
    for _ in range(20):
        q_v, q_r = rng.normal(size=(2, 7))
        rho = nf.attraction(q_v, q_r, eta)
        assert np.linalg.norm(rho) <= 1 + 1e-12
        np.testing.assert_allclose(rho, (q_r - q_v) / np.linalg.norm(q_r - q_v))
    # Inside η the field shrinks linearly with the error (C¹ at the target).
    e = np.full(7, 0.001)
    np.testing.assert_allclose(nf.attraction(np.zeros(7), e, eta), e / eta)
    assert np.all(nf.attraction(Q0, Q0, eta) == 0)


def test_joint_range_repulsion_sign_and_magnitude():
    q_min, q_max = np.array([-1.0]), np.array([1.0])
    delta, zeta = 0.1, 0.15
    at = lambda q: nf.joint_range_repulsion(np.array([q]), q_min, q_max, delta, zeta)[0]
    assert at(0.0) == 0.0
    assert at(-1.0 + zeta) == pytest.approx(0.0)          # edge of the influence region
    assert at(-1.0 + delta) == pytest.approx(1.0)         # full strength at δ
    assert at(-1.0 + 0.125) == pytest.approx(0.5)         # linear in between
    assert at(1.0 - delta) == pytest.approx(-1.0)         # pushes down near the upper limit
    assert at(1.0 - 0.05) == pytest.approx(-2.0)          # beyond δ it keeps growing


def test_wall_repulsion_moves_points_away_from_the_wall(chain):
    P, J = point_jacobians(chain, Q0)
    x_ee = P[-1]
    wall = np.array([[1.0, 0.0, 0.0, x_ee[0] + 0.05]])  # 5 cm in front of the flange
    radii = np.zeros(7)
    rho = nf.wall_repulsion(P, np.linalg.pinv(J, rcond=nf.PINV_RCOND), radii, wall, 1e-3, 0.01, 0.25)
    assert np.linalg.norm(rho) > 0.5
    # First-order motion of every end point along ρ: nobody moves toward the wall.
    velocity = J @ rho
    assert velocity[-1, 0] < 0
    assert np.all(velocity[:, 0] < 1e-12)
    far = np.array([[1.0, 0.0, 0.0, x_ee[0] + 1.0]])
    assert np.all(nf.wall_repulsion(P, np.linalg.pinv(J), radii, far, 1e-3, 0.01, 0.25) == 0)


def test_wall_repulsion_amplitude_by_hand():
    # One moving point whose Jacobian is the identity on the first three joints.
    P = np.array([[0.0, 0, 0], [0.4, 0, 0]])
    J = np.zeros((2, 3, 3))
    J[1] = np.eye(3)
    walls = np.array([[1.0, 0, 0, 0.5]])
    rho = nf.wall_repulsion(P, np.linalg.pinv(J), np.zeros(1), walls, 1e-3, 0.01, 0.25)
    # clearance 0.1: amplitude (0.25 − 0.1) / (0.25 − 0.01) = 0.625 along −c.
    np.testing.assert_allclose(rho, [-0.625, 0, 0])
    rho_r = nf.wall_repulsion(P, np.linalg.pinv(J), np.array([0.05]), walls, 1e-3, 0.01, 0.25)
    np.testing.assert_allclose(rho_r, [-(0.25 - 0.05) / 0.24, 0, 0])  # capsule radius counts


@pytest.mark.parametrize("kind", ["sphere", "cylinder"])
def test_obstacle_repulsion_increases_clearance(chain, kind):
    from erg_drake.erg.safety_margin import cylinder_distances, sphere_distances

    P, J = point_jacobians(chain, Q0)
    mid = 0.5 * (P[3] + P[4])
    normal = np.cross(P[4] - P[3], [0, 0, 1.0])
    normal /= np.linalg.norm(normal)
    centre = mid + 0.2 * normal
    radii = np.full(7, 0.02)
    if kind == "sphere":
        rows, distances = np.array([[*centre, 0.1]]), sphere_distances
        rho = nf.sphere_repulsion(P, np.linalg.pinv(J, rcond=nf.PINV_RCOND), radii, rows, 1e-3, 0.01, 0.4)
    else:
        rows = np.array([[*(centre - [0, 0, 0.2]), *(centre + [0, 0, 0.2]), 0.05]])
        distances = cylinder_distances
        rho = nf.cylinder_repulsion(P, np.linalg.pinv(J, rcond=nf.PINV_RCOND), radii, rows, 1e-3, 0.01, 0.4)
    assert np.linalg.norm(rho) > 0.1
    before = np.min(distances(P, rows, radii))
    P2, _ = point_jacobians(chain, Q0 + 0.02 * rho / np.linalg.norm(rho))
    assert np.min(distances(P2, rows, radii)) > before


def test_navigation_field_sums_its_parts(chain):
    P, J = point_jacobians(chain, Q0)
    params = nf.NavigationFieldParams(eta=0.05, delta_q=0.1, zeta_q=0.15,
                                      q_min=np.full(7, -2.9), q_max=np.full(7, 2.9))
    obstacles = ObstacleSet(walls=[[1, 0, 0, 0.6]], spheres=[[0.5, 0.2, 0.5, 0.1]],
                            cylinders=[[0.4, -0.3, 0.2, 0.4, -0.3, 0.8, 0.05]])
    rho, parts = nf.navigation_field(Q0, Q0 + 0.3, P, J, np.zeros(7), obstacles, params)
    np.testing.assert_allclose(rho, sum(parts.values()))
    assert set(parts) == {"attraction", "joint_range", "wall", "sphere", "cylinder"}
