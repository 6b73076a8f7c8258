"""The ERG governor system: initialization, update law (eq. 12), Δ = 0 holds, step guard."""

import dataclasses
import itertools

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from erg_drake.control.pd_gravity import PdGravityController
from erg_drake.erg import safety_margin as sm
from erg_drake.erg.core import GOVERNOR_DIAGNOSTICS
from erg_drake.model.body import paper_body
from erg_drake.model.chain import ChainModel, point_jacobians
from erg_drake.model.robot import add_panda, make_panda_plant
from erg_drake.obstacles.geometry import ObstacleSet, wall_clearance
from erg_drake.resources import diagrams_dir
from erg_drake.scenario.load import load_scenario
from erg_drake.controllers import make_governor
from erg_drake.scenario.derived import controller_plant_for
from erg_drake.run.simulate import run_scenario

Q0 = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
Q1 = np.array([0.72, 0.21, 0.05, -2.47, -0.07, 2.69, 0.75])
COLUMN = {name: i for i, name in enumerate(GOVERNOR_DIAGNOSTICS)}


@pytest.fixture(scope="module")
def exp1():
    return load_scenario(diagrams_dir() / "exp1_obstacle_free.yaml")


def governor_for(scenario, **erg_overrides):
    scenario = dataclasses.replace(scenario, erg=dataclasses.replace(scenario.erg, **erg_overrides))
    return make_governor(scenario, controller_plant_for(scenario))


def fixed_context(governor, q, v, q_r, obstacles=None):
    context = governor.CreateDefaultContext()
    governor.get_state_input_port().FixValue(context, np.concatenate([q, v]))
    governor.get_q_target_input_port().FixValue(context, q_r)
    governor.get_obstacles_input_port().FixValue(context, obstacles or ObstacleSet.empty())
    governor.ExecuteInitializationEvents(context)
    return context


def tick(governor, context):
    """One periodic update; returns (q_applied, diagnostics)."""
    context.SetDiscreteState(governor.EvalUniquePeriodicDiscreteUpdate(context))
    return (governor.GetOutputPort("q_applied").Eval(context).copy(),
            governor.GetOutputPort("diagnostics").Eval(context).copy())


def test_initialised_from_the_measured_configuration(exp1):
    governor = governor_for(exp1)
    q = Q0 + 0.1
    context = fixed_context(governor, q, np.zeros(7), Q1)
    np.testing.assert_array_equal(governor.GetOutputPort("q_applied").Eval(context), q)


def test_at_rest_on_target_nothing_moves(exp1):
    governor = governor_for(exp1)
    context = fixed_context(governor, Q0, np.zeros(7), Q0)
    q_v, diagnostics = tick(governor, context)
    np.testing.assert_allclose(q_v, Q0, atol=1e-15)
    assert diagnostics[COLUMN["dsm"]] > 0


def test_update_is_period_times_dsm_times_field(exp1, limits):
    """q_v+ = q_v + T_s Δ ρ (eq. 12): from rest at Q0 toward Q1, ρ = ρ_att (no repulsion).

    Δ is computed here, not read back: at rest with q_v = q the PD+g loop holds still, so
    every predicted sample is (Q0, 0) and Δ = min over eqs. 34-37, 41 of κ · margin with
    τ = g(Q0) (pydrake's gravity on the payload plant), V = 0."""

    governor = governor_for(exp1, step_guard=False)
    context = fixed_context(governor, Q0, np.zeros(7), Q1)
    q_v, _ = tick(governor, context)
    plant = controller_plant_for(exp1)
    plant_context = plant.CreateDefaultContext()
    plant.SetPositions(plant_context, Q0)
    gravity = -plant.CalcGravityGeneralizedForces(plant_context)
    e = exp1.erg
    delta = e.kappa_scale * min(
        e.kappa_tau * np.min(limits.tau_max - np.abs(gravity)),
        e.kappa_q * np.min(np.minimum(Q0 - limits.q_min, limits.q_max - Q0)),
        e.kappa_qd * np.min(limits.qd_max),
        e.kappa_ee * min(limits.ee_linear_speed, limits.ee_angular_speed),
        e.kappa_e * e.e_term)
    rho = (Q1 - Q0) / np.linalg.norm(Q1 - Q0)
    np.testing.assert_allclose(q_v, Q0 + e.period * delta * rho, atol=1e-12)


def test_dsm_zero_when_a_predicted_margin_is_negative_and_q_v_holds(exp1):
    governor = governor_for(exp1, guard="hold")
    q = Q0.copy()
    q[0] = 2.87  # joint 1 close to its limit 2.8973, moving toward it fast
    v = np.zeros(7)
    v[0] = 2.0
    context = fixed_context(governor, q, v, Q1)
    q_v_before = governor.GetOutputPort("q_applied").Eval(context).copy()
    q_v, diagnostics = tick(governor, context)
    assert diagnostics[COLUMN["dsm_joint_range"]] < 0
    assert diagnostics[COLUMN["dsm"]] == 0.0
    np.testing.assert_array_equal(q_v, q_v_before)


def pd_gravity_torque(scenario, q, v, q_v):
    """τ of the PD+g law at (q, q̇) for the reference q_v, on pydrake's gravity."""
    plant = controller_plant_for(scenario)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    c = scenario.controller
    return (np.asarray(c.kp) * (q_v - q) - np.asarray(c.kd) * v
            - plant.CalcGravityGeneralizedForces(context))


def test_nothing_passes_the_failsafe_guard_so_the_governor_brakes_within_the_torque_limits(
        exp1, limits):
    # Joint 1 cannot stop within the 27 mrad left (2²/(2·15) = 0.13 rad at full deceleration):
    # no candidate's failsafe passes, and the governor executes the braking reference.
    governor = governor_for(exp1)
    q = Q0.copy()
    q[0] = 2.87
    v = np.zeros(7)
    v[0] = 2.0
    context = fixed_context(governor, q, v, Q1)
    q_v, diagnostics = tick(governor, context)
    assert diagnostics[COLUMN["braking"]] == 1
    tau = pd_gravity_torque(exp1, q, v, q_v)
    gravity = pd_gravity_torque(exp1, q, np.zeros(7), q)
    assert tau[0] - gravity[0] < -0.5 * limits.tau_max[0]  # decelerates joint 1 hard
    assert np.all(np.abs(tau) <= exp1.erg.failsafe.torque_fraction * limits.tau_max)
    # Latched: the next tick brakes again (the state is fixed, the arm still moves).
    _, diagnostics = tick(governor, context)
    assert diagnostics[COLUMN["braking"]] == 1


def test_a_latched_failsafe_releases_once_the_arm_is_at_rest(exp1):
    governor = governor_for(exp1)
    core = governor.core
    step = core.update(Q0, np.zeros(7), Q0, Q1, ObstacleSet.empty(), braking=True)
    assert not step.braking and step.diagnostics[COLUMN["dsm"]] > 0
    assert np.linalg.norm(step.q_v - Q0) > 0  # and the governor moves on toward Q1
    moving = core.update(Q0, np.full(7, 0.1), Q0, Q1, ObstacleSet.empty(), braking=True)
    assert moving.braking and np.isnan(moving.diagnostics[COLUMN["dsm"]])


def test_a_braking_past_the_failsafe_horizon_holds_q_v_and_ends_on_a_verified_hold(exp1):
    """On a plant heavier than the model the arm rests sagged below q_v, V never reaches
    E_rest and the braking setpoint (re-anchored at the measured q) would creep down. Past
    the failsafe's horizon the governor holds q_v instead (what the verified failsafe does
    once at rest), and a hold whose failsafe passes ends the braking."""
    core = governor_for(exp1).core
    horizon = int(np.ceil(exp1.erg.failsafe.horizon / exp1.erg.period))
    sag = np.array([0.0, 0.06, 0.0, 0.05, 0.0, 0.02, 0.0])  # q_v above a resting, sagged arm
    creeping = np.array([0.0, 0.05, 0.0, 0.03, 0.0, 0.0, 0.0])  # [rad/s]: its creep
    q, q_v = Q0 + sag, Q0
    rest = core.rest_energy(q, ObstacleSet.empty())
    setpoint, still = core.braking_step(q, creeping, q_v, rest)
    assert still and np.max(np.abs(setpoint - q_v)) > 0.03  # re-anchored near the arm
    within = core.update(q, creeping, q_v, Q1, ObstacleSet.empty(), braking=True,
                         braking_ticks=horizon - 1)
    assert within.braking
    np.testing.assert_array_equal(within.q_v, setpoint)
    # Past the horizon the q_v in force is held. Where the hold's failsafe fails (joint 1
    # at 2 rad/s, 27 mrad from its limit), braking continues, holding.
    fast_q, fast_v = q.copy(), creeping.copy()
    fast_q[0], fast_v[0] = 2.87, 2.0
    held = core.update(fast_q, fast_v, q_v, Q1, ObstacleSet.empty(), braking=True,
                       braking_ticks=horizon)
    assert held.braking
    np.testing.assert_array_equal(held.q_v, q_v)
    # Free of obstacles the hold passes: the braking ends there, that hold verified.
    released = core.update(q, creeping, q_v, Q1, ObstacleSet.empty(), braking=True,
                           braking_ticks=horizon)
    assert not released.braking and released.diagnostics[COLUMN["braking"]] == 1
    np.testing.assert_array_equal(released.q_v, q_v)
    np.testing.assert_array_equal(released.expected[:14], np.concatenate([q, creeping]))


@pytest.mark.parametrize("port", ["state", "q_target", "obstacles"])
def test_non_finite_inputs_hold_q_v_and_are_counted(exp1, port):
    governor = governor_for(exp1)
    context = fixed_context(governor, Q0, np.zeros(7), Q1)
    bad = {"state": lambda: governor.get_state_input_port().FixValue(context, np.full(14, np.nan)),
           "q_target": lambda: governor.get_q_target_input_port().FixValue(context, np.full(7, np.inf)),
           "obstacles": lambda: governor.get_obstacles_input_port().FixValue(
               context, ObstacleSet(walls=[], spheres=[[np.nan, 0, 0, 0.1]], cylinders=[]))}
    bad[port]()
    q_v, diagnostics = tick(governor, context)
    np.testing.assert_array_equal(q_v, Q0)
    assert diagnostics[COLUMN["nonfinite_inputs"]] == 1
    q_v, diagnostics = tick(governor, context)
    assert diagnostics[COLUMN["nonfinite_inputs"]] == 2


def random_obstacles(rng, governor, q):
    """A wall, a sphere and a cylinder placed 5–30 cm from the robot at configuration q."""
    from erg_drake.model.chain import point_jacobians

    P, _ = point_jacobians(governor.core._chain, q)
    reach = P[-1]
    normal = np.array([*rng.normal(size=2), 0.0])
    normal /= np.linalg.norm(normal)
    wall = [*normal, np.max(P @ normal) + rng.uniform(0.05, 0.3)]
    centre = reach + rng.normal(size=3) * 0.1
    direction = centre - P[4]
    centre = P[4] + direction / np.linalg.norm(direction) * rng.uniform(0.25, 0.45)
    cyl_mid = P[3] + rng.normal(size=3) * 0.05 + np.array([0, 0, 0.0])
    away = np.cross(P[4] - P[3], rng.normal(size=3))
    cyl_mid = cyl_mid + away / np.linalg.norm(away) * rng.uniform(0.25, 0.4)
    axis = rng.normal(size=3) * 0.2
    return ObstacleSet(walls=[wall], spheres=[[*centre, 0.1]],
                       cylinders=[[*(cyl_mid - axis), *(cyl_mid + axis), 0.05]])


def guard_cases(governor, rng, count, speed=0.3):
    """(q, v, q_r, obstacles) states from which a governor step is taken (|q̇_i| <= speed)."""
    for _ in range(count):
        q = Q0 + rng.uniform(-0.3, 0.3, 7)
        v = rng.uniform(-speed, speed, 7)
        q_r = q + rng.uniform(-1.5, 1.5, 7)
        yield q, v, q_r, random_obstacles(rng, governor, q)


class ExecutedFailsafe(LeafSystem):
    """The reference a failsafe-guarded step leads to: the accepted q_v for one ERG period,
    then, every period, the governor's braking step from the measured state (the latched
    failsafe of erg_drake.erg.core), until at rest."""

    def __init__(self, core, q_v):
        super().__init__()
        self._core = core
        self._state = self.DeclareVectorInputPort("state", 14)
        self._q_v = self.DeclareDiscreteState(np.asarray(q_v, float))
        self.DeclarePeriodicDiscreteUpdateEvent(core.params.period, core.params.period, self._brake)
        self.DeclareStateOutputPort("q_v", self._q_v)

    def _brake(self, context, state):
        x = self._state.Eval(context)
        rest = self._core.rest_energy(x[:7], ObstacleSet.empty())
        state.set_value(self._q_v, self._core.braking_step(
            x[:7], x[7:], context.get_discrete_state(self._q_v).get_value(), rest)[0])


def simulate_hold(scenario, q, v, q_v, duration, core=None):
    """A Drake simulation of the plant (1 ms, no position limits) under PD+g holding q_v from
    (q, q̇) (with `core`: q_v for one period, then its braking, `ExecutedFailsafe`): the
    samples (q, q̇, commanded τ) every millisecond."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    arm = add_panda(plant, payload=scenario.robot.payload, position_limits=False)
    plant.Finalize()
    pd = builder.AddSystem(PdGravityController(controller_plant=controller_plant_for(scenario),
                                               kp=scenario.controller.kp, kd=scenario.controller.kd))
    if core is None:
        reference = builder.AddSystem(ConstantVectorSource(q_v))
    else:
        reference = builder.AddSystem(ExecutedFailsafe(core, q_v))
        builder.Connect(plant.get_state_output_port(arm), reference.get_input_port())
    builder.Connect(plant.get_state_output_port(arm), pd.get_state_input_port())
    builder.Connect(reference.get_output_port(), pd.get_q_applied_input_port())
    builder.Connect(pd.GetOutputPort("actuation"), plant.get_actuation_input_port(arm))
    state_log = LogVectorOutput(plant.get_state_output_port(arm), builder, 1e-3)
    torque_log = LogVectorOutput(pd.GetOutputPort("actuation"), builder, 1e-3)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant.SetPositionsAndVelocities(plant.GetMyContextFromRoot(context), np.concatenate([q, v]))
    simulator.AdvanceTo(duration)
    x = state_log.FindLog(context).data().T
    return x[:, :7], x[:, 7:], torque_log.FindLog(context).data().T


def _point_segment_distance(points, a, b):
    """Distance of points (..., 3) to the segment [a, b] by projection."""
    ab = b - a
    lam = np.clip(np.einsum("...i,i", points - a, ab) / max(ab @ ab, 1e-18), 0.0, 1.0)
    return np.linalg.norm(points - (a + lam[..., None] * ab), axis=-1)


def realised_violations(scenario, q, v, q_v, obstacles, limits, duration=0.6, core=None):
    """What holding q_v (with `core`: its executed failsafe) does to the simulated plant
    over `duration`, judged with pydrake's kinematics and densely sampled link segments (not
    the governor's kernels): the names of the violated constraints."""
    Q, V, tau = simulate_hold(scenario, q, v, q_v, duration, core)
    plant = controller_plant_for(scenario)
    context = plant.CreateDefaultContext()
    frames = [plant.GetFrameByName(f) for f in paper_body().point_frames]  # exp. 1's body
    flange = plant.GetFrameByName("panda_link8")
    s = np.linspace(0.0, 1.0, 101)[:, None]
    bad = set()
    if np.any(np.abs(tau) > limits.tau_max):
        bad.add("torque")
    if np.any(Q < limits.q_min) or np.any(Q > limits.q_max):
        bad.add("joint_range")
    if np.any(np.abs(V) > limits.qd_max):
        bad.add("joint_speed")
    for q_k, v_k in zip(Q, V):
        plant.SetPositionsAndVelocities(context, np.concatenate([q_k, v_k]))
        twist = flange.CalcSpatialVelocityInWorld(context)
        if (np.linalg.norm(twist.translational()) > limits.ee_linear_speed
                or np.linalg.norm(twist.rotational()) > limits.ee_angular_speed):
            bad.add("ee_speed")
        P = np.array([f.CalcPoseInWorld(context).translation() for f in frames])
        samples = (P[:-1, None] + s * (P[1:, None] - P[:-1, None])).reshape(-1, 3)
        if np.any(samples @ obstacles.walls[:, :3].T > obstacles.walls[:, 3]):
            bad.add("wall")
        for row in obstacles.spheres:
            if np.min(np.linalg.norm(samples - row[:3], axis=1)) < row[3]:
                bad.add("sphere")
        for row in obstacles.cylinders:
            if np.min(_point_segment_distance(samples, row[:3], row[3:6])) < row[6]:
                bad.add("cylinder")
    return bad


def crossings(governor, scenario, cases, limits, failsafe=False, seen=None):
    """Steps after which holding the new q_v (with `failsafe`: the new q_v, then the braking
    it leads to, over 1 s; or, when nothing passed, the governor's own braking) violates a
    constraint on the simulated plant although the same from the old one (the measured q)
    did not. `seen` (a dict) counts the steps taken whole, halved and braking."""
    bad = total = 0
    core, duration = (governor.core, 1.0) if failsafe else (None, 0.6)
    seen = {} if seen is None else seen
    for q, v, q_r, obstacles in cases:
        if realised_violations(scenario, q, v, q, obstacles, limits, duration, core):
            continue
        total += 1
        step = governor.core.update(q, v, q, q_r, obstacles)
        kind = ("braking" if step.braking else
                "halved" if step.diagnostics[COLUMN["guard_halvings"]] > 0 else "whole")
        seen[kind] = seen.get(kind, 0) + 1
        if step.braking and not failsafe:
            continue  # nothing accepted: the governor brakes (the previous tick's failsafe)
        bad += bool(realised_violations(scenario, q, v, step.q_v, obstacles, limits, duration, core))
    return bad, total


def long_steps(scenario):
    # The printed κ with a true 10 ms step (kappa_scale 1) makes the steps 10× longer.
    return dataclasses.replace(scenario, erg=dataclasses.replace(scenario.erg, kappa_scale=1.0))


@pytest.mark.slow
def test_one_hold_guarded_step_never_crosses_a_margin_over_its_look(exp1, rng, limits):
    scenario = long_steps(exp1)
    governor = governor_for(scenario, step_guard=True, guard="hold")
    bad, total = crossings(governor, scenario, guard_cases(governor, rng, 30), limits)
    assert total >= 15 and bad == 0, (bad, total)


def wall_ahead_cases(governor, rng, count):
    """States moving at up to 0.5 rad/s per joint with a wall across the flange's motion where
    the failsafe of holding q (the governor's own prediction) comes 2.5 mm from it: inside the
    guard's 3 mm + rest travel, so no step passes and the governor brakes."""
    core = governor.core
    for _ in range(count):
        q = Q0 + rng.uniform(-0.3, 0.3, 7)
        v = rng.uniform(-0.5, 0.5, 7)
        fail = core.failsafe(q, v, q, core.rest_energy(q, ObstacleSet.empty()))
        motion = fail.points[-1, -1] - fail.points[0, -1]
        normal = np.array([motion[0], motion[1], 0.0]) / np.linalg.norm(motion[:2])
        reach = np.max(fail.points @ normal + core.params.margins.body.point_radii)
        wall = ObstacleSet(walls=[[*normal, reach + 0.0025]], spheres=[], cylinders=[])
        yield q, v, q + v, wall


@pytest.mark.slow
def test_a_failsafe_guarded_step_and_its_braking_never_cross_a_margin(exp1, rng, limits):
    # Steps 30x the default (kappa_scale 3), so that many are halved, and states moving at a
    # wall just inside the guard's margins, where none passes and the governor brakes: at the
    # default 10x, 28 of 30 steps passed whole and the halvings and braking went unjudged.
    scenario = dataclasses.replace(exp1, erg=dataclasses.replace(exp1.erg, kappa_scale=3.0))
    governor = governor_for(scenario, step_guard=True, guard="failsafe")
    seen = {}
    cases = itertools.chain(guard_cases(governor, rng, 30), wall_ahead_cases(governor, rng, 8))
    bad, total = crossings(governor, scenario, cases, limits, failsafe=True, seen=seen)
    assert total >= 30 and bad == 0, (bad, total, seen)
    assert seen.get("halved", 0) >= 5 and seen.get("braking", 0) >= 4, seen


@pytest.mark.slow
def test_without_the_guard_long_steps_do_cross_margins(exp1, rng, limits):
    """The counterpart of the guard test, with the same judge: it fails without the guard."""
    scenario = long_steps(exp1)
    governor = governor_for(scenario, step_guard=False)
    bad, total = crossings(governor, scenario, guard_cases(governor, rng, 30), limits)
    assert bad > 0, f"no unguarded crossing in {total} cases"


def test_payload_hypotheses_take_the_smallest_margin_and_guard_each(exp1, rng):
    # exp. 1's model carries 2.5 kg; the hypothesis is the 0.7 kg hand on the same arm.
    nominal = governor_for(exp1).core
    robust = governor_for(exp1, payload_hypotheses=["franka_hand_0p7kg", "flange_mass_2p5kg"]).core
    assert (nominal.hypotheses, robust.hypotheses) == (0, 1)  # the model's own payload is skipped
    obstacles = ObstacleSet.empty()
    smaller = 0
    for _ in range(6):
        q = Q0 + rng.uniform(-0.4, 0.4, 7)
        v = rng.uniform(-0.5, 0.5, 7)
        q_v = q + rng.uniform(-0.3, 0.3, 7)
        d0, s0, r0 = nominal.margins(q, v, q_v, obstacles)
        d1, s1, r1 = robust.margins(q, v, q_v, obstacles)
        light = sm.dynamic_safety_margin(robust.predict(q, v, q_v, hypothesis=1), obstacles,
                                         robust.params.margins)
        assert d1 == pytest.approx(min(d0, light[0]), abs=1e-12)
        np.testing.assert_allclose(r1, np.minimum(r0, light[2]), atol=1e-12)
        smaller += d1 < d0 - 1e-9
        assert robust.is_safe_to_hold(q, v, q_v, obstacles) == (
            nominal.is_safe_to_hold(q, v, q_v, obstacles) and sm.all_enabled_margins_nonnegative(
                sm.raw_margins(robust.guard_prediction(q, v, q_v, 1), obstacles, robust.params.margins,
                               terminal_index=robust.params.prediction_steps)
                - robust.params.guard_thresholds, robust.params.margins))
    assert smaller >= 1  # the hypothesis binds somewhere: the light arm moves faster


def test_payload_hypotheses_keep_the_governor_moving(exp1):
    """A lighter payload under the model's gravity drifts while the failsafe brakes (the
    braking reference follows q), so its failsafe never comes to rest; only the model's
    must. Exp. 1's first step with the 0.7 kg hypothesis still reaches its reference."""
    robust = dataclasses.replace(exp1, duration=1.5, erg=dataclasses.replace(
        exp1.erg, payload_hypotheses=["franka_hand_0p7kg"]))
    log = run_scenario(robust, quiet=True).log
    names = list(GOVERNOR_DIAGNOSTICS)
    assert np.nansum(log["erg_diagnostics"][:, names.index("braking")]) == 0
    assert np.max(np.abs(log["q_r"][-1] - log["q_v"][-1])) < 1e-3
    core = governor_for(exp1, payload_hypotheses=["franka_hand_0p7kg"]).core
    light = core.failsafe(Q0, np.zeros(7), Q0 + 0.05, core.rest_energy(Q0, ObstacleSet.empty()), 1)
    assert not light.at_rest and light.kinetic[-1] > 0  # the hypothesis really drifts


def test_a_state_inside_a_guard_threshold_may_still_move_away():
    """A start 2 mm from a wall (the guard keeps 3 mm + the rest travel) or 3.3 mrad from a
    joint limit (5 mrad + 2δ): every failsafe starts there, so without the recovery
    thresholds no candidate passes and the arm never moves. It must move, away."""
    base = load_scenario(diagrams_dir() / "static_safety_base.yaml")
    core = governor_for(base).core
    q0 = np.asarray(base.robot.initial_q, float)
    body = core.params.margins.body
    P, _ = point_jacobians(ChainModel.from_body(make_panda_plant(), body), q0)
    reach = float(np.max(P[:, 0] + body.point_radii))
    wall = ObstacleSet(walls=[[1.0, 0.0, 0.0, reach + 0.002]], spheres=[], cylinders=[])
    q_r = np.array([0.0, -1.2, 0.0, -2.6, 0.0, 1.571, 0.785])  # away from the wall
    step = core.update(q0, np.zeros(7), q0, q_r, wall)
    assert not step.braking and np.linalg.norm(step.q_v - q0) > 1e-4
    moved_away = wall_clearance(point_jacobians(core._chain, step.q_v)[0], wall.walls,
                                body.point_radii).min()
    assert moved_away > 0.002
    near_limit = q0.copy()
    near_limit[6] = core.params.navigation.q_max[6] - 0.0033
    step = core.update(near_limit, np.zeros(7), near_limit, q_r, ObstacleSet.empty())
    assert not step.braking and step.q_v[6] < near_limit[6] - 1e-4


def expected_thresholds(scenario, q):
    """The failsafe's thresholds at q, by hand (erg_drake.erg.failsafe's certificate): with
    δ_i = sqrt(2E_rest/K_P,i), R_i the lever arms and ω_i = sqrt(2E_rest·2(M⁻¹)_ii) with
    pydrake's M(q): the guard margins plus, for the obstacles Σ 2δ_i R_i (= the rest
    displacement b), the joint range 2 max δ, the joint speed max ω, the EE speed the larger
    of Σ R_i ω_i and Σ ω_i, the torque max_i K_P,i δ_i + K_D,i ω_i + Σ_j L_ij 2δ_j (L the
    gravity Lipschitz matrix, itself tested against pydrake); (E_rest, thresholds by term)."""
    from erg_drake.erg.failsafe import gravity_lipschitz, lever_arms, rest_energy_for

    plant = controller_plant_for(scenario)
    body = governor_for(scenario).core.params.margins.body
    arms = lever_arms(ChainModel.from_body(plant, body), body)
    kp, kd = np.asarray(scenario.controller.kp), np.asarray(scenario.controller.kd)
    b = scenario.erg.failsafe.rest_displacement
    energy = rest_energy_for(b, kp, arms)
    delta = np.sqrt(2 * energy / kp)
    assert np.sum(2 * delta * arms) == pytest.approx(b)  # the certificate's displacement
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    # |q̇_i| at kinetic energy E: sqrt(2E (M⁻¹)_ii), with (M⁻¹)_ii doubled (M near q)
    speed = np.sqrt(2 * energy * 2 * np.diag(np.linalg.inv(plant.CalcMassMatrix(context))))
    L = gravity_lipschitz(ChainModel.from_body(plant, body))
    g = scenario.erg.guard_margins
    return energy, {
        "torque": g.torque + np.max(kp * delta + kd * speed + L @ (2 * delta)),
        "joint_range": g.joint_range + 2 * np.max(delta),
        "joint_speed": g.joint_speed + speed.max(),
        "ee_speed": g.ee_speed + max(arms @ speed, speed.sum()), "wall": g.obstacle + b,
        "sphere": g.obstacle + b, "cylinder": g.obstacle + b, "terminal_energy": 0.0,
        "human": 0.0}


def test_failsafe_thresholds_are_the_guard_margins_plus_the_rest_bounds(exp1):
    core = governor_for(exp1).core
    for q in (Q0, Q1):
        energy, expected = expected_thresholds(exp1, q)
        rest = core.rest_energy(q, ObstacleSet.empty())
        assert rest == pytest.approx(energy, rel=1e-12)
        np.testing.assert_allclose(core.failsafe_thresholds(q, rest),
                                   [expected[t] for t in sm.TERMS], rtol=1e-9, atol=0)


def test_the_failsafe_keeps_each_static_margin_above_its_threshold(exp1, limits):
    """From rest, the arm reaching out, a q_v about 0.7 rad ahead on joint 1 (its axis is
    vertical: no gravity) commands τ_1 = K_P,1 e_1 at once, the most τ_1 of its failsafe. A
    failsafe that comes 0.25 N·m inside the torque threshold (guard margin + rest bound, by
    hand) is refused; one 0.25 N·m short of it passes (so the torque is what decides)."""
    q = np.array([0.0, 0.6, 0.0, -0.3, 0.0, 1.5, 0.785])
    core = governor_for(exp1).core
    energy, expected = expected_thresholds(exp1, q)
    kp = exp1.controller.kp[0]
    plant = controller_plant_for(exp1)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    assert abs(plant.CalcGravityGeneralizedForces(context)[0]) < 1e-9
    empty = ObstacleSet.empty()
    for inside, passes in ((0.25, False), (-0.25, True)):
        e1 = (limits.tau_max[0] - expected["torque"] + inside) / kp  # τ_max − τ_1 = threshold − inside
        q_v = q.copy()
        q_v[0] += e1
        assert core.failsafe_holds(q, np.zeros(7), q_v, empty, empty, energy) is passes, inside


def test_a_failsafe_that_does_not_come_to_rest_is_refused(exp1):
    """With a 20 ms failsafe horizon (one period held, one braking) an arm moving at 0.5 rad/s
    cannot reach V <= E_rest: even the designed deceleration (β of the velocity per period)
    leaves (1 − β)² of its kinetic energy, far above E_rest. No step passes and the governor
    brakes; with the default 0.6 s horizon the same state moves on."""
    v = np.full(7, 0.5)
    plant = controller_plant_for(exp1)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, Q0)
    kinetic = 0.5 * v @ plant.CalcMassMatrix(context) @ v
    short = governor_for(exp1, failsafe=dataclasses.replace(exp1.erg.failsafe, horizon=0.02))
    rest = short.core.rest_energy(Q0, ObstacleSet.empty())
    assert kinetic * (1 - exp1.erg.failsafe.beta) ** 2 > 1e3 * rest
    assert short.core.update(Q0, v, Q0, Q1, ObstacleSet.empty()).braking
    assert not governor_for(exp1).core.update(Q0, v, Q0, Q1, ObstacleSet.empty()).braking


# -- the holding failsafe, the envelope and the state's age (LCM position mode) -----------

@pytest.fixture(scope="module")
def exp1_position():
    """Exp. 1 as its LCM position-mode deployment runs it: the driver's gains, a failsafe
    that holds q_v (the driver holds the last command when the governor falls silent)."""
    from erg_drake.station.lcm import deployed

    scenario = deployed(exp1_scenario())
    assert scenario.erg.failsafe.braking is False
    return scenario


def exp1_scenario():
    return load_scenario(diagrams_dir() / "exp1_obstacle_free.yaml")


def _held_reach(scenario, q, v, q_v, duration=3.0):
    """A horizontal normal along the flange's motion while the simulated plant holds q_v,
    and the farthest the body's link segments reach along it (pydrake, not the kernels)."""
    Q, _, _ = simulate_hold(scenario, q, v, q_v, duration)
    plant = controller_plant_for(scenario)
    context = plant.CreateDefaultContext()
    frames = [plant.GetFrameByName(f) for f in paper_body().point_frames]
    points = []
    for q_k in Q[::5]:
        plant.SetPositions(context, q_k)
        points.append([f.CalcPoseInWorld(context).translation() for f in frames])
    points = np.array(points)
    motion = points[-1, -1] - points[0, -1]
    normal = np.array([motion[0], motion[1], 0.0]) / np.linalg.norm(motion[:2])
    s = np.linspace(0.0, 1.0, 101)[:, None]
    samples = points[:, :-1, None] + s * (points[:, 1:, None] - points[:, :-1, None])
    return normal, float(np.max(samples.reshape(-1, 3) @ normal))


def test_a_holding_failsafe_is_verified_only_if_holding_q_v_keeps_clear_for_ever(
        exp1_position, rng, limits):
    """A holding failsafe promises the margins for all time (its terminal certificate). A
    wall the simulated plant holding q_v crosses (2 mm past its reach over 3 s), or that it
    passes within the guard's 3 mm (2 mm short), is refused; 4 mm short is verified, and
    the plant holding q_v then violates nothing in 3 s."""
    core = make_governor(exp1_position, controller_plant_for(exp1_position)).core
    guard = exp1_position.erg.guard_margins.obstacle
    assert guard == pytest.approx(0.003)
    none = ObstacleSet.empty()
    for _ in range(3):
        q = Q0 + rng.uniform(-0.3, 0.3, 7)
        v = rng.uniform(-0.3, 0.3, 7)
        q_v = q + rng.uniform(-0.05, 0.05, 7)
        normal, reach = _held_reach(exp1_position, q, v, q_v)
        for offset, verified in ((-0.002, False), (0.002, False), (0.004, True)):
            wall = ObstacleSet(walls=[[*normal, reach + offset]], spheres=[], cylinders=[])
            assert core.failsafe_holds(q, v, q_v, wall, none, 0.0) is verified, offset
            if verified:
                assert realised_violations(exp1_position, q, v, q_v, wall, limits, 3.0) == set()
        wall = ObstacleSet(walls=[[*normal, reach - 0.002]], spheres=[], cylinders=[])
        assert "wall" in realised_violations(exp1_position, q, v, q_v, wall, limits, 3.0)


def test_with_nothing_verified_a_holding_failsafe_keeps_the_last_q_v(exp1_position):
    """Nothing passes (holding q_v crosses a wall by 1 cm, no 10 ms step avoids it): the
    governor sends the last verified hold's q_v again, which the driver holds anyway, and
    does not brake (a braking reference is not what the driver executes when silent)."""
    core = make_governor(exp1_position, controller_plant_for(exp1_position)).core
    q, v = Q0 + 0.05, np.full(7, 0.1)
    normal, reach = _held_reach(exp1_position, q, v, q)
    wall = ObstacleSet(walls=[[*normal, reach - 0.01]], spheres=[], cylinders=[])
    step = core.update(q, v, q, Q1, wall)
    assert not step.braking and step.diagnostics[COLUMN["braking"]] == 0
    np.testing.assert_array_equal(step.q_v, q)
    assert step.diagnostics[COLUMN["guard_halvings"]] >= 1  # nothing was accepted


def _envelope_cases(core, bound):
    """From rest at Q0: the first step, its expectation, and states measured one period on
    within, and outside, erg.envelope (in q on joint 0, in q̇ on joint 3)."""
    first = core.update(Q0, np.zeros(7), Q0, Q1, ObstacleSet.empty())
    assert not first.braking and np.all(np.isfinite(first.expected[:14]))
    q_hat, v_hat = core.advance(Q0, np.zeros(7), first.q_v, core.params.period)
    within = q_hat.copy()
    within[0] += 0.9 * bound.q
    outside = []
    for joint, (dq, dv) in ((0, (1.1 * bound.q, 0.0)), (3, (0.0, 1.1 * bound.v))):
        q, v = q_hat.copy(), v_hat.copy()
        q[joint] += dq
        v[joint] += dv
        outside.append((q, v))
    return first, (within, v_hat), outside


def test_a_state_outside_the_envelope_of_the_last_prediction_brakes(exp1):
    """The measured state is compared with what the last accepted failsafe predicts for the
    time it was measured: within erg.envelope (0.05 rad, 0.5 rad/s) the governor steps on;
    outside it (the model was wrong, or the arm was pushed) it brakes, and the braking
    continues (latched) however the state then compares."""
    core = governor_for(exp1).core
    bound = exp1.erg.envelope
    first, within, outside = _envelope_cases(core, bound)
    step = core.update(*within, first.q_v, Q1, ObstacleSet.empty(), expected=first.expected)
    assert not step.braking and step.diagnostics[COLUMN["envelope_breach"]] == 0
    assert step.diagnostics[COLUMN["envelope_q"]] == pytest.approx(0.9 * bound.q, rel=1e-6)
    for q, v in outside:
        step = core.update(q, v, first.q_v, Q1, ObstacleSet.empty(), expected=first.expected)
        assert step.braking and step.diagnostics[COLUMN["envelope_breach"]] == 1
        braked, _ = core.braking_step(q, v, first.q_v, core.rest_energy(q, ObstacleSet.empty()))
        np.testing.assert_allclose(step.q_v, braked, atol=1e-15)
    # Latched: braking continues from a state within the envelope, until at rest.
    again = core.update(within[0], np.full(7, 0.2), step.q_v, Q1, ObstacleSet.empty(),
                        braking=True, expected=None)
    assert again.braking and again.diagnostics[COLUMN["envelope_breach"]] == 0


def test_with_a_holding_failsafe_a_state_outside_the_envelope_holds_q_v(exp1_position):
    """Over LCM in position mode the executed failsafe is the driver's: hold the last q_v.
    Outside the envelope the governor holds q_v (no step, no braking reference: one computed
    from late states would feed them back through the loop's delay) and verifies afresh at
    the next tick."""
    core = make_governor(exp1_position, controller_plant_for(exp1_position)).core
    first, within, outside = _envelope_cases(core, exp1_position.erg.envelope)
    step = core.update(*within, first.q_v, Q1, ObstacleSet.empty(), expected=first.expected)
    assert step.diagnostics[COLUMN["envelope_breach"]] == 0 and np.any(step.q_v != first.q_v)
    for q, v in outside:
        step = core.update(q, v, first.q_v, Q1, ObstacleSet.empty(), expected=first.expected)
        assert not step.braking and step.diagnostics[COLUMN["braking"]] == 0
        assert step.diagnostics[COLUMN["envelope_breach"]] == 1
        np.testing.assert_array_equal(step.q_v, first.q_v)
        assert np.all(np.isnan(step.expected))  # nothing verified: the next tick does not judge


def test_the_envelope_is_judged_at_the_time_the_state_was_measured(exp1_position):
    """A late tick (the process fell behind) measures a state the held q_v has driven for
    longer than one period: it is compared with the prediction for its own time (state_time
    against the expectation's start), not with the one-period prediction — that would be a
    false breach. The states are a Drake simulation of the plant holding q_v."""
    core = make_governor(exp1_position, controller_plant_for(exp1_position)).core
    q, v = Q0, np.array([0.6, -0.4, 0.5, 0.6, -0.8, 0.7, 0.9])
    first = core.update(q, v, q, Q1, ObstacleSet.empty(), state_time=0.0)
    assert first.expected[-1] == 0.0  # verified from the state at t = 0
    for late in (0.05, 0.2):
        Q, V, _ = simulate_hold(exp1_position, q, v, first.q_v, late)
        on_time = core.update(Q[-1], V[-1], first.q_v, Q1, ObstacleSet.empty(),
                              expected=first.expected, state_time=late)
        assert on_time.diagnostics[COLUMN["envelope_breach"]] == 0
        assert on_time.diagnostics[COLUMN["envelope_q"]] < 1e-6
        assert on_time.diagnostics[COLUMN["envelope_v"]] < 1e-6
    misdated = core.update(Q[-1], V[-1], first.q_v, Q1, ObstacleSet.empty(),
                           expected=first.expected, state_time=0.01)
    assert misdated.diagnostics[COLUMN["envelope_breach"]] == 1  # judged at the wrong time
    # A status from before the q_v acted (older than the expectation's start) is not judged.
    before = core.update(Q[-1], V[-1], first.q_v, Q1, ObstacleSet.empty(),
                         expected=first.expected, state_time=-0.002)
    assert np.isnan(before.diagnostics[COLUMN["envelope_q"]])


def test_an_aged_state_is_advanced_as_the_plant_moves(exp1_position):
    """state_age: (q, q̇) measured 4 ms ago under the q_v in force is first advanced 4 ms;
    the advance is the simulated plant's (a Drake simulation), and a tick from the aged
    state equals a tick from the advanced one."""
    core = make_governor(exp1_position, controller_plant_for(exp1_position)).core
    q, v = Q0 + 0.05, np.array([0.3, -0.2, 0.1, 0.25, -0.3, 0.2, 0.4])
    q_v = q + 0.03
    Q, V, _ = simulate_hold(exp1_position, q, v, q_v, 0.004)
    q4, v4 = core.advance(q, v, q_v, 0.004)
    np.testing.assert_allclose(q4, Q[-1], atol=1e-6)
    np.testing.assert_allclose(v4, V[-1], atol=1e-3)
    assert np.max(np.abs(q4 - q)) > 1e-3  # it really moved
    aged = core.update(q, v, q_v, Q1, ObstacleSet.empty(), state_age=0.004)
    fresh = core.update(q4, v4, q_v, Q1, ObstacleSet.empty())
    np.testing.assert_array_equal(aged.q_v, fresh.q_v)
    assert aged.diagnostics[COLUMN["state_age"]] == 0.004


def test_a_governor_over_lcm_steps_from_the_command_in_force_not_its_own(exp1_position):
    """Position mode: while commands are withheld (late) the robot keeps the last one sent;
    the next update must step from that q (q_in_force), not from the q_v it produced but
    never sent — a q_v verified from another q_v in force is not verified."""
    governor = make_governor(exp1_position, controller_plant_for(exp1_position),
                             state_age_offset=exp1_position.lcm.command_latency)
    context = governor.CreateDefaultContext()
    q = np.array(exp1_position.robot.initial_q, float)
    sent = q.copy()  # the robot holds this, at rest
    governor.get_state_input_port().FixValue(context, np.concatenate([q, np.zeros(7)]))
    governor.get_q_target_input_port().FixValue(context, Q1)
    governor.get_obstacles_input_port().FixValue(context, ObstacleSet.empty())
    governor.GetInputPort("state_age").FixValue(context, [0.001])
    governor.GetInputPort("state_time").FixValue(context, [np.nan])
    governor.GetInputPort("q_in_force").FixValue(context, sent)
    unsent = q + 0.3 * (Q1 - q) / np.linalg.norm(Q1 - q)  # where withheld ticks had led it
    context.get_mutable_discrete_state(0).set_value(unsent)
    q_v = governor.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).CopyToVector()
    expected = governor.core.update(q, np.zeros(7), sent, Q1, ObstacleSet.empty(),
                                    state_age=0.001 + exp1_position.lcm.command_latency).q_v
    np.testing.assert_allclose(q_v, expected, atol=1e-12)
    assert np.linalg.norm(q_v - sent) < 0.1 < np.linalg.norm(q_v - unsent)  # one step of 0.07
