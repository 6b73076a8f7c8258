"""The step guard's failsafe (erg_drake.erg.failsafe): its braking reference, its rollout,
and the rest certificate, each against pydrake or a Drake simulation."""

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from erg_drake.control.pd_gravity import PdGravityController
from erg_drake.erg.failsafe import (
    gravity_lipschitz, lever_arms, rest_bounds, rest_energy_for, terminal_set_fits)
from erg_drake.erg.predictor import DrakePredictor, FastPredictor, braking_setpoint
from erg_drake.model.body import franka_body
from erg_drake.model.chain import ChainModel
from erg_drake.model.robot import add_panda, make_panda_plant

Q0 = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
KP = np.array([120.0, 120.0, 120.0, 100.0, 50.0, 45.0, 15.0])
KD = np.array([8.0, 8.0, 8.0, 5.0, 2.0, 2.0, 1.0])
TAU_MAX = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])


def _points(plant, context, body, q):
    plant.SetPositions(context, q)
    return np.array([plant.GetFrameByName(f).CalcPoseInWorld(context) @ o
                     for f, o in zip(body.point_frames, body.point_offsets)])


def _joint_origins(plant, context, q):
    plant.SetPositions(context, q)
    return np.array([plant.GetFrameByName(f"panda_link{i + 1}").CalcPoseInWorld(context).translation()
                     for i in range(7)])


def test_lever_arms_bound_every_moved_point_s_distance_to_its_joint(drake_arm, rng):
    plant, context, body = drake_arm
    arms = lever_arms(ChainModel.from_body(plant, body), body)
    link = {f"panda_link{i}": i - 1 for i in range(1, 8)}
    moved_by = []  # the last joint each point moves with (-1: the base)
    for frame in body.point_frames:
        b = plant.GetFrameByName(frame).body()
        names = [b.name()] + [x.name() for x in plant.GetBodiesWeldedTo(b)]
        moved_by.append(max([link.get(n, -1) for n in names]))
    radius = np.max(body.radii)
    for _ in range(50):
        q = rng.uniform(-2.5, 2.5, 7)
        P, O = _points(plant, context, body, q), _joint_origins(plant, context, q)
        for p, last in zip(P, moved_by):
            for i in range(last + 1):
                assert np.linalg.norm(p - O[i]) + radius <= arms[i] + 1e-9


def test_gravity_lipschitz_bounds_pydrake_s_gravity_derivatives(rng):
    """L_ij >= |∂g_i/∂q_j| (central differences of pydrake's gravity torques) at random
    configurations of the arm with its 2.5 kg payload: the torque threshold's gravity term
    covers how much g can change while the arm at rest still moves. The rows of joints 2-6
    are reached within a factor of 3 somewhere (a bound, not a vacuous one); joint 1's is 0
    (its axis is vertical), joint 7's nearly (the payload's centre is on its axis)."""
    plant = make_panda_plant(payload="flange_mass_2p5kg")
    body = franka_body("flange_mass_2p5kg")
    model = ChainModel.from_body(plant, body)
    bound = gravity_lipschitz(model)
    assert bound.shape == (7, 7) and np.allclose(bound, bound.T)
    context = plant.CreateDefaultContext()

    def gravity(q):
        plant.SetPositions(context, q)
        return -plant.CalcGravityGeneralizedForces(context)

    worst, h = np.zeros((7, 7)), 1e-6
    for _ in range(60):
        q = rng.uniform(plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits())
        for j in range(7):
            dq = np.zeros(7)
            dq[j] = h
            worst[:, j] = np.maximum(worst[:, j],
                                     np.abs(gravity(q + dq) - gravity(q - dq)) / (2 * h))
    assert np.all(worst <= bound)
    assert np.all(np.max(worst[1:6] / bound[1:6], axis=1) > 1 / 3), np.max(worst / bound, axis=1)
    assert np.max(worst[0]) < 1e-6


def test_rest_energy_for_a_displacement_inverts_the_certificate():
    arms = np.array([1.0, 0.9, 0.7, 0.6, 0.4, 0.3, 0.2])
    energy = rest_energy_for(5e-4, KP, arms)
    delta = np.sqrt(2 * energy / KP)
    assert np.sum(2 * delta * arms) == pytest.approx(5e-4)
    mobility = np.array([0.5, 0.8, 2.0, 3.0, 20.0, 30.0, 150.0])  # (M⁻¹)_ii bounds
    L = np.full((7, 7), 10.0) + np.diag(np.arange(7.0))  # a Lipschitz matrix
    bounds = rest_bounds(energy, KP, KD, arms, mobility=mobility, gravity_lipschitz=L)
    assert bounds["wall"] == pytest.approx(5e-4) and bounds["joint_range"] == pytest.approx(2 * delta.max())
    speed = np.sqrt(2 * energy * mobility)  # per joint
    assert bounds["joint_speed"] == pytest.approx(speed.max())
    assert bounds["ee_speed"] == pytest.approx(max(arms @ speed, speed.sum()))  # linear, angular
    assert bounds["torque"] == pytest.approx(np.max(KP * delta + KD * speed + L @ (2 * delta)))
    assert bounds["sphere"] == bounds["cylinder"] == bounds["wall"]


def test_the_terminal_set_fits_joint_by_joint_at_its_boundaries():
    """terminal_set_fits by hand: at energy E, δ_i = sqrt(2E/K_P,i), ω_i = sqrt(2E·mob_i);
    each room made just larger, then just smaller, than what E needs flips the verdict —
    the torque joint by joint (|τ_rest,i| + K_P,i δ_i + K_D,i ω_i + (Lδ)_i), the range (δ_i),
    the speed (ω_i), the EE (max(Σ R ω, Σ ω)) and the obstacles (Σ δ R)."""
    arms = np.array([1.0, 0.9, 0.7, 0.6, 0.4, 0.3, 0.2])
    mobility = np.array([0.5, 0.8, 2.0, 3.0, 20.0, 30.0, 150.0])
    L = np.full((7, 7), 10.0) + np.diag(np.arange(7.0))
    tau_rest = np.array([0.0, -30.0, 1.0, 20.0, 0.5, 3.0, 0.1])
    E = 1e-3
    delta, speed = np.sqrt(2 * E / KP), np.sqrt(2 * E * mobility)
    need = {"torque": np.abs(tau_rest) + KP * delta + KD * speed + L @ delta,
            "range": delta, "speed": speed, "ee": max(arms @ speed, speed.sum()),
            "obstacle": delta @ arms}
    assert need["ee"] == speed.sum()  # here the angular bound is the larger

    def fits(slack, which=None, joint=None):
        rooms = {k: np.array(v, float) + slack for k, v in need.items()}
        if which is not None:
            if joint is None:
                rooms[which] = rooms[which] - 2 * slack
            else:
                rooms[which][joint] -= 2 * slack
        return bool(terminal_set_fits(
            [E], kp=KP, kd=KD, arms=arms, mobility=mobility, gravity_lipschitz=L,
            q_v=np.zeros(7), tau_rest=tau_rest,
            limits_room=(rooms["torque"], rooms["range"], rooms["speed"]),
            ee_room=float(rooms["ee"]), obstacle_room=float(rooms["obstacle"]))[0])

    assert fits(1e-9)
    for which in ("torque", "range", "speed"):
        for joint in range(7):
            assert not fits(1e-9, which, joint), (which, joint)
    assert not fits(1e-9, "ee") and not fits(1e-9, "obstacle")
    # Smaller energies fit where larger ones do not (the verdict is per energy).
    rooms = (need["torque"], need["range"], need["speed"])
    verdict = terminal_set_fits([0.0, 0.5 * E, E, 2 * E], kp=KP, kd=KD, arms=arms,
                                mobility=mobility, gravity_lipschitz=L, q_v=np.zeros(7),
                                tau_rest=tau_rest, limits_room=rooms,
                                ee_room=float(need["ee"]) + 1e-12,
                                obstacle_room=float(need["obstacle"]) + 1e-12)
    np.testing.assert_array_equal(verdict, [True, True, True, False])


def _simulate(q, v, q_v, duration):
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    arm_instance = add_panda(plant, position_limits=False)
    plant.Finalize()
    pd = builder.AddSystem(PdGravityController(controller_plant=make_panda_plant(), kp=KP, kd=KD))
    reference = builder.AddSystem(ConstantVectorSource(q_v))
    builder.Connect(plant.get_state_output_port(arm_instance), pd.get_state_input_port())
    builder.Connect(reference.get_output_port(), pd.get_q_applied_input_port())
    builder.Connect(pd.GetOutputPort("actuation"), plant.get_actuation_input_port(arm_instance))
    log = LogVectorOutput(plant.get_state_output_port(arm_instance), builder, 1e-3)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    plant.SetPositionsAndVelocities(plant.GetMyContextFromRoot(simulator.get_mutable_context()),
                                    np.concatenate([q, v]))
    simulator.AdvanceTo(duration)
    return log.FindLog(simulator.get_context()).data().T[:, :7]


def test_at_rest_energy_no_body_point_moves_further_than_the_certificate(drake_arm, rng):
    plant, context, body = drake_arm
    arms = lever_arms(ChainModel.from_body(plant, body), body)
    energy = rest_energy_for(5e-4, KP, arms)
    for _ in range(3):
        q = Q0 + rng.uniform(-0.5, 0.5, 7)
        plant.SetPositions(context, q)
        M = plant.CalcMassMatrix(context)
        v = rng.normal(size=7)
        e = rng.normal(size=7) * 1e-4
        scale = np.sqrt(energy / (0.5 * v @ M @ v + 0.5 * e @ (KP * e)))  # V = E_rest
        v, e = v * scale, e * scale
        Q = _simulate(q, v, q + e, 2.0)
        start = _points(plant, context, body, q)
        moved = max(np.max(np.linalg.norm(_points(plant, context, body, qk) - start, axis=1))
                    for qk in Q[::5])
        assert 0 < moved <= 5e-4


def test_braking_reference_applies_the_designed_deceleration(drake_arm, rng):
    # At the update the PD+g law gives τ = g + c − s (β/T) M q̇ + K_P q̇ hold/2, i.e. every
    # mode decelerates by s β/T, within the torque budget.
    plant, context, _ = drake_arm
    for speed in (0.05, 1.5):
        q = Q0 + rng.uniform(-0.5, 0.5, 7)
        v = rng.uniform(-1, 1, 7) * speed
        plant.SetPositionsAndVelocities(context, np.concatenate([q, v]))
        M = plant.CalcMassMatrix(context)
        g = -plant.CalcGravityGeneralizedForces(context)
        c = plant.CalcBiasTerm(context)
        q_v = np.empty(7)
        braking_setpoint(M, g, c, v, q, KP, KD, TAU_MAX, 80.0, 0.9, 0.01, q_v)
        tau = KP * (q_v - q) - KD * v + g
        residual = tau - g - c - KP * v * 0.005
        s = -residual @ v / (80.0 * v @ M @ v)
        np.testing.assert_allclose(residual, -s * 80.0 * M @ v, atol=1e-9)
        assert 0 < s <= 1 and (s == pytest.approx(1.0) if speed < 0.1 else True)
        assert np.all(np.abs(s * 80.0 * M @ v) + KP * np.abs(v) * 0.005
                      <= 0.9 * TAU_MAX - np.abs(g + c) + 1e-9)


def test_the_compiled_failsafe_rollout_is_pydrake_s(drake_arm):
    plant, _, body = drake_arm
    fast = FastPredictor(plant=plant, body=body, kp=KP, kd=KD)
    reference = DrakePredictor(plant=plant, body=body, kp=KP, kd=KD)
    q, v = Q0 + 0.05, np.array([0.5, -0.3, 0.2, 0.4, -0.5, 0.3, 0.6])
    options = dict(brake_start=5, brake_every=5, beta_over_period=80.0, torque_fraction=0.9,
                   tau_max=TAU_MAX, rest_energy=1e-6)
    a = fast.rollout_extended(q, v, q + 0.1, 0.002, 300, **options)
    b = reference.rollout_extended(q, v, q + 0.1, 0.002, 300, **options)
    assert len(a.q) == len(b.q) < 301  # it ends once at rest
    assert a.energy[-1] <= 1e-6 < a.energy[-2 * 5]
    for name in ("q", "v", "tau", "points", "ee_speed", "energy", "point_speed", "point_omega",
                 "kinetic", "q_v"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), atol=1e-11, err_msg=name)


def test_the_largest_joint_speed_of_an_energy_is_sqrt_2e_minv_ii(rng):
    """max |q̇_i| subject to ½q̇ᵀMq̇ <= E is sqrt(2E (M⁻¹)_ii), reached at q̇ ∝ M⁻¹e_i: the
    rest bounds' speed per joint (compiled diag(M⁻¹) against numpy's inverse)."""
    from erg_drake.model.body import paper_body
    from erg_drake.model.chain import ChainModel, inverse_mass_diagonal, mass_matrix
    from erg_drake.model.robot import make_panda_plant

    model = ChainModel.from_body(make_panda_plant(), paper_body())
    energy = 0.01
    for _ in range(10):
        q = rng.uniform(-2.5, 2.5, 7)
        M = mass_matrix(model, q)
        M_inv = np.linalg.inv(M)
        np.testing.assert_allclose(inverse_mass_diagonal(model, q), np.diag(M_inv), rtol=1e-10)
        bound = np.sqrt(2 * energy * np.diag(M_inv))
        v = rng.normal(size=(2000, 7))  # random directions scaled onto the energy
        v *= np.sqrt(2 * energy / np.einsum("ki,ij,kj->k", v, M, v))[:, None]
        assert np.all(np.abs(v) <= bound * (1 + 1e-12))
        for i in range(7):
            extreme = M_inv[:, i] * np.sqrt(2 * energy / M_inv[i, i])
            assert 0.5 * extreme @ M @ extreme == pytest.approx(energy)
            assert extreme[i] == pytest.approx(bound[i])
