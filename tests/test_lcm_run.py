"""Controller and robot joined only by LCM (memq://): the same run as a direct diagram up to
the message delay, and the faults at the seam."""

import numpy as np
import pytest
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from erg_drake.cli import main
from erg_drake.erg.core import GOVERNOR_DIAGNOSTICS
from erg_drake.judge import checks
from erg_drake.lcm_io import messages
from erg_drake.run.lcm import build_lcm_diagram
from erg_drake.lcm_io.robot import FRANKA_DRIVER_DIAGNOSTICS
from erg_drake.lcm_io.systems import TORQUE_MODE
from erg_drake.resources import diagrams_dir
from erg_drake.scenario.load import load_scenario, load_scenario_text
from erg_drake import names
from erg_drake.run.simulate import run_scenario
from lcm_bytes import status_bytes  # tests/lcm_bytes.py

# The largest joint difference from the direct run over 4 s of exp. 1 in torque mode:
# τ(x_k) acts one 1 ms period later (libfranka's rate limiter between) and the ERG starts at
# its second tick, having had no state at its first, so the governor's steps differ a little
# when the reference jumps at 1 s (measured 13.5 mrad at 1.17 s with the per-joint rest
# bounds, 7.2 mrad before them); settled, the runs agree within 1 mrad.
EXP1_BOUND = 0.02  # [rad]
EXP1_SETTLED_BOUND = 0.001  # [rad], 2–3.5 s


def scenario(name):
    return load_scenario(diagrams_dir() / f"{name}.yaml")


def robot_record(log) -> dict:
    return dict(zip(log["lcm_robot_names"], log["lcm_robot"].T))


def test_exp1_over_lcm_in_torque_mode_matches_the_direct_run():
    s = scenario("exp1_obstacle_free")
    s.lcm.control_mode = "torque"
    direct = run_scenario(s, duration=4.0, quiet=True).log
    seam = run_scenario(s, duration=4.0, quiet=True, lcm_url="memq://").log
    assert np.abs(direct["q"] - seam["q"]).max() <= EXP1_BOUND
    assert np.abs(direct["q"] - seam["q"])[2000:3500].max() <= EXP1_SETTLED_BOUND
    np.testing.assert_array_equal(seam["lcm_status_counts"][-1], [4000, 0, 0])
    # Sent in the outbox's update at 3.9995 s, the last command is still in flight at 4 s.
    assert seam["lcm_outbox_counts"][-1][0] == 4000
    np.testing.assert_array_equal(seam["lcm_command_counts"][-1], [3999, 0, 0])
    robot = robot_record(seam)
    assert robot["reflex"].max() == 0 and robot["exited"].max() == 0
    assert robot["expired_ticks"][-1] == 0 and robot["clipped_ticks"][-1] == 0
    assert robot["commanded"][3:].min() == 1  # commanded from the third period on
    assert seam["lcm_status_age"][1:].max() == pytest.approx(0.001)
    assert seam["lcm_outbox_counts"][-1][1:].sum() == 0  # none withheld, none clipped
    assert all(c.passed for c in checks.check_log(seam) if c.passed is not None)


def test_exp1_in_position_mode_follows_its_references_through_the_driver_s_loop():
    """Position mode (the default for the ERG): the governor sends q_v every 10 ms and the
    robot side runs drake-franka-driver's PD+g on it; the governor models that loop (its
    gains, a failsafe that holds) from the status, advanced by its age."""
    s = scenario("exp1_obstacle_free")
    log = run_scenario(s, duration=3.4, quiet=True, lcm_url="memq://").log
    ran = load_scenario_text(str(log["scenario_yaml"]))
    assert ran.erg.failsafe.braking is False and ran.controller.kp[0] == pytest.approx(262.5)
    k = np.searchsorted(log["erg_t"], 3.3)
    assert np.abs(log["q"][-1] - log["q_r"][k]).max() < 0.02  # at the first reference
    robot = robot_record(log)
    assert robot["reflex"].max() == 0 and robot["expired_ticks"][-1] == 0
    assert log["lcm_outbox_counts"][-1][3] == 0  # nothing clipped at the seam
    assert 330 <= log["lcm_outbox_counts"][-1][0] <= 341  # one command per ERG period
    names_ = list(log["erg_diagnostic_names"])
    ages = log["erg_diagnostics"][2:, names_.index("state_age")]
    # Status stamped at the end of the step to 9 ms, drained at 9.5 ms, used at 10 ms: 1 ms
    # old, and the command's 0.5 ms to the robot (lcm.command_latency) on top.
    np.testing.assert_allclose(ages, 0.001 + s.lcm.command_latency, atol=1e-9)
    results = checks.check_log(log)
    assert all(c.passed for c in results if c.passed is not None)
    withheld = [c.value for c in results if c.promise.startswith("controller side: commands withheld")]
    assert withheld == ["0 nonfinite, 1 stale, 0 late"]  # the tick at 4.5 ms: no status yet


def test_braking_in_velocity_mode_keeps_its_promises_over_lcm():
    s = scenario("braking_human_walking")  # auto: velocity for the braking QP
    log = run_scenario(s, duration=3.5, quiet=True, lcm_url="memq://").log
    assert log["lcm_obstacle_counts"][-1][0] >= 340  # people at 100 Hz, all taken
    results = [c for c in checks.check_log(log) if c.passed is not None]
    assert results and all(c.passed for c in results), [c.name for c in results if not c.passed]


def step_with(diagram, simulator, until, each_ms=None):
    """Advances 1 ms at a time to `until`, calling each_ms(t) before every step."""
    t = simulator.get_context().get_time()
    while t < until - 1e-9:
        if each_ms is not None:
            each_ms(t)
        t = round(t + 0.001, 6)
        simulator.AdvanceTo(t)


def test_stale_status_holds_q_v_and_withholds_commands():
    s = scenario("exp1_obstacle_free")
    s.lcm.control_mode = "torque"
    lcm = DrakeLcm("memq://")
    diagram = build_lcm_diagram(s, lcm, sides=("controller",))
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    sent = []
    lcm.Subscribe(channel=s.lcm.command_channel, handler=sent.append)
    simulator.Initialize()
    q0 = np.asarray(s.robot.initial_q)

    def robot_streams(t):
        lcm.Publish(s.lcm.status_channel, status_bytes(round(t * 1e6), q0, np.zeros(7)))

    step_with(diagram, simulator, 0.3, robot_streams)
    governor = names.find_system(diagram, names.GOVERNOR)
    q_v = lambda: governor.GetOutputPort("q_applied").Eval(  # noqa: E731
        governor.GetMyContextFromRoot(root)).copy()
    lcm.HandleSubscriptions(0)
    assert len(sent) >= 299
    for data in sent[-3:]:
        assert messages.decode_command(data, TORQUE_MODE).utime > 0
    held = q_v()
    count = len(sent)
    step_with(diagram, simulator, 1.5)  # the robot falls silent at 0.3 s
    lcm.HandleSubscriptions(0)
    assert len(sent) - count <= 6  # a command per period until the status is 5 ms old
    np.testing.assert_array_equal(q_v(), held)  # the reference stepped at 0.5 s; q_v held
    outbox = names.find_system(diagram, names.COMMAND_OUTBOX)
    counts = outbox.GetOutputPort("counts").Eval(outbox.GetMyContextFromRoot(root))
    assert counts[2] >= 1190  # withheld for stale status
    nonfinite = governor.GetOutputPort("diagnostics").Eval(
        governor.GetMyContextFromRoot(root))[GOVERNOR_DIAGNOSTICS.index("nonfinite_inputs")]
    assert nonfinite >= 115


def test_robot_damps_when_commands_stop_and_ignores_garbage():
    """Torque mode: drake-franka-driver applies the newest valid command until it is older
    than --expire_sec, then damping −K_D q̇ (gravity from the robot): the arm slows to rest.
    Garbage and out-of-order commands are counted and ignored."""
    s = scenario("pd_steps")
    s.lcm.control_mode = "torque"
    lcm = DrakeLcm("memq://")
    diagram = build_lcm_diagram(s, lcm, sides=("robot",))
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    simulator.Initialize()
    plant = names.find_system(diagram, names.PLANT)
    inbox = names.find_system(diagram, names.COMMAND_INBOX)
    push = np.array([3.0, 0, 0, 0, 0, 0, 0])  # joint 1 accelerates (no gravity on it)

    def controller(t):
        lcm.Publish(s.lcm.command_channel, messages.make_command(
            utime=round(t * 1e6) + 1, control_mode=TORQUE_MODE, values=push))
        lcm.Publish(s.lcm.command_channel, b"garbage")
        lcm.Publish(s.lcm.command_channel, messages.make_command(
            utime=1, control_mode=TORQUE_MODE, values=-push))  # out of order

    step_with(diagram, simulator, 0.1, controller)  # ~10 rad/s²: 1 rad/s, under q̇_max
    v_moving = plant.GetVelocities(plant.GetMyContextFromRoot(root))[0]
    assert v_moving > 0.5
    counts = inbox.GetOutputPort("counts").Eval(inbox.GetMyContextFromRoot(root))
    assert counts[0] == 100 and counts[1] == 100 and counts[2] == 100
    step_with(diagram, simulator, 1.1)  # silence: expiry, then the driver's damping
    robot = dict(zip(FRANKA_DRIVER_DIAGNOSTICS, names.find_system(diagram, names.LOG_LCM_ROBOT)
                     .FindLog(root).data()[:, -1]))
    assert robot["reflex"] == 0 and robot["exited"] == 0
    expiry = s.lcm.driver.expire_sec
    assert robot["expired_ticks"] >= 1000 - round(expiry * 1000) - 2
    assert abs(plant.GetVelocities(plant.GetMyContextFromRoot(root))[0]) < 1e-3 * v_moving


def test_the_sides_have_commands(capsys):
    for command in ("serve", "sim-robot", "people"):
        with pytest.raises(SystemExit) as done:
            main([command, "--help"])
        assert done.value.code == 0
        assert "--lcm" in capsys.readouterr().out


def test_people_needs_people(capsys):
    assert main(["people", "pd_steps", "--duration", "0.1"]) == 2
    assert "humans: the scenario has no people to publish" in capsys.readouterr().err


def test_serve_and_sim_robot_run_at_real_time(tmp_path, capsys):
    assert main(["sim-robot", "pd_steps", "--duration", "0.3", "--log",
                 str(tmp_path / "robot.npz")]) == 0
    out = capsys.readouterr().out
    assert "overruns > 1 ms" in out and "tick interval p50" in out
    record = np.load(tmp_path / "robot.npz")
    wall, sim = record["timing_wall_t"], record["timing_sim_t"]
    assert sim[-1] == pytest.approx(0.3) and wall[-1] >= 0.29  # paced, not as fast as it can
    robot = dict(zip(record["lcm_robot_names"], record["lcm_robot"].T))
    assert robot["commanded"].max() == 0  # no controller: the driver held its start position
    assert np.abs(record["q"] - record["q"][0]).max() < 1e-3
    assert main(["check", str(tmp_path / "robot.npz")]) == 0  # the robot's log is a run log


@pytest.mark.slow
def test_two_processes_keep_their_promises_with_the_governor_stopped_and_killed(tmp_path):
    """`sim-robot` and `serve` over UDP on loopback (bench seam's trial, unloaded and at
    normal priority): the governor stopped 0.2 s and 2 s (SIGSTOP, SIGCONT), then killed
    (SIGKILL). The driver holds the last verified q_v each time: no reflex, no command
    beyond the limits reaches the robot, the robot's own log passes erg-drake check, and
    after the kill the arm is at rest where it was held."""
    import io
    from erg_drake.bench.seam import run_trial
    from erg_drake.runlog import load_log
    figures = run_trial("exp1_obstacle_free", minutes=1.5, out=tmp_path, stress=0,
                        stops=[(50.0, 0.2), (60.0, 2.0)], kill_at=75.0, after_kill=5.0,
                        robot_priority=None, controller_priority=None, stream=io.StringIO())
    assert figures["events"] == ["controller stopped 200 ms at 50 s",
                                 "controller stopped 2000 ms at 60 s", "controller killed at 75 s"]
    robot = figures["robot"]
    assert robot["reflex"] == 0 and robot["exited"] == 0 and robot["clipped_ticks"] == 0
    assert all(c.passed is not False for c in figures["checks"])
    # The outbox's torque bound is taken at the status, up to command_latency older than the
    # state the governor verified the command from: a command at the edge may be withheld
    # (the verified hold stays in force). Measured: 1 of 5911 alone, 4 of 310 beside CI's
    # other slow tests (issue 24's open point: the bound should be taken at the state the
    # command acts on). How many are sent depends on the load too (late ones are withheld,
    # safely; 169 of them went out under CI's other slow tests, 310 in another CI run):
    # a hundred show the governor was live and commanding. What is promised, nothing sent
    # beyond the bound, is the robot side's torque check above.
    outbox = figures["outbox"]
    assert outbox["sent"] > 100 and outbox["clipped"] <= 0.03 * outbox["sent"]
    log = load_log(tmp_path / "robot.npz")
    assert np.abs(log["v"][-1]).max() < 1e-3  # held at rest after the kill
