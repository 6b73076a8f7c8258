"""`erg-drake bench seam`: the real-time seam as a lab would run it, measured.

Two processes on this machine joined by UDP multicast on loopback (`udpm://…?ttl=0`):
`erg-drake sim-robot --with-people` (the simulated Panda behind drake-franka-driver's
loop, and the scenario's people, on one clock) and `erg-drake serve` (the controller),
while `--stress` busy processes keep every core loaded at normal priority. The robot side
runs under SCHED_FIFO (`--robot-priority`: it stands in for hardware that never falls
behind); the controller at normal priority unless `--controller-priority` is given. The
scenario's references (and its people's motion) are repeated for `--minutes`. During the
run (timed from the controller's first logged chunk, once it runs) the controller is
stopped (SIGSTOP) for each of `--stops` seconds and resumed
(SIGCONT), then killed (SIGKILL, `--kill-at`), and the robot side goes on for
`--after-kill` seconds: a driver in position mode holds the last q.

Printed: the robot's 1 kHz tick intervals, the command intervals and ages the robot saw,
the status ages the governor saw (p50, p99, p99.9, max), the update times, the reflex trips
and clipped commands, and `erg-drake check` on the robot's log (its true state and true
people). Timing depends on this machine's load: a figure from one run is not a property
of the code.
"""

from __future__ import annotations

import copy
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from erg_drake import names
from erg_drake.erg.core import GOVERNOR_DIAGNOSTICS
from erg_drake.files import atomic_write
from erg_drake.judge.checks import check_log, format_table
from erg_drake.resources import resolve_scenario_path
from erg_drake.lcm_io.systems import OUTBOX_COUNTS
from erg_drake.run.realtime import samples_of_killed_run
from erg_drake.run.simulate import LOG_CHUNK_SECONDS
from erg_drake.runlog import load_log
from erg_drake.scenario.load import dump_scenario, load_scenario
from erg_drake.schema import Scenario

URL = "udpm://239.255.76.67:7667?ttl=0"
PERCENTILES = (50, 99, 99.9)
STARTUP_ALLOWANCE = 120.0  # [s] the robot runs on while the controller starts


def repeated(scenario: Scenario, duration: float) -> Scenario:
    """The scenario with its references, plate waypoints and people's keyframes and
    approaches repeated every scenario.duration until `duration` [s]."""
    s = copy.deepcopy(scenario)
    period = scenario.duration
    repeats = int(np.ceil(duration / period))
    s.duration = duration

    def tiled(items, attribute="t"):
        out = []
        for k in range(repeats):
            for item in items:
                copied = copy.deepcopy(item)
                setattr(copied, attribute, getattr(item, attribute) + k * period)
                out.append(copied)
        return out

    if s.references:
        # Each period starts from robot.initial_q, as the scenario does at t = 0.
        first = copy.deepcopy(s.references[0])
        first.t, first.q, first.pose = 0.0, list(scenario.robot.initial_q), None
        base = s.references if s.references[0].pose is not None else [first] + s.references
        s.references = tiled(base)
    if s.plate is not None:
        s.plate.waypoints = tiled(s.plate.waypoints)
    for human in s.humans:
        if human.keyframes:
            human.keyframes = tiled(human.keyframes)
        if human.approaches:
            human.approaches = tiled(human.approaches, "t_start")
    return s


def percentiles(values) -> str:
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    if not len(values):
        return "none"
    cells = [f"p{p:g} {np.percentile(values, p) * 1e3:.2f}" for p in PERCENTILES]
    return ", ".join(cells) + f", max {values.max() * 1e3:.2f} ms"


def _stress(count: int) -> list[subprocess.Popen]:
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(count)]


def run_trial(scenario_name: str, *, minutes: float, out: Path, stress: int, stops,
              kill_at: float | None, after_kill: float, robot_priority: int | None,
              controller_priority: int | None, url: str = URL, stream=None) -> dict:
    """One two-process trial (module docstring); returns its figures."""
    stream = sys.stdout if stream is None else stream
    out.mkdir(parents=True, exist_ok=True)
    base = load_scenario(resolve_scenario_path(scenario_name))
    controller_time = minutes * 60.0
    # The controller's start-up comes first (STARTUP_ALLOWANCE); after a kill the robot is
    # stopped (SIGINT: it writes its log) `after_kill` seconds on.
    robot_time = controller_time + (after_kill if kill_at is not None else 0.0) + 5.0 \
        + STARTUP_ALLOWANCE
    scenario = repeated(base, robot_time)
    path = out / f"{base.name}_{minutes:g}min.yaml"
    atomic_write(path, lambda f: f.write(dump_scenario(scenario).encode()))
    command = [sys.executable, "-m", "erg_drake.cli"]
    robot_args = command + ["sim-robot", str(path), "--lcm", url, "--with-people",
                            "--duration", f"{robot_time:g}", "--log", str(out / "robot.npz")]
    if robot_priority is not None:
        robot_args += ["--realtime-priority", str(robot_priority)]
    serve_args = command + ["serve", str(path), "--lcm", url, "--duration",
                            f"{controller_time:g}", "--log", str(out / "controller.npz")]
    if controller_priority is not None:
        serve_args += ["--realtime-priority", str(controller_priority)]
    loads = _stress(stress)
    events = []
    try:
        robot = subprocess.Popen(robot_args, stdout=open(out / "robot.out", "w"),
                                 stderr=subprocess.STDOUT)
        time.sleep(3.0)  # its kernels load, its status flows
        serve = subprocess.Popen(serve_args, stdout=open(out / "controller.out", "w"),
                                 stderr=subprocess.STDOUT)
        # The schedule counts from the controller's first logged chunk (LOG_CHUNK_SECONDS of
        # its clock): its start-up (imports, warm-up) takes from seconds to a minute.
        first = out / "controller.npz.parts" / "chunk_00001.npz"
        while not first.exists() and serve.poll() is None:
            time.sleep(0.05)
        start = time.monotonic() - LOG_CHUNK_SECONDS
        schedule = sorted([(at, "stop", seconds) for at, seconds in stops]
                          + ([(kill_at, "kill", 0.0)] if kill_at is not None else []))
        for at, what, seconds in schedule:
            time.sleep(max(0.0, start + at - time.monotonic()))
            if serve.poll() is not None:
                break
            if what == "stop":
                os.kill(serve.pid, signal.SIGSTOP)
                time.sleep(seconds)
                os.kill(serve.pid, signal.SIGCONT)
                events.append(f"controller stopped {seconds * 1e3:g} ms at {at:g} s")
            else:
                serve.kill()
                events.append(f"controller killed at {at:g} s")
                serve.wait()
                time.sleep(after_kill)
                robot.send_signal(signal.SIGINT)
        serve.wait()
        robot.wait()
    finally:
        for p in loads:
            p.kill()
    figures = {"events": events}
    robot_log = load_log(out / "robot.npz")
    figures["checks"] = check_log(robot_log)
    wall = robot_log["timing_wall_t"]
    figures["robot_ticks"] = percentiles(np.diff(wall))
    if "lcm_command_age" in robot_log:
        received = robot_log["lcm_command_counts"][:, 0]  # cumulative: +1 per new command
        arrivals = robot_log["lcm_t"][1:][np.diff(received) > 0]
        figures["command_interval"] = percentiles(np.diff(arrivals))
        figures["command_age"] = percentiles(robot_log["lcm_command_age"])
    controller = (np.load(out / "controller.npz") if (out / "controller.npz").exists()
                  else samples_of_killed_run(out / "controller.npz"))  # killed: its chunks
    if controller is not None:
        if names.LOG_ERG_DIAGNOSTICS in controller:  # at each update, as the governor used it
            age = (controller[names.LOG_ERG_DIAGNOSTICS][:, GOVERNOR_DIAGNOSTICS.index("state_age")]
                   - scenario.lcm.command_latency)
            figures["status_age_at_update"] = percentiles(age[np.isfinite(age)])
        else:  # sampled every logger period between drains
            figures["status_age"] = percentiles(controller[names.LOG_LCM_STATUS][:, 0])
        if names.LOG_ERG_COMPUTE_TIME in controller:
            figures["update"] = percentiles(controller[names.LOG_ERG_COMPUTE_TIME][:, 0])
        if "timing_wall_t" in controller:
            figures["controller_ticks"] = percentiles(np.diff(controller["timing_wall_t"]))
        if names.LOG_LCM_OUTBOX in controller:
            figures["outbox"] = dict(zip(OUTBOX_COUNTS, controller[names.LOG_LCM_OUTBOX][-1]))
    figures["robot"] = dict(zip([str(n) for n in robot_log["lcm_robot_names"]],
                                robot_log["lcm_robot"][-1]))
    for line in ([f"{base.name}: {minutes:g} min, {stress} stress processes; "
                  f"{', '.join(events) or 'no stops'}"]
                 + [f"  {k}: {v}" for k, v in figures.items() if k not in ("checks", "events")]
                 + [format_table(figures["checks"])]):
        print(line, file=stream, flush=True)
    return figures


def _stops(text: str, minutes: float):
    """'0.05,0.2,2' → stops of those seconds spread over the run's middle."""
    seconds = [float(s) for s in text.split(",") if s.strip()]
    total = minutes * 60.0
    return [(total * (k + 1) / (len(seconds) + 2), s) for k, s in enumerate(seconds)]


def add_arguments(parser) -> None:
    parser.add_argument("--scenario", default="exp1_obstacle_free",
                        help="seam: the scenario (its references repeated)")
    parser.add_argument("--minutes", type=float, default=1.0, help="seam: controller run time")
    parser.add_argument("--stress", type=int, default=2, help="seam: busy processes")
    parser.add_argument("--stops", default="0.05,0.2,2",
                        help="seam: controller stops [s], comma-separated ('' none)")
    parser.add_argument("--kill", action="store_true",
                        help="seam: kill the controller near the end; the robot goes on")
    parser.add_argument("--after-kill", type=float, default=30.0,
                        help="seam: robot time after the kill [s]")
    parser.add_argument("--robot-priority", type=int, default=80,
                        help="seam: the robot side's SCHED_FIFO priority")
    parser.add_argument("--controller-priority", type=int, default=None,
                        help="seam: the controller's SCHED_FIFO priority (default: normal)")
    parser.add_argument("--out", default="seam_trial", help="seam: output folder")


def main(args) -> int:
    stops = _stops(args.stops, args.minutes)
    kill_at = args.minutes * 60.0 * (len(stops) + 1.5) / (len(stops) + 2) if args.kill else None
    figures = run_trial(args.scenario, minutes=args.minutes, out=Path(args.out),
                        stress=args.stress, stops=stops, kill_at=kill_at,
                        after_kill=args.after_kill, robot_priority=args.robot_priority,
                        controller_priority=args.controller_priority)
    return 0 if all(c.passed is not False for c in figures["checks"]) else 1
