"""The LCM seam's systems, each alone in a diagram on an in-process memq:// bus."""

import numpy as np
import pytest
from drake import lcmt_panda_command
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from erg_drake.control.pd_gravity import PdGravityController
from erg_drake.lcm_io import messages
from erg_drake.lcm_io import driver
from erg_drake.lcm_io.robot import FRANKA_DRIVER_DIAGNOSTICS, FrankaDriver, pack, unpack
from erg_drake.lcm_io.systems import (
    MAX_QUEUE,
    OUTBOX_COUNTS,
    POSITION_MODE,
    TORQUE_MODE,
    VELOCITY_MODE,
    CommandBounds,
    CommandInbox,
    CommandOutbox,
    GravityRemoved,
    ObstacleInbox,
    StatusInbox,
    StatusOutbox,
)
from erg_drake.model.chain import ChainModel
from erg_drake.model.robot import make_panda_plant, panda_limits
from erg_drake.obstacles.geometry import ObstacleSet
from lcm_bytes import status_bytes  # tests/lcm_bytes.py, shared with test_lcm_run.py

N = 7
STEP = 0.001
Q0 = np.array([0.1, -0.4, 0.2, -2.0, 0.1, 1.8, 0.7])


def alone(system, lcm):
    builder = DiagramBuilder()
    builder.AddSystem(system)
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    return simulator, system.GetMyContextFromRoot(simulator.get_mutable_context())


def test_status_inbox_takes_valid_status_and_counts_the_rest():
    lcm = DrakeLcm("memq://")
    inbox = StatusInbox(lcm=lcm, channel="S", period=STEP, max_status_age=0.005)
    simulator, context = alone(inbox, lcm)
    assert np.isnan(inbox.GetOutputPort("state").Eval(context)).all()  # nothing yet
    v = np.linspace(-0.1, 0.1, N)
    lcm.Publish("S", status_bytes(1000, Q0, v))
    lcm.Publish("S", b"\x00" * 40)                                   # does not decode
    lcm.Publish("S", status_bytes(2000, Q0, v)[:-3])                 # truncated
    lcm.Publish("S", status_bytes(2000, np.full(N, np.nan), v))      # NaN position
    lcm.Publish("S", status_bytes(3000, Q0, v, num_joints=6)[:-1])   # wrong size
    lcm.Publish("S", status_bytes(500, Q0 + 1, v))                   # older than the newest
    simulator.AdvanceTo(0.0015)
    np.testing.assert_array_equal(inbox.GetOutputPort("state").Eval(context), np.r_[Q0, v])
    np.testing.assert_array_equal(inbox.GetOutputPort("counts").Eval(context), [1, 4, 1])
    assert inbox.GetOutputPort("status_age").Eval(context)[0] == pytest.approx(0.0015)
    simulator.AdvanceTo(0.0062)  # no status for more than max_status_age: no state
    assert np.isnan(inbox.GetOutputPort("state").Eval(context)).all()
    lcm.Publish("S", status_bytes(7000, Q0 - 0.1, v))
    simulator.AdvanceTo(0.0072)
    np.testing.assert_array_equal(inbox.GetOutputPort("state").Eval(context)[:N], Q0 - 0.1)


def test_command_inbox_takes_only_its_mode():
    lcm = DrakeLcm("memq://")
    inbox = CommandInbox(lcm=lcm, channel="C", period=STEP, control_mode=TORQUE_MODE)
    simulator, context = alone(inbox, lcm)
    lcm.Publish("C", messages.make_command(utime=10, control_mode=VELOCITY_MODE,
                                           values=np.ones(N)))
    lcm.Publish("C", messages.make_command(utime=20, control_mode=TORQUE_MODE,
                                           values=np.arange(N, dtype=float)))
    simulator.AdvanceTo(0.0012)
    np.testing.assert_array_equal(inbox.GetOutputPort("command").Eval(context), np.arange(N))
    np.testing.assert_array_equal(inbox.GetOutputPort("counts").Eval(context), [1, 1, 0])


def test_command_inbox_refuses_a_non_finite_command():
    """A torque command with a NaN, as another sender could put it on the wire (the generated
    encoder does not check values): malformed, and the last valid command stays."""
    lcm = DrakeLcm("memq://")
    inbox = CommandInbox(lcm=lcm, channel="C", period=STEP, control_mode=TORQUE_MODE)
    simulator, context = alone(inbox, lcm)
    lcm.Publish("C", messages.make_command(utime=10, control_mode=TORQUE_MODE,
                                           values=np.ones(N)))
    simulator.AdvanceTo(0.0012)
    for bad in (np.nan, np.inf):
        msg = lcmt_panda_command()
        msg.utime, msg.control_mode_expected = 20, TORQUE_MODE
        msg.num_joint_position = msg.num_joint_velocity = 0
        msg.joint_position = msg.joint_velocity = []
        msg.num_joint_torque, msg.joint_torque = N, [0.5, 0.5, bad, 0.5, 0.5, 0.5, 0.5]
        lcm.Publish("C", msg.encode())
    simulator.AdvanceTo(0.0022)
    np.testing.assert_array_equal(inbox.GetOutputPort("command").Eval(context), np.ones(N))
    np.testing.assert_array_equal(inbox.GetOutputPort("counts").Eval(context), [1, 2, 0])


def test_obstacle_inbox_ages_by_the_measurement_time():
    lcm = DrakeLcm("memq://")
    inbox = ObstacleInbox(lcm=lcm, channel="O", period=0.01)
    simulator, context = alone(inbox, lcm)
    assert inbox.GetOutputPort("obstacle_age").Eval(context)[0] == np.inf
    people = ObstacleSet(np.zeros((0, 4)), [[0.5, 0.1, 0.9, 0.12]], np.zeros((0, 7)), ("head",))
    simulator.AdvanceTo(0.02)
    lcm.Publish("O", messages.encode_obstacles(people, utime=15_000))  # measured at 15 ms
    simulator.AdvanceTo(0.035)
    got = inbox.GetOutputPort("obstacles").Eval(context)
    np.testing.assert_array_equal(got.spheres, people.spheres)
    assert got.sphere_regions == ("head",)
    assert inbox.GetOutputPort("obstacle_age").Eval(context)[0] == pytest.approx(0.02)


def received(lcm, channel):
    got = []
    lcm.Subscribe(channel=channel, handler=got.append)
    return got


def simulated_outbox(**kwargs):
    """(lcm, a CommandOutbox on channel C, the messages it sends, its simulator, its context)."""
    lcm = DrakeLcm("memq://")
    outbox = CommandOutbox(lcm=lcm, channel="C", **kwargs)
    got = received(lcm, "C")
    builder = DiagramBuilder()
    builder.AddSystem(outbox)
    simulator = Simulator(builder.Build())
    return lcm, outbox, got, simulator, outbox.GetMyContextFromRoot(simulator.get_mutable_context())


@pytest.mark.parametrize("case", ["valid", "nan", "stale", "stale_velocity"])
def test_command_outbox_never_sends_nan_or_stale_commands(case):
    lcm = DrakeLcm("memq://")
    mode = VELOCITY_MODE if case == "stale_velocity" else TORQUE_MODE
    outbox = CommandOutbox(lcm=lcm, channel="C", period=STEP, control_mode=mode,
                           max_status_age=0.005)
    got = received(lcm, "C")
    builder = DiagramBuilder()
    builder.AddSystem(outbox)
    simulator = Simulator(builder.Build())
    context = outbox.GetMyContextFromRoot(simulator.get_mutable_context())
    command = np.arange(N, dtype=float)
    if case == "nan":
        command[3] = np.nan
    outbox.GetInputPort("command").FixValue(context, command)
    outbox.GetInputPort("status_age").FixValue(
        context, [0.006 if case.startswith("stale") else 0.001])
    simulator.AdvanceTo(0.0105)
    lcm.HandleSubscriptions(0)
    counts = outbox.GetOutputPort("counts").Eval(context)
    if case == "valid":
        assert len(got) == 11 and counts[0] == 11
        decoded = lcmt_panda_command.decode(got[-1])
        assert decoded.utime == 10_000 and decoded.control_mode_expected == TORQUE_MODE
        np.testing.assert_array_equal(decoded.joint_torque, command)
    elif case == "stale_velocity":  # a stop needs no state: q̇ = 0 goes out
        assert len(got) == 11 and counts[2] == 11
        np.testing.assert_array_equal(
            lcmt_panda_command.decode(got[-1]).joint_velocity, np.zeros(N))
    else:
        assert got == [] and counts[1 if case == "nan" else 2] == 11


@pytest.mark.parametrize("mode", [POSITION_MODE, VELOCITY_MODE])
def test_a_command_later_than_its_schedule_is_withheld(mode):
    """On the wall clock, a status's age at the send beyond its age on the simulator's
    (status_age) means the process fell behind: by more than max_lateness, the command is
    withheld and counted (velocity mode sends q̇ = 0: a stop needs no state); on time, it
    is sent."""
    import time

    lcm, outbox, got, simulator, context = simulated_outbox(
        period=STEP, control_mode=mode, max_status_age=0.005, clock="wall", max_lateness=0.05)
    outbox.GetInputPort("status_age").FixValue(context, [0.001])
    field = "joint_position" if mode == POSITION_MODE else "joint_velocity"
    sent = 0
    # Late by 0.2 s / 0.5 s against a 50 ms bound: an on-time tick survives a loaded
    # machine's stall of up to 50 ms between setting status_time and the send.
    lateness = (0.0, 0.2, 0.0, 0.5)
    for tick, late in enumerate(lateness):
        command = np.linspace(0.1, 0.7, N) + 0.01 * tick
        outbox.GetInputPort("command").FixValue(context, command)
        time.sleep(0.003)  # a status 1 ms old is newer than the last command + 1 ms
        outbox.GetInputPort("status_time").FixValue(context, [time.time() - 0.001 - late])
        simulator.AdvanceTo(tick * STEP + STEP / 2)  # the tick at tick · STEP
        lcm.HandleSubscriptions(0)
        counts = outbox.GetOutputPort("counts").Eval(context)
        withheld = counts[OUTBOX_COUNTS.index("withheld_late")]
        expected = command
        if late:
            expected = np.zeros(N) if mode == VELOCITY_MODE else None
        assert withheld == sum(1 for x in lateness[:tick + 1] if x)
        if expected is None:
            assert len(got) == sent  # nothing new went out
        else:
            sent += 1
            assert len(got) == sent
            np.testing.assert_array_equal(getattr(lcmt_panda_command.decode(got[-1]), field),
                                          expected)
        # last_sent: what the robot executes (a withheld command is not), for the governor
        np.testing.assert_array_equal(outbox.GetOutputPort("last_sent").Eval(context),
                                      getattr(lcmt_panda_command.decode(got[-1]), field))
    assert withheld == 2 and counts[OUTBOX_COUNTS.index("sent")] == 2


def test_a_position_command_from_a_status_older_than_the_last_command_is_withheld():
    """A process catching up after a stall runs its ticks back to back: each would be a
    command planned as if the one before had been held a period. Position mode sends only
    a command whose status was measured after the last one sent had acted (1 ms)."""
    lcm, outbox, got, simulator, context = simulated_outbox(
        period=0.01, control_mode=POSITION_MODE, max_status_age=1.0, clock="sim", max_lateness=1.0)
    outbox.GetInputPort("command").FixValue(context, np.linspace(0.1, 0.7, N))
    outbox.GetInputPort("status_age").FixValue(context, [0.001])
    late = OUTBOX_COUNTS.index("withheld_late")
    # (status measured at [s], sent?) for the ticks at 0, 10, 20, 30 ms
    for k, (measured, sent) in enumerate(((-0.001, True), (0.0005, False), (0.0010, True),
                                          (0.0105, False))):
        outbox.GetInputPort("status_time").FixValue(context, [measured])
        simulator.AdvanceTo(k * 0.01 + 0.005)
        lcm.HandleSubscriptions(0)
        counts = outbox.GetOutputPort("counts").Eval(context)
        assert len(got) == sum(x[1] for x in ((-0.001, True), (0.0005, False), (0.0010, True),
                                              (0.0105, False))[:k + 1]), k
        assert counts[late] == (k + 1) - len(got)


def test_torque_mode_commands_carry_no_gravity():
    """PD+g's τ minus g(q) is K_P (q_v − q) − K_D q̇ (Merckaert et al. eq. 9 without its g)."""
    plant = make_panda_plant()
    kp, kd = np.full(N, 400.0), np.full(N, 40.0)
    builder = DiagramBuilder()
    pd = builder.AddSystem(PdGravityController(controller_plant=plant, kp=kp, kd=kd))
    removed = builder.AddSystem(GravityRemoved(controller_plant=plant))
    builder.Connect(pd.GetOutputPort("actuation"), removed.GetInputPort("actuation"))
    builder.ExportInput(pd.get_state_input_port(), "state_pd")
    builder.ExportInput(removed.GetInputPort("state"), "state")
    builder.ExportInput(pd.get_q_applied_input_port(), "q_applied")
    builder.ExportOutput(removed.GetOutputPort("torque"), "torque")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = np.r_[Q0 + rng.normal(0, 0.3, N), rng.normal(0, 0.5, N)]
        q_v = Q0 + rng.normal(0, 0.2, N)
        diagram.GetInputPort("state_pd").FixValue(context, x)
        diagram.GetInputPort("state").FixValue(context, x)
        diagram.GetInputPort("q_applied").FixValue(context, q_v)
        np.testing.assert_allclose(diagram.GetOutputPort("torque").Eval(context),
                                   kp * (q_v - x[:N]) - kd * x[N:], atol=1e-9)


def drake_gravity(plant, q):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return -plant.CalcGravityGeneralizedForces(context)


def driver_params(mode, **changes):
    limits = panda_limits(make_panda_plant())
    kwargs = dict(mode=mode, expire_sec=0.01, low_pass_freq=1000.0, diff_low_pass_freq=30.0,
                  torque_kp_scale=0.3, torque_kd_scale=1.0, torque_coriolis_scale=0.0,
                  torque_inertia_scale=0.0, torque_zero_desired_velocity=True,
                  joint_torque_limit=100.0, tau_max=limits.tau_max, qd_max=limits.qd_max,
                  velocity_bandwidth=250.0, velocity_coriolis=True, communication_ticks=20,
                  brake_kp=np.full(N, 100.0), brake_time=0.01, brake_lock_speed=0.01)
    kwargs.update(changes)
    return driver.Params(**kwargs)


def test_the_driver_state_survives_its_trip_through_drake_state():
    state = driver._replace(driver.initial_state(Q0), seen_utime=1_766_300_000_123_456,
                            message=np.arange(N, dtype=float), reflex="collision", missed=3,
                            dropped=True, first_tick=False)
    back = unpack(pack(state))
    for name in ("seen_utime", "reflex", "missed", "dropped", "first_tick"):
        assert getattr(back, name) == getattr(state, name), name
    for name in ("message", "tau_d", "q_cmd", "hold"):
        np.testing.assert_array_equal(getattr(back, name), getattr(state, name))
    assert unpack(pack(driver.initial_state(Q0))).message is None  # no command yet


@pytest.mark.parametrize("mode", ["torque", "position", "velocity"])
def test_franka_driver_applies_the_driver_model_tick_by_tick(mode):
    """The LeafSystem's actuation at each 1 ms tick is erg_drake.lcm_io.driver.step's τ for
    the command and state of that tick, from the state its previous update committed."""
    plant = make_panda_plant()
    params = driver_params(mode)
    model = driver.dynamics(ChainModel.from_plant(plant, point_frames=[]))
    system = FrankaDriver(params=params, model=model, q_initial=Q0, period=STEP, clock="sim")
    builder = DiagramBuilder()
    builder.AddSystem(system)
    simulator = Simulator(builder.Build())
    context = system.GetMyContextFromRoot(simulator.get_mutable_context())
    rng = np.random.default_rng(5)
    x = np.r_[Q0, np.zeros(N)]
    system.GetInputPort("state").FixValue(context, x)
    system.GetInputPort("command").FixValue(context, np.full(N, np.nan))
    system.GetInputPort("command_utime").FixValue(context, [-1.0])
    simulator.Initialize()
    state = driver.initial_state(Q0)
    for k in range(12):
        t = k / 1000  # exact tick times (k·STEP rounds past the tick at 10 ms)
        x = np.r_[Q0 + rng.normal(0, 0.01, N), rng.normal(0, 0.1, N)]
        command = {"torque": rng.normal(0, 2, N), "velocity": rng.normal(0, 0.2, N),
                   "position": Q0 + rng.normal(0, 0.01, N)}[mode]
        utime = round(t * 1e6) if k % 4 else -1.0  # every fourth tick: no new command
        system.GetInputPort("state").FixValue(context, x)
        if utime >= 0:
            system.GetInputPort("command").FixValue(context, command)
        system.GetInputPort("command_utime").FixValue(context, [utime])
        got = system.GetOutputPort("actuation").Eval(context)
        used = system.GetInputPort("command").Eval(context)
        received = system.GetInputPort("command_utime").Eval(context)[0]
        tau, state, _ = driver.step(params, state, used if received >= 0 else None,
                                    int(received) if received >= 0 else None,
                                    round(context.get_time() * 1e6), x[:N], x[N:], model)
        np.testing.assert_allclose(got, tau, rtol=0, atol=1e-12, err_msg=f"tick {k}")
        simulator.AdvanceTo((k + 1) / 1000)
    d = dict(zip(FRANKA_DRIVER_DIAGNOSTICS, system.GetOutputPort("diagnostics").Eval(context)))
    assert d["reflex"] == 0 and d["exited"] == 0


def test_franka_driver_trips_on_a_torque_beyond_the_limits_and_stops_the_status():
    """Torque mode: a command beyond τ_max trips the reflex once libfranka's rate limiter
    (1000 N·m/s) has ramped the wrist's torque past its 12 N·m, 12–13 ticks on; the driver
    exits, so no status is published after it (StatusOutbox), and the arm brakes."""
    plant = make_panda_plant()
    lcm = DrakeLcm("memq://")
    system = FrankaDriver(params=driver_params("torque"), q_initial=Q0, period=STEP, clock="sim",
                          model=driver.dynamics(ChainModel.from_plant(plant, point_frames=[])))
    status = StatusOutbox(lcm=lcm, channel="S", period=STEP, control_mode=TORQUE_MODE)
    builder = DiagramBuilder()
    builder.AddSystem(system)
    builder.AddSystem(status)
    exited = FRANKA_DRIVER_DIAGNOSTICS.index("exited")
    from pydrake.systems.primitives import Demultiplexer
    split = builder.AddSystem(Demultiplexer([exited, 1, len(FRANKA_DRIVER_DIAGNOSTICS) - exited - 1]))
    builder.Connect(system.GetOutputPort("diagnostics"), split.get_input_port())
    builder.Connect(split.get_output_port(1), status.GetInputPort("robot_mode"))
    builder.Connect(system.GetOutputPort("actuation"), status.GetInputPort("torque"))
    simulator = Simulator(builder.Build())
    root = simulator.get_mutable_context()
    context = system.GetMyContextFromRoot(root)
    x = np.r_[Q0, np.zeros(N)]
    system.GetInputPort("state").FixValue(context, x)
    status.GetInputPort("state").FixValue(status.GetMyContextFromRoot(root), x)
    system.GetInputPort("command").FixValue(context, np.zeros(N))
    system.GetInputPort("command_utime").FixValue(context, [0.0])
    got = received(lcm, "S")
    simulator.Initialize()
    simulator.AdvanceTo(0.0025)
    lcm.HandleSubscriptions(0)
    before = len(got)
    assert before >= 2
    system.GetInputPort("command").FixValue(context, np.full(N, 500.0))
    system.GetInputPort("command_utime").FixValue(context, [3000.0])
    simulator.AdvanceTo(0.0105)
    d = dict(zip(FRANKA_DRIVER_DIAGNOSTICS, system.GetOutputPort("diagnostics").Eval(context)))
    assert d["exited"] == 0 and d["rate_limited_ticks"] >= 7  # still ramping
    system.GetInputPort("command_utime").FixValue(context, [12000.0])  # fresh: not expired
    simulator.AdvanceTo(0.0205)
    lcm.HandleSubscriptions(0)
    d = dict(zip(FRANKA_DRIVER_DIAGNOSTICS, system.GetOutputPort("diagnostics").Eval(context)))
    assert d["exited"] == 1 and driver.REFLEXES[int(d["reflex"]) - 1] == "torque_limit"
    assert before + 8 <= len(got) <= before + 14  # until the tick that tripped, then silence
    tau = system.GetOutputPort("actuation").Eval(context)
    np.testing.assert_allclose(tau, drake_gravity(plant, Q0), atol=1e-9)  # at rest: held


@pytest.mark.parametrize("mode", [TORQUE_MODE, VELOCITY_MODE, POSITION_MODE])
def test_no_command_beyond_the_limits_leaves_the_controller(mode):
    """CommandOutbox clips to CommandBounds (by hand: |τ| <= τ_max with libfranka's g added;
    |q̇| <= q̇_max) and counts it; in position mode a q_cmd whose driver torque
    K_P(q_cmd − q) − K_D q̇ + g leaves ±τ_max is withheld and counted."""
    plant = make_panda_plant()
    limits = panda_limits(plant)
    kp, kd = driver.KP_TABLE * 0.3, driver.KD_TABLE
    bounds = CommandBounds(mode=mode, tau_max=limits.tau_max, qd_max=limits.qd_max,
                           gravity=ChainModel.from_plant(plant, point_frames=[]), kp=kp, kd=kd)
    lcm, outbox, got, simulator, context = simulated_outbox(
        period=STEP, control_mode=mode, max_status_age=0.005, bounds=bounds)
    x = np.r_[Q0, np.linspace(-1.0, 1.0, N)]
    g = drake_gravity(plant, Q0)
    wild = np.full(N, 1e3) * (-1) ** np.arange(N)
    outbox.GetInputPort("command").FixValue(context, wild)
    outbox.GetInputPort("status_age").FixValue(context, [0.001])
    outbox.GetInputPort("state").FixValue(context, x)
    simulator.AdvanceTo(0.0025)
    lcm.HandleSubscriptions(0)
    if mode == POSITION_MODE:
        # beyond the driver's torque bound: withheld (a clipped q_v was never verified);
        # just inside it (by hand), sent as it is
        assert got == [] and outbox.GetOutputPort("counts").Eval(context)[3] == 3
        hi = Q0 + (limits.tau_max + kd * x[N:] - g) / kp
        inside = hi - 1e-9
        outbox.GetInputPort("command").FixValue(context, inside)
        simulator.AdvanceTo(0.0035)
        lcm.HandleSubscriptions(0)
        assert len(got) == 1, "a command within the bound was withheld"
        np.testing.assert_array_equal(lcmt_panda_command.decode(got[-1]).joint_position, inside)
        outbox.GetInputPort("command").FixValue(context, hi + 1e-6)
        simulator.AdvanceTo(0.0045)
        lcm.HandleSubscriptions(0)
        assert len(got) == 1 and outbox.GetOutputPort("counts").Eval(context)[3] == 4
        return
    decoded = lcmt_panda_command.decode(got[-1])
    if mode == TORQUE_MODE:
        sent = np.asarray(decoded.joint_torque)
        assert np.all(np.abs(sent + g) <= limits.tau_max + 1e-9)
        np.testing.assert_allclose(np.abs(sent + g), limits.tau_max, atol=1e-9)
    elif mode == VELOCITY_MODE:
        np.testing.assert_allclose(np.asarray(decoded.joint_velocity),
                                   np.sign(wild) * limits.qd_max, atol=1e-12)
    counts = outbox.GetOutputPort("counts").Eval(context)
    assert counts[0] == 3 and counts[3] == 3  # sent, and clipped each time
    outbox.GetInputPort("command").FixValue(context, np.zeros(N))
    simulator.AdvanceTo(0.0045)
    assert outbox.GetOutputPort("counts").Eval(context)[3] == 3  # within limits: untouched


def test_status_is_aged_by_its_utime_and_must_be_a_pandas_state():
    lcm = DrakeLcm("memq://")
    limits = panda_limits(make_panda_plant())
    inbox = StatusInbox(lcm=lcm, channel="S", period=STEP, max_status_age=0.003, limits=limits)
    simulator, context = alone(inbox, lcm)
    simulator.AdvanceTo(0.1)
    v = np.zeros(N)
    lcm.Publish("S", status_bytes(80_000, Q0, v))  # arrives now, sent 20 ms ago
    simulator.AdvanceTo(0.1005)
    assert inbox.GetOutputPort("status_age").Eval(context)[0] == pytest.approx(0.0205)
    assert np.isnan(inbox.GetOutputPort("state").Eval(context)).all()  # late is old
    lcm.Publish("S", status_bytes(100_600, Q0, v))
    simulator.AdvanceTo(0.1015)
    np.testing.assert_array_equal(inbox.GetOutputPort("state").Eval(context)[:N], Q0)
    far = Q0.copy()
    far[1] = limits.q_max[1] + 0.2
    fast = v.copy()
    fast[6] = 1.6 * limits.qd_max[6]
    for q, qd in ((np.full(N, 1e300), v), (far, v), (Q0, fast)):
        lcm.Publish("S", status_bytes(101_600, q, qd))
    lcm.Publish("S", status_bytes(10_000_000, Q0 + 0.1, v))  # 9.9 s ahead of this clock
    simulator.AdvanceTo(0.1025)
    np.testing.assert_array_equal(inbox.GetOutputPort("counts").Eval(context), [2, 4, 0])
    np.testing.assert_array_equal(inbox.GetOutputPort("state").Eval(context)[:N], Q0)


def test_a_person_missing_from_a_message_is_no_data_not_no_person():
    lcm = DrakeLcm("memq://")
    expected = (("head",), ())  # sphere regions, cylinder regions of the people
    inbox = ObstacleInbox(lcm=lcm, channel="O", period=0.01, expected_regions=expected)
    simulator, context = alone(inbox, lcm)
    person = ObstacleSet(np.zeros((0, 4)), [[0.5, 0.1, 0.9, 0.12]], np.zeros((0, 7)), ("head",))
    nobody = ObstacleSet.empty()
    simulator.AdvanceTo(0.02)
    lcm.Publish("O", messages.encode_obstacles(person, utime=20_000))
    simulator.AdvanceTo(0.035)
    lcm.Publish("O", messages.encode_obstacles(nobody, utime=30_000))       # lost the person
    lcm.Publish("O", messages.encode_obstacles(person, utime=55_000))  # 15 ms ahead at 40 ms
    simulator.AdvanceTo(0.045)
    got = inbox.GetOutputPort("obstacles").Eval(context)
    np.testing.assert_array_equal(got.spheres, person.spheres)  # still the person, older
    np.testing.assert_array_equal(inbox.GetOutputPort("counts").Eval(context), [1, 2, 0])
    assert inbox.GetOutputPort("obstacle_age").Eval(context)[0] == pytest.approx(0.025)


def test_a_flood_is_cut_at_the_queue_bound():
    lcm = DrakeLcm("memq://")
    inbox = CommandInbox(lcm=lcm, channel="C", period=STEP, control_mode=TORQUE_MODE)
    simulator, context = alone(inbox, lcm)
    for _ in range(MAX_QUEUE + 300):
        lcm.Publish("C", b"junk")
    lcm.Publish("C", messages.make_command(utime=5, control_mode=TORQUE_MODE, values=np.ones(N)))
    simulator.AdvanceTo(0.0012)
    np.testing.assert_array_equal(inbox.GetOutputPort("counts").Eval(context),
                                  [1, MAX_QUEUE + 300, 0])
    np.testing.assert_array_equal(inbox.GetOutputPort("command").Eval(context), np.ones(N))
