"""erg-drake: run safe human–robot coexistence controllers for the Panda on Drake.

  erg-drake run SCENARIO.yaml [--duration S] [--html OUT.html] [--log OUT.npz] [--quiet] [--lcm [URL]]
  erg-drake serve SCENARIO [--lcm URL] [--duration S] [--log OUT.npz] [--rate R]
  erg-drake sim-robot SCENARIO [--lcm URL] [--duration S] [--log OUT.npz] [--rate R]
  erg-drake people SCENARIO [--lcm URL] [--duration S] [--rate R]
  erg-drake live SCENARIO [--html OUT.html] [--log OUT.npz] [--duration S] [--port P]
  erg-drake driver-command SCENARIO [--lcm URL]
  erg-drake check LOG.npz
  erg-drake plot LOG.npz [...] --out DIR [--timing]
  erg-drake sweep SPEC.yaml --out DIR [--workers N] [--scheduler ADDRESS] [--limit N] [--save-worst N --by METRIC]
  erg-drake sweep-report DIR
  erg-drake bench erg | braking | loop | lcm [--profile]
  erg-drake bench worst [--repeats N]

SCENARIO may also be the name of a shipped scenario in diagrams/ (e.g. pd_steps).
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import sys

from pydrake.geometry import Meshcat, MeshcatParams

from erg_drake.bench import erg as bench
from erg_drake.bench import seam as seam_bench
from erg_drake.bench import worst as worst_bench
from erg_drake.errors import InputError
from erg_drake.files import check_output_file
from erg_drake.judge import checks, plots
from erg_drake.run import realtime
from erg_drake.resources import resolve_scenario_path
from erg_drake.scenario.load import load_scenario
from erg_drake.scenario.validate import check_lcm_url
from erg_drake.station.lcm import control_mode, driver_command_line
from erg_drake.run.simulate import Interrupted, ReflexError, run_scenario
from erg_drake.sweep import (
    report as sweep_report, report as report_cli, runner as sweep, runner as sweep_cli)


def _load(args):
    """The scenario of args.scenario with --duration (and --rate) checked; InputError."""
    path = resolve_scenario_path(args.scenario)
    scenario = load_scenario(path)
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise InputError(str(path), "--duration", f"must be a finite number > 0, got {args.duration}")
    if getattr(args, "rate", None) is not None and not (math.isfinite(args.rate) and args.rate > 0):
        raise InputError(str(path), "--rate", f"must be a finite number > 0, got {args.rate}")
    check_lcm_url(getattr(args, "lcm", None) or scenario.lcm.url, str(path), "--lcm")
    for option in ("html", "log"):  # before anything runs: a failed run writes nothing
        check_output_file(getattr(args, option, None), f"--{option}")
    return path, scenario


def _run(args) -> int:

    if args.quiet:
        logging.getLogger("drake").setLevel(logging.WARNING)

    try:
        path, scenario = _load(args)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    try:
        result = run_scenario(scenario, duration=args.duration, html=args.html, log=args.log,
                              quiet=args.quiet, lcm_url=args.lcm)
    except Interrupted as e:
        print(f"interrupted: {path}: at t = {e.sim_time:.2f} s; the log of the simulated "
              f"part: {e.log_path} (no recording written)", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print(f"interrupted: {path}: nothing written", file=sys.stderr)
        return 130
    except ReflexError as e:
        saved = f" (log up to the stop: {args.log})" if args.log else ""
        print(f"error: {path}: {e}{saved}", file=sys.stderr)
        return 3
    if not args.quiet:
        print(f"{scenario.name}: {result.sim_time_s:.2f} s simulated in "
              f"{result.wall_time_s:.2f} s (real-time factor {result.realtime_factor:.2f}; "
              f"start-up {result.startup_s:.2f} s before it)")
        _print_written(result)
    return 0


def _print_written(result) -> None:
    if result.log_path:
        print(f"log: {result.log_path}")
    if result.html_path:
        print(f"recording: {result.html_path} ({result.html_bytes / 1e6:.1f} MB)")


def _side(sides, args) -> int:
    """serve / sim-robot / people: one side of the LCM seam at real-time rate."""
    try:
        path, scenario = _load(args)
        if sides == ("people",) and not scenario.humans:
            raise InputError(str(path), "humans", "the scenario has no people to publish")
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if getattr(args, "with_people", False) and scenario.humans:
        sides = sides + ("people",)
    url = args.lcm or scenario.lcm.url
    print(f"{args.command}: {scenario.name} on {url} (channels {scenario.lcm.status_channel}, "
          f"{scenario.lcm.command_channel}, {scenario.lcm.obstacles_channel}; "
          f"control mode {control_mode(scenario)}); Ctrl-C stops", file=sys.stderr)
    _, timing = realtime.run_realtime(scenario, sides, url=url, duration=args.duration,
                                      rate=args.rate, log=args.log,
                                      priority=args.realtime_priority)
    realtime.print_timing(args.command, timing)
    if args.log:
        print(f"log: {args.log}")
    return 0


def _live(args) -> int:
    """The scenario at real-time rate in a live Meshcat, until its Stop button."""
    try:
        path, scenario = _load(args)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    try:
        meshcat = Meshcat(MeshcatParams(port=args.port)) if args.port else Meshcat()
    except RuntimeError as e:  # the port is in use, or not one Meshcat may take
        print(f"error: --port: {args.port}: {str(e).splitlines()[0]}", file=sys.stderr)
        return 2
    print(f"live: {scenario.name} at {meshcat.web_url()} (open it in a browser; the controls "
          f"are top right; press Stop there, or Ctrl-C, to end)", flush=True)
    try:
        result = run_scenario(scenario, duration=args.duration, html=args.html, log=args.log,
                              quiet=True, live=meshcat)
    except KeyboardInterrupt:
        print("interrupted: nothing saved", file=sys.stderr)
        return 130
    except ReflexError as e:
        print(f"error: {path}: {e}", file=sys.stderr)
        return 3
    print(f"{scenario.name}: stopped by {result.extra['stopped_by']} at "
          f"{result.sim_time_s:.2f} s (real-time factor {result.realtime_factor:.2f})")
    _print_written(result)
    return 0


def _bench(args) -> int:
    if args.what == "seam":
        return seam_bench.main(args)
    if args.what == "worst":
        if args.repeats < 1:
            print(f"error: --repeats: must be at least 1, got {args.repeats}", file=sys.stderr)
            return 2
        return worst_bench.main(repeats=args.repeats)
    return bench.main(args.what, profile=args.profile)


def _check(args) -> int:

    return checks.main(args.log)


def _plot(args) -> int:

    return plots.main(args.logs, args.out, timing=args.timing)


def _sweep(args) -> int:

    return sweep.run_from_args(args)


def _driver_command(args) -> int:
    _, scenario = _load(args)
    print(driver_command_line(scenario, args.lcm))
    return 0


def _sweep_report(args) -> int:

    return sweep_report.run_from_args(args)


def make_parser() -> argparse.ArgumentParser:

    parser = argparse.ArgumentParser(prog="erg-drake", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="simulate a scenario headless")
    run.add_argument("scenario", help="scenario YAML file, or a shipped scenario's name")
    run.add_argument("--duration", type=float, help="simulated time [s] (default: the scenario's)")
    run.add_argument("--html", help="write the Meshcat recording to this self-contained HTML file")
    run.add_argument("--log", help="write the run log to this .npz file")
    run.add_argument("--quiet", action="store_true", help="print only errors")
    run.add_argument("--lcm", nargs="?", const="memq://", metavar="URL",
                     help="controller and robot as two diagram parts joined only by LCM "
                          "messages (default URL memq://, in-process)")
    run.set_defaults(func=_run)

    sides = {"serve": (("controller",), "the scenario's controller, talking to a Panda over LCM"),
             "sim-robot": (("robot",), "the simulated Panda behind drake-franka-driver's LCM "
                                       "messages (1 kHz status; the driver's control mode, "
                                       "expiry, libfranka's filter and rate limiter, reflexes)"),
             "people": (("people",), "publish the scenario's scripted or recorded people on "
                                     "the obstacles channel")}
    for name, (side, text) in sides.items():
        p = sub.add_parser(name, help=text, description=text)
        p.add_argument("scenario", help="scenario YAML file, or a shipped scenario's name")
        p.add_argument("--lcm", metavar="URL",
                       help="DrakeLcm URL (default: the scenario's lcm.url, memq://); e.g. "
                            "udpm://239.255.76.67:7667?ttl=0 to reach another process")
        p.add_argument("--duration", type=float,
                       help="wall-clock run time at rate 1 [s] (default: the scenario's)")
        p.add_argument("--rate", type=float, default=1.0, help="real-time rate (default 1)")
        p.add_argument("--realtime-priority", type=int, metavar="P",
                       help="run under SCHED_FIFO at priority P (1-99), as a lab PC's "
                            "real-time loop would (needs the permission)")
        if name == "sim-robot":
            p.add_argument("--with-people", action="store_true",
                           help="also publish the scenario's people, on this process's clock "
                                "(the robot's log then holds the people it was judged with)")
        if name != "people":
            p.add_argument("--log", help="write the loggers and the step timing to this .npz")
        else:
            p.set_defaults(log=None)
        p.set_defaults(func=lambda a, side=side: _side(side, a))

    command = sub.add_parser("driver-command",
                             help="print drake-franka-driver's command line for a scenario "
                                  "(its control mode and the flags the controller models)")
    command.add_argument("scenario", help="scenario YAML file, or a shipped scenario's name")
    command.add_argument("--lcm", metavar="URL", help="the LCM URL (default: the scenario's)")
    command.set_defaults(func=_driver_command, duration=None)

    live = sub.add_parser("live", help="run a scenario at real-time rate in a live Meshcat: "
                                       "references and people under the mouse")
    live.add_argument("scenario", help="scenario YAML file, or a shipped scenario's name")
    live.add_argument("--html", help="on Stop, save the recording to this HTML file")
    live.add_argument("--log", help="on Stop, save the run log to this .npz file")
    live.add_argument("--duration", type=float, help="stop after this simulated time [s]")
    live.add_argument("--port", type=int, help="Meshcat's port (default: the first free from 7000)")
    live.set_defaults(func=_live)

    check = sub.add_parser("check", help="verify a run log against the controller's promises")
    check.add_argument("log", help="run log (.npz) written by erg-drake run --log")
    check.set_defaults(func=_check)
    plot = sub.add_parser("plot", help="draw the paper-style figures of run logs (PNG)")
    plot.add_argument("logs", nargs="+", help="run logs (.npz)")
    plot.add_argument("--out", required=True, help="output folder")
    plot.add_argument("--timing", action="store_true",
                      help="one bar chart of the governor's compute time per log (Fig. 14)")
    plot.set_defaults(func=_plot)
    sweep = sub.add_parser("sweep", help="run a sweep of scenarios on a (local or remote) Dask cluster")
    sweep_cli.add_arguments(sweep)
    sweep.set_defaults(func=_sweep)
    report = sub.add_parser("sweep-report", help="summarise a sweep folder (worst runs, plots)")
    report_cli.add_arguments(report)
    report.set_defaults(func=_sweep_report)
    bench = sub.add_parser("bench", help="time controller updates and closed loops")
    bench.add_argument("what", choices=["erg", "braking", "loop", "lcm", "seam", "worst"])
    bench.add_argument("--repeats", type=int, default=3,
                       help="worst: closed-loop runs of every case (the spread over them)")
    bench.add_argument("--profile", action="store_true",
                       help="erg: also where exp. 3's update goes; loop: where a run's time "
                            "goes, per part of the diagram")
    seam_bench.add_arguments(bench)
    bench.set_defaults(func=_bench)
    return parser


def main(argv=None) -> int:
    args = make_parser().parse_args(argv)
    try:
        code = args.func(args)
        sys.stdout.flush()  # here, where a reader that left is caught, not at exit
        return code
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # `erg-drake check LOG | head`: the reader left; not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
