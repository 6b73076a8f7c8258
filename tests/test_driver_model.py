"""The robot-side model of drake-franka-driver + libfranka (erg_drake.lcm_io.driver), tick by
tick against values worked out by hand from the driver's and libfranka's sources."""

import dataclasses

import numpy as np
import pytest

from erg_drake.lcm_io import driver
from erg_drake.lcm_io.driver import Dynamics, Params, initial_state, step

N = 7
DT = 1e-3
NOW = 1_700_000_000_000_000  # [µs] a wall clock
Q0 = np.array([0.1, -0.4, 0.2, -2.0, 0.1, 1.8, 0.7])
ZERO = np.zeros(N)
TAU_MAX = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
QD_MAX = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
KP = np.array([875.0, 1050.0, 1050.0, 875.0, 175.0, 350.0, 87.5])  # F:196, by hand
KD = np.array([37.5, 50.0, 37.5, 25.0, 5.0, 3.75, 2.5])  # F:201
RATE_STEP = (1000.0 - 1e-3) * 1e-3  # kMaxTorqueRate × kDeltaT [N·m per tick]
# A stand-in arm: an SPD mass matrix with coupling, c = C q̇ linear in q̇, g affine in q.
M_STUB = np.diag([2.0, 2.5, 1.5, 1.2, 0.5, 0.4, 0.2]) + 0.1 * np.ones((N, N))
C_STUB = 0.3
G_STUB = np.array([0.0, -20.0, 1.0, 15.0, 0.5, 2.0, 0.1])


def gravity(q):
    return G_STUB + 10.0 * (np.asarray(q) - Q0)


STUB = Dynamics(gravity=gravity, terms=lambda q, v: (M_STUB, C_STUB * np.asarray(v)))
NO_GRAVITY = Dynamics(gravity=lambda q: np.zeros(N), terms=STUB.terms)


KD_PANDA = np.array([37.5, 50, 37.5, 25, 5, 3.75, 2.5])  # the driver's K_D table


def params(mode, **changes):
    values = dict(driver.driver_defaults(), mode=mode, tau_max=TAU_MAX, qd_max=QD_MAX,
                  velocity_bandwidth=250.0, velocity_coriolis=True, communication_ticks=20,
                  brake_kp=KP, brake_time=0.01, brake_lock_speed=0.01)
    values.update(changes)
    return Params(**values)


def run(p, commands, *, utimes=None, now=None, q=Q0, v=ZERO, model=STUB, state=None):
    """Ticks k = 0, 1, …: the command commands[k] stamped utimes[k] (default NOW + 1000 k,
    a new message every tick), read at now[k] (default the same)."""
    state = initial_state(Q0) if state is None else state
    out = []
    for k, command in enumerate(commands):
        utime = NOW + 1000 * k if utimes is None else utimes[k]
        t = NOW + 1000 * k if now is None else now[k]
        tau, state, diag = step(p, state, command, utime, t, q, v, model)
        out.append((tau, state, diag))
    return out


def test_driver_defaults_are_the_flags():
    assert driver.driver_defaults() == {  # franka_driver.cc:30–93, by hand
        "expire_sec": 0.1, "low_pass_freq": 30.0, "diff_low_pass_freq": 30.0,
        "torque_kp_scale": 1.0, "torque_kd_scale": 1.0, "torque_coriolis_scale": 1.0,
        "torque_inertia_scale": 1.0, "torque_zero_desired_velocity": False,
        "joint_torque_limit": 100.0}
    assert set(driver.DRIVER_FLAGS) <= {f.name for f in dataclasses.fields(Params)}


def test_every_parameter_is_required_and_checked():
    values = dict(driver.driver_defaults(), mode="torque", tau_max=TAU_MAX, qd_max=QD_MAX,
                  velocity_bandwidth=250.0, velocity_coriolis=True, communication_ticks=20,
                  brake_kp=KP, brake_time=0.01, brake_lock_speed=0.01)
    for name in values:
        with pytest.raises(TypeError):
            Params(**{k: x for k, x in values.items() if k != name})
    for bad in ({"mode": "impedance"}, {"expire_sec": -1.0}, {"low_pass_freq": 0.0},
                {"tau_max": -TAU_MAX}, {"communication_ticks": 0}):
        with pytest.raises(ValueError):
            Params(**{**values, **bad})


def test_lowpass_gain_is_libfrankas_closed_form():
    gain = 1e-3 / (1e-3 + 1.0 / (2.0 * np.pi * 30.0))  # lowpass_filter.cpp:24
    assert gain == pytest.approx(0.1586, abs=1e-5)  # ~5.8 ms time constant
    assert params("torque").torque_gain == pytest.approx(gain, rel=1e-15)
    assert params("position").torque_gain == pytest.approx(  # 100 Hz via torque (F:295)
        1e-3 / (1e-3 + 1.0 / (2.0 * np.pi * 100.0)), rel=1e-15)
    assert params("torque", low_pass_freq=1000.0).torque_gain is None  # kMaxCutoffFrequency


def test_torque_step_response_is_first_order():
    # 1 N·m: the filter's first step 0.159 N·m stays under the rate limit (~1 N·m/tick).
    p = params("torque")
    g = 1e-3 / (1e-3 + 1.0 / (2.0 * np.pi * 30.0))
    command = np.full(N, 1.0)
    for k, (tau, state, diag) in enumerate(run(p, [command] * 60, model=NO_GRAVITY), 1):
        np.testing.assert_allclose(tau, 1.0 - (1.0 - g) ** k, rtol=1e-12)
        np.testing.assert_array_equal(state.tau_d, tau)
        assert diag.commanded and not diag.rate_limited


def test_torque_rate_limit_ramps_a_step_at_1000_nm_per_s():
    p = params("torque", low_pass_freq=1000.0)  # libfranka's filter off: the limiter alone
    up = run(p, [np.full(N, 10.0)] * 12, model=NO_GRAVITY)
    for k, (tau, _, diag) in enumerate(up, 1):
        if k <= 10:  # 10 ticks of at most 0.999999 N·m: never faster than 1000 N·m/s
            np.testing.assert_allclose(tau, k * RATE_STEP, rtol=1e-12)
            assert np.all(tau < 10.0) and diag.rate_limited
        else:  # kMaxTorqueRate = 1000 − 1e-3: the 11th tick reaches it
            np.testing.assert_array_equal(tau, 10.0)
    down = run(p, [np.full(N, -10.0)] * 25, model=NO_GRAVITY, state=up[-1][1])
    for k, (tau, _, _) in enumerate(down, 1):
        np.testing.assert_allclose(tau, max(10.0 - k * RATE_STEP, -10.0), rtol=1e-12, atol=1e-12)


def test_rate_limit_acts_on_the_filtered_command():
    # 10 N·m at 30 Hz: the filter's first step (1.59 N·m) is limited to 0.999999 N·m.
    p = params("torque")
    tau, state, diag = run(p, [np.full(N, 10.0)], model=NO_GRAVITY)[0]
    np.testing.assert_allclose(tau, RATE_STEP, rtol=1e-12)
    assert diag.rate_limited and np.all(state.output == 10.0)


def test_gravity_is_added_after_the_filter_and_the_limiter():
    # The user's τ (τ_J_d) is filtered and limited; g(q) of the configured load is not.
    p = params("torque", low_pass_freq=1000.0)
    state = initial_state(Q0)
    tau, state, _ = step(p, state, ZERO, NOW, NOW, Q0, ZERO, STUB)
    np.testing.assert_array_equal(tau, G_STUB)  # −20 and 15 N·m at once, no ramp
    q = Q0 + 0.5  # g jumps by 5 N·m on every joint
    tau, state, _ = step(p, state, ZERO, NOW + 1000, NOW + 1000, q, ZERO, STUB)
    np.testing.assert_allclose(tau, G_STUB + 5.0, rtol=1e-12)
    np.testing.assert_array_equal(state.tau_d, ZERO)


def test_torque_expiry_at_the_boundary_and_in_the_future():
    p = params("torque", torque_kd_scale=2.0)
    tau_user = np.linspace(-1.0, 1.0, N)
    v = np.linspace(0.1, 0.7, N)
    for utime, expired in ((NOW - 100_000, False), (NOW - 100_001, True),
                           (NOW + 100_000, False), (NOW + 100_001, True)):
        _, state, diag = step(p, initial_state(Q0), tau_user, utime, NOW, Q0, v, STUB)
        assert (diag.expired, diag.commanded) == (expired, not expired), utime
        expected = -2.0 * KD * v if expired else tau_user  # F:645–653, × kd_scale
        np.testing.assert_allclose(state.output, expected, rtol=1e-15)
    # Before the first message: the same damping (and the robot's gravity).
    _, state, diag = step(p, initial_state(Q0), None, 0, NOW, Q0, v, STUB)
    assert not diag.commanded and not diag.expired
    np.testing.assert_allclose(state.output, -2.0 * KD * v, rtol=1e-15)


def test_expire_sec_is_truncated_to_whole_microseconds():
    p = params("torque", expire_sec=1.9e-6)  # static_cast<uint32_t>(1.9): 1 µs
    assert p.expire_usec == 1
    assert not step(p, initial_state(Q0), ZERO, NOW - 1, NOW, Q0, ZERO, STUB)[2].expired
    assert step(p, initial_state(Q0), ZERO, NOW - 2, NOW, Q0, ZERO, STUB)[2].expired


def test_an_expired_message_stays_dropped_until_a_new_one():
    # A message stamped 100.001 ms ahead expires; the driver reset it, so it is not taken
    # again when the clock catches up; the next message (another utime) is.
    p = params("torque")
    command = np.full(N, 0.5)
    utime = NOW + 100_001
    now = [NOW + 1000 * k for k in range(5)]
    out = run(p, [command] * 5, utimes=[utime] * 5, now=now)
    assert [d.expired for _, _, d in out] == [True] * 5
    _, state, diag = step(p, out[-1][1], command, NOW + 4000, NOW + 5000, Q0, ZERO, STUB)
    assert diag.commanded and not diag.expired


def test_position_mode_never_expires_and_holds_the_last_q():
    p = params("position")
    target = Q0 + np.linspace(-0.02, 0.02, N)
    out = run(p, [target] * 3000, utimes=[0] * 3000)  # stamped 1970: 53 years old
    assert all(d.commanded and not d.expired for _, _, d in out)
    np.testing.assert_allclose(out[-1][1].q_cmd, target, atol=1e-12)  # (1 − g)^3000 ≈ 0
    # No new message ever again: it still tracks the last one.
    _, state, diag = step(p, out[-1][1], target, 0, NOW + 10**9, Q0, ZERO, STUB)
    assert diag.commanded and not diag.expired


def test_position_mode_law_by_hand():
    p = params("position", torque_inertia_scale=0.5, torque_coriolis_scale=2.0)
    gq = 1e-3 / (1e-3 + 1.0 / (2.0 * np.pi * 30.0))  # --low_pass_freq
    gd = gq  # --diff_low_pass_freq, also 30 Hz
    g100 = 1e-3 / (1e-3 + 1.0 / (2.0 * np.pi * 100.0))  # libfranka's τ filter (F:295)
    # Tick 0, no message: q̃ = q, ṽ = ã = 0, τ = −kd q̇ + 2 c.
    v0 = np.full(N, 0.001)
    _, state, _ = step(p, initial_state(Q0), None, 0, NOW, Q0, v0, STUB)
    np.testing.assert_allclose(state.output, -KD * v0 + 2.0 * C_STUB * v0, rtol=1e-12)
    tau_d0 = state.tau_d.copy()
    # Tick 1: q_cmd = q0 + 0.01 arrives; the arm at q1 with q̇1.
    q_cmd = Q0 + 0.01
    q1 = Q0 + 0.002
    v1 = np.linspace(-0.01, 0.01, N)
    tau, state, _ = step(p, state, q_cmd, NOW, NOW, q1, v1, STUB)
    q_tilde = Q0 + gq * 0.01
    v_tilde = gd * (q_tilde - Q0) / DT
    a_tilde = gd * v_tilde / DT
    np.testing.assert_allclose(state.q_cmd, q_tilde, rtol=1e-12)
    np.testing.assert_allclose(state.v_cmd, v_tilde, rtol=1e-12)
    np.testing.assert_allclose(state.a_cmd, a_tilde, rtol=1e-12)
    expected = (-KP * (q1 - q_tilde) - KD * (v1 - v_tilde) + 0.5 * M_STUB @ a_tilde
                + 2.0 * C_STUB * v1)
    np.testing.assert_allclose(state.output, expected, rtol=1e-12)
    # libfranka: 100 Hz against τ_J_d, at most 0.999999 N·m from it, then + g(q1).
    filtered = g100 * expected + (1 - g100) * tau_d0
    limited = tau_d0 + np.clip(filtered - tau_d0, -RATE_STEP, RATE_STEP)
    np.testing.assert_allclose(tau, limited + gravity(q1), rtol=1e-12)


def test_position_mode_first_tick_takes_the_command_unfiltered():
    p = params("position")
    target = Q0 + 0.05
    _, state, _ = step(p, initial_state(Q0), target, 0, NOW, Q0, ZERO, STUB)
    np.testing.assert_array_equal(state.q_cmd, target)  # F:518–519
    np.testing.assert_array_equal(state.v_cmd, ZERO)
    np.testing.assert_allclose(state.output, KP * 0.05, rtol=1e-12)


def ramp(rate, ticks):
    return [Q0 + rate * k * DT for k in range(ticks)]


def test_position_mode_differences_a_ramp():
    # q's filter off (1 kHz): q̃ is the ramp itself, its difference exactly the rate, and
    # ṽ its 30 Hz step response from 0 (tick 0 has ṽ = 0).
    p = params("position", low_pass_freq=1000.0)
    gd = 1e-3 / (1e-3 + 1.0 / (2.0 * np.pi * 30.0))
    rate = np.linspace(-0.5, 0.5, N)
    out = run(p, ramp(rate, 40))
    for k, (_, state, _) in enumerate(out):
        np.testing.assert_allclose(state.v_cmd, rate * (1 - (1 - gd) ** k), rtol=1e-9,
                                   atol=1e-12)
    np.testing.assert_allclose(out[1][1].a_cmd, gd * gd * rate / DT, rtol=1e-9)


def test_torque_zero_desired_velocity_drops_only_the_pd_velocity_reference():
    rate = np.linspace(-0.5, 0.5, N)
    plain = run(params("position"), ramp(rate, 30))
    zeroed = run(params("position", torque_zero_desired_velocity=True), ramp(rate, 30))
    for (_, a, _), (_, b, _) in zip(plain, zeroed):
        np.testing.assert_array_equal(a.a_cmd, b.a_cmd)  # still differenced
        np.testing.assert_allclose(a.output - b.output, KD * a.v_cmd, rtol=1e-9, atol=1e-12)
    assert np.all(np.abs(plain[-1][1].v_cmd[[0, 6]]) > 0.1)


def test_velocity_mode_limits_a_step_by_jerk_then_acceleration():
    p = params("velocity", low_pass_freq=1000.0)
    command = np.zeros(N)
    command[0] = 1.0
    j, a = 5000.0 - 1e-3, 10.0 - 1e-3  # FR3, libfranka 0.10.0
    out = run(p, [command] * 2, model=NO_GRAVITY)
    dq1 = j * DT * DT  # the jerk limit from rest
    assert out[0][1].dq_d[0] == pytest.approx(dq1, rel=1e-12)
    assert out[1][1].dq_d[0] == pytest.approx(dq1 + a * DT, rel=1e-12)  # 2 j dt > a
    np.testing.assert_array_equal(out[1][1].dq_d[1:], 0.0)
    # The modelled joint loop: λ M (q̇_d − q̇) + c + g, q̇ = 0 here.
    tau = out[0][0]
    np.testing.assert_allclose(tau, M_STUB @ (250.0 * out[0][1].dq_d), rtol=1e-12)


def test_velocity_mode_saturates_at_fr3s_velocity_limit():
    p = params("velocity")
    command = np.zeros(N)
    command[1] = 5.0  # FR3's joint 2: 1 rad/s (− 1e-3)
    out = run(p, [command] * 2000, model=NO_GRAVITY)
    speeds = np.array([s.dq_d[1] for _, s, _ in out])
    assert speeds.max() <= 0.999 + 1e-12
    assert speeds[-1] == pytest.approx(0.999, abs=1e-9)


def test_velocity_mode_approaches_the_limit_as_libfranka_brakes_its_acceleration():
    # Near v_max the acceleration bound is (j/a)·(v_max − q̇_d): the gap shrinks by
    # 1 − (j/a)·dt = 0.49995 a tick (rate_limiting.cpp:95–96).
    p = params("velocity")
    command = np.zeros(N)
    command[1] = 5.0
    out = run(p, [command] * 400, model=NO_GRAVITY)
    gap = 0.999 - np.array([s.dq_d[1] for _, s, _ in out])
    ratio = 1.0 - (4999.999 / 9.999) * DT
    near = np.flatnonzero((gap[:-1] < 9.999 / (4999.999 / 9.999)) & (gap[:-1] > 1e-9))
    assert len(near) > 10
    np.testing.assert_allclose(gap[near + 1] / gap[near], ratio, rtol=1e-6)


def test_velocity_mode_filters_a_small_step_first_order():
    # 1 mrad/s: below every limit, libfranka's 30 Hz filter against q̇_d alone.
    p = params("velocity")
    g = 1e-3 / (1e-3 + 1.0 / (2.0 * np.pi * 30.0))
    out = run(p, [np.full(N, 1e-3)] * 30, model=NO_GRAVITY)
    for k, (_, state, diag) in enumerate(out, 1):
        np.testing.assert_allclose(state.dq_d, 1e-3 * (1 - (1 - g) ** k), rtol=1e-9)
        assert not diag.rate_limited


def test_velocity_mode_stops_after_expiry():
    p = params("velocity")
    command = np.full(N, 0.3)
    fresh = run(p, [command] * 300, model=NO_GRAVITY)
    assert fresh[-1][1].dq_d == pytest.approx(command, abs=1e-6)
    state = fresh[-1][1]
    last_utime = NOW + 1000 * 299
    for k in range(1, 800):  # no new message: 100 ms later it expires
        now = last_utime + 1000 * k
        _, state, diag = step(p, state, command, last_utime, now, Q0, ZERO, NO_GRAVITY)
        assert diag.expired == (k > 100)
        if diag.expired:
            np.testing.assert_array_equal(state.output, ZERO)
    assert np.abs(state.dq_d).max() < 1e-6


def test_velocity_loop_torque_is_clipped_not_a_reflex():
    p = params("velocity")
    state = dataclasses.replace(initial_state(Q0), dq_d=np.full(N, 0.5))
    tau, _, diag = step(p, state, None, 0, NOW, Q0, np.full(N, -2.0), NO_GRAVITY)
    assert diag.clipped and not diag.reflex
    np.testing.assert_array_equal(np.abs(tau), TAU_MAX)


def assert_latched(p, state, cause, model=STUB):
    """Braked for good: a fresh command and an arm at rest change nothing."""
    for k in range(3):
        tau, state, diag = step(p, state, np.full(N, 0.1), NOW + 10**6 + k, NOW + 10**6 + k,
                                state.hold, ZERO, model)
        assert diag.reflex == cause and diag.exited and not diag.commanded
        np.testing.assert_allclose(tau, model.gravity(state.hold), rtol=1e-12)
    return state


def test_joint_velocity_reflex_trips_beyond_qd_max_and_latches():
    p = params("torque")
    v = np.zeros(N)
    v[5] = QD_MAX[5]
    _, state, diag = step(p, initial_state(Q0), ZERO, NOW, NOW, Q0, v, STUB)
    assert not diag.reflex
    v[5] = np.nextafter(QD_MAX[5], np.inf)
    tau, state, diag = step(p, state, ZERO, NOW, NOW, Q0, v, STUB)
    assert diag.reflex == "joint_velocity" and diag.exited
    brake = np.clip(-M_STUB @ v / 0.01 + C_STUB * v + gravity(Q0), -TAU_MAX, TAU_MAX)
    np.testing.assert_allclose(tau, brake, rtol=1e-12)
    assert tau[5] == -TAU_MAX[5] and diag.clipped
    assert_latched(p, state, "joint_velocity")


def test_torque_limit_reflex_trips_beyond_tau_max():
    g = np.zeros(N)
    g[4] = TAU_MAX[4] - 0.5  # 11.5 N·m of gravity on joint 5
    model = Dynamics(gravity=lambda q: g, terms=None)
    p = params("torque", low_pass_freq=1000.0)
    command = np.zeros(N)
    command[4] = 0.5
    tau, state, diag = step(p, initial_state(Q0), command, NOW, NOW, Q0, ZERO, model)
    assert tau[4] == TAU_MAX[4] and not diag.reflex
    command[4] = 0.5 + 1e-9
    _, state, diag = step(p, state, command, NOW + 1, NOW + 1, Q0, ZERO, model)
    assert diag.reflex == "torque_limit"
    assert_latched(p, state, "torque_limit", model)


def test_collision_reflex_needs_the_external_torque():
    p = params("torque")
    tau_ext = np.zeros(N)
    tau_ext[2] = -100.0  # --joint_torque_limit's default
    _, state, diag = step(p, initial_state(Q0), ZERO, NOW, NOW, Q0, ZERO, STUB,
                          tau_ext=tau_ext)
    assert not diag.reflex
    tau_ext[2] = np.nextafter(-100.0, -np.inf)
    _, state, diag = step(p, state, ZERO, NOW, NOW, Q0, ZERO, STUB, tau_ext=tau_ext)
    assert diag.reflex == "collision"
    assert_latched(p, state, "collision")


def test_communication_reflex_after_n_unanswered_packets():
    p = params("torque", low_pass_freq=1000.0, communication_ticks=20)
    command = np.full(N, 0.5)
    tau, state, _ = step(p, initial_state(Q0), command, NOW, NOW, Q0, ZERO, STUB)
    for _ in range(2):
        for k in range(19):  # the robot keeps τ_J_d (+ g at the measured q)
            q = Q0 + 0.01 * k
            tau, state, diag = step(p, state, command, NOW, NOW, q, ZERO, STUB,
                                    answered=False)
            assert not diag.reflex
            np.testing.assert_allclose(tau, 0.5 + gravity(q), rtol=1e-12)
        tau, state, diag = step(p, state, command, NOW, NOW, Q0, ZERO, STUB)  # one answer
        assert not diag.reflex and state.missed == 0
    for k in range(20):
        _, state, diag = step(p, state, command, NOW, NOW, Q0, ZERO, STUB, answered=False)
        assert bool(diag.reflex) == (k == 19)
    assert diag.reflex == "communication"
    assert_latched(p, state, "communication")


def test_velocity_mode_unanswered_packet_keeps_the_acceleration():
    p = params("velocity", low_pass_freq=1000.0)
    command = np.full(N, 1.0)
    _, state, _ = run(p, [command] * 3, model=NO_GRAVITY)[-1]
    _, held, _ = step(p, state, command, NOW, NOW, Q0, ZERO, NO_GRAVITY, answered=False)
    np.testing.assert_allclose(held.dq_d, state.dq_d + state.ddq_d * DT, rtol=1e-15)


def test_a_nonfinite_command_stops_the_driver_unless_expired():
    p = params("torque")
    command = np.full(N, 1.0)
    command[3] = np.nan
    _, state, diag = step(p, initial_state(Q0), command, NOW - 200_000, NOW, Q0, ZERO, STUB)
    assert not diag.reflex and diag.expired  # the driver never reads an expired message
    _, state, diag = step(p, initial_state(Q0), command, NOW, NOW, Q0, ZERO, STUB)
    assert diag.reflex == "nonfinite"


def test_the_brake_holds_where_the_arm_comes_to_rest():
    p = params("torque")
    v = np.zeros(N)
    v[0] = 3.0  # beyond q̇_max: trips at Q0
    _, state, _ = step(p, initial_state(Q0), ZERO, NOW, NOW, Q0, v, STUB)
    np.testing.assert_array_equal(state.hold, Q0)
    q = Q0 + 0.05
    _, state, _ = step(p, state, ZERO, NOW, NOW, q, np.full(N, 0.02), STUB)
    np.testing.assert_array_equal(state.hold, q)  # still moving: follows q
    q_rest = q + 0.001
    v_slow = np.full(N, 0.005)
    tau, state, diag = step(p, state, ZERO, NOW, NOW, q_rest, v_slow, STUB)
    np.testing.assert_array_equal(state.hold, q)  # at rest (< 0.01 rad/s): locked
    expected = KP * (q - q_rest) - M_STUB @ v_slow / 0.01 + C_STUB * v_slow + gravity(q_rest)
    np.testing.assert_allclose(tau, expected, rtol=1e-12)
    assert diag.reflex == "joint_velocity"


def test_chain_model_dynamics_match_drake():
    from erg_drake.model.chain import ChainModel
    from erg_drake.model.robot import make_panda_plant

    plant = make_panda_plant()
    context = plant.CreateDefaultContext()
    model = driver.dynamics(ChainModel.from_plant(plant, point_frames=[]))
    v = np.linspace(-0.5, 0.5, N)
    plant.SetPositions(context, Q0)
    plant.SetVelocities(context, v)
    np.testing.assert_allclose(model.gravity(Q0), -plant.CalcGravityGeneralizedForces(context),
                               atol=1e-9)
    M, c = model.terms(Q0, v)
    np.testing.assert_allclose(M, plant.CalcMassMatrix(context), atol=1e-9)
    np.testing.assert_allclose(c, plant.CalcBiasTerm(context), atol=1e-9)


def test_the_driver_keeps_its_own_copy_of_the_message():
    p = params("torque", low_pass_freq=1000.0)
    command = np.full(N, 0.5)
    _, state, _ = step(p, initial_state(Q0), command, NOW, NOW, Q0, ZERO, NO_GRAVITY)
    command[:] = 7.0  # the caller's buffer changes, no new message
    tau, state, diag = step(p, state, command, NOW, NOW, Q0, ZERO, NO_GRAVITY)
    np.testing.assert_array_equal(tau, 0.5)
    tau, _, _ = step(p, state, None, NOW, NOW, Q0, ZERO, NO_GRAVITY)  # none passed: the same
    np.testing.assert_array_equal(tau, 0.5)


def _braked_speeds(brake, v0: np.ndarray, ticks: int = 300) -> np.ndarray:
    """Drake's 1 ms discrete Panda under a brake law τ = brake(q, q̇) clipped to ±τ_max,
    the torque of one tick acting over the next (as the stand-in applies it)."""
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from erg_drake.model.robot import add_panda, panda_limits
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.001), builder)
    add_panda(plant)
    plant.Finalize()
    tau_max = panda_limits(plant).tau_max
    simulator = Simulator(builder.Build())
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(context, Q0)
    plant.SetVelocities(context, v0)
    speeds = []
    for k in range(ticks):
        q, v = plant.GetPositions(context), plant.GetVelocities(context)
        speeds.append(v.copy())
        plant.get_actuation_input_port().FixValue(context, np.clip(brake(q, v), -tau_max, tau_max))
        simulator.AdvanceTo((k + 1) * 0.001)
    return np.array(speeds)


def test_the_stand_in_s_brake_stops_the_arm_without_chatter():
    """After a reflex the stand-in brakes through M (driver._braked): from 1.5 rad/s on
    every joint, Drake's plant stops within 0.3 s and no joint's speed alternates in sign
    tick by tick. A diagonal damping of 5 × K_D (the law before) never stops: the wrist's
    explicit damping chatters, tick by tick, at ±τ_max."""
    from erg_drake.model.chain import ChainModel
    from erg_drake.model.robot import make_panda_plant
    model = driver.dynamics(ChainModel.from_plant(make_panda_plant(), point_frames=[]))
    p = params("torque")
    v0 = np.full(N, 1.5)

    def brake(q, v):
        tau, _, _ = driver._braked(p, initial_state(q), q, v, model, "joint_velocity")
        return tau

    speeds = _braked_speeds(brake, v0)
    assert np.abs(speeds[-1]).max() < 0.01, speeds[-1]
    moving = np.abs(speeds) > 1e-3
    alternating = (np.sign(speeds[2:]) == np.sign(speeds[:-2])) & (np.sign(speeds[1:-1]) != np.sign(speeds[2:]))
    assert not np.any(alternating & moving[2:]), "chatter"
    diagonal = _braked_speeds(lambda q, v: -5 * KD_PANDA * v + model.gravity(q), v0)
    assert np.abs(diagonal[-1]).max() > 0.1  # the law before did not stop the arm
