"""Closed-loop speed: real-time factors of headless runs, and where a run's time goes.

`erg-drake bench loop` runs shipped scenarios headless (as `erg-drake run` does) and prints
each one's real-time factor (simulated / wall seconds, the median of `repeats` runs after a
warm-up run that compiles and caches), and the PD+g layer's cost per 1 kHz call against its
pydrake baseline in the same process. `erg-drake bench loop --profile` adds a profile of
one scenario: the wall time per simulated second spent in each part of the diagram (the
simulator's and plant's own C++ work is the self time of `Simulator.AdvanceTo`).
Timings are printed, never asserted.
"""

from __future__ import annotations

import cProfile
import io
import dataclasses
import pstats
import time

import numpy as np

from erg_drake.control.pd_gravity import PdGravityController
from erg_drake.model.robot import make_panda_plant
from erg_drake.resources import diagrams_dir
from erg_drake.scenario.load import load_scenario
from erg_drake.run.simulate import run_scenario

LOOPS = {"exp5_human_approach": 6.0, "braking_human_walking": 6.0, "pd_steps": 4.0}
PROFILED = "exp5_human_approach"

# Where a profiled function's own time is counted: the first matching path fragment.
PARTS = (
    ("erg_drake/erg/", "governor (NF, DSM, failsafe)"),
    ("erg_drake/obstacles/", "obstacle geometry and sensing"),
    ("erg_drake/humans/", "human source"),
    ("erg_drake/control/", "PD+g"),
    ("erg_drake/model/", "chain kinematics and dynamics"),
    ("erg_drake/braking/", "braking QP"),
    ("erg_drake/references/", "references and IK"),
    ("erg_drake/run/", "diagram, loggers, log"),
    ("erg_drake/station/", "diagram, loggers, log"),
    ("erg_drake/runlog", "diagram, loggers, log"),
    ("numpy", "numpy (called from the above)"),
)


def _scenario(name: str, duration: float):
    return dataclasses.replace(load_scenario(diagrams_dir() / f"{name}.yaml"), duration=duration)


def real_time_factor(name: str, duration: float, repeats: int = 3) -> float:
    """Median simulated/wall seconds of `repeats` headless runs (after one warm-up)."""
    scenario = _scenario(name, duration)
    run_scenario(dataclasses.replace(scenario, duration=min(duration, 0.5)), quiet=True)
    walls = []
    for _ in range(repeats):
        start = time.perf_counter()
        run_scenario(scenario, quiet=True)
        walls.append(time.perf_counter() - start)
    return duration / float(np.median(walls))


def pd_gravity_call_times(samples: int = 2000) -> tuple[float, float]:
    """Median µs per actuation evaluation: compiled chain, and pydrake's g(q) (baseline)."""
    kp = np.array([600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0])
    controller = PdGravityController(controller_plant=make_panda_plant(payload="flange_mass_2p5kg"),
                                     kp=kp, kd=0.1 * kp)
    context = controller.CreateDefaultContext()
    port = controller.GetOutputPort("actuation")
    rng = np.random.default_rng(0)
    x, q_v = np.concatenate([rng.uniform(-1, 1, 7), rng.uniform(-1, 1, 7)]), rng.uniform(-1, 1, 7)
    controller.get_q_applied_input_port().FixValue(context, q_v)
    state = controller.get_state_input_port()

    def compiled():
        state.FixValue(context, x)  # invalidates the cached output, as a plant step does
        port.Eval(context)

    def reference():
        state.FixValue(context, x)
        controller.oracle_torque(state.Eval(context), q_v)

    results = []
    for call in (compiled, reference):
        call()
        runs = []
        for _ in range(5):
            start = time.perf_counter()
            for _ in range(samples):
                call()
            runs.append((time.perf_counter() - start) / samples * 1e6)
        results.append(float(np.median(runs)))
    return results[0], results[1]


def profile(name: str = PROFILED, duration: float = 6.0) -> list[tuple[str, float]]:
    """(part, wall seconds per simulated second) of one headless run, largest first."""
    scenario = _scenario(name, duration)
    run_scenario(dataclasses.replace(scenario, duration=0.5), quiet=True)
    profiler = cProfile.Profile()
    profiler.enable()
    run_scenario(scenario, quiet=True)
    profiler.disable()
    totals: dict[str, float] = {}
    for (path, _, function), (_, _, own, _, _) in pstats.Stats(profiler).stats.items():
        if function == "AdvanceTo" or "AdvanceTo" in function:
            part = "simulator and plant (C++: AdvanceTo's own time)"
        else:
            part = next((label for fragment, label in PARTS if fragment in path),
                        "other Python (pydrake calls, builtins)")
        totals[part] = totals.get(part, 0.0) + own
    return sorted(((part, seconds / duration) for part, seconds in totals.items()),
                  key=lambda row: -row[1])


def sweep_case_split(cases: int = 8) -> dict[str, list[float]]:
    """Wall seconds of a 3 s static sweep case as a worker spends them — load (scenario text
    to a validated Scenario), simulate (diagram built and run), judge (the row's metrics on
    the hulls) — and the floor: the same case's plant under PD+g alone, holding q0 (no
    governor, no obstacles, no judge). Seeds 0..cases-1 of sweeps/static_safety.yaml."""
    from erg_drake.scenario.load import dump_scenario, load_scenario_text
    from erg_drake.sweep.random_cases import random_static_case
    from erg_drake.sweep.worker import metrics_row

    base = load_scenario(diagrams_dir() / "static_safety_base.yaml")
    split: dict[str, list[float]] = {"load": [], "simulate": [], "judge": [], "floor": []}
    for seed in range(-1, cases):  # seed -1: a warm-up, not counted
        text = dump_scenario(random_static_case(base, max(seed, 0)))
        start = time.perf_counter()
        scenario = load_scenario_text(text, source="bench")
        loaded = time.perf_counter()
        log = run_scenario(scenario, quiet=True, stream=io.StringIO()).log  # no warnings
        simulated = time.perf_counter()
        metrics_row(log)
        judged = time.perf_counter()
        floor = dataclasses.replace(scenario, references=[], controller=dataclasses.replace(
            scenario.controller, type="pd"))
        floor.obstacles = dataclasses.replace(floor.obstacles, walls=[], spheres=[], cylinders=[])
        floor_start = time.perf_counter()
        run_scenario(floor, quiet=True, stream=io.StringIO())
        floor_wall = time.perf_counter() - floor_start
        if seed >= 0:
            for key, value in (("load", loaded - start), ("simulate", simulated - loaded),
                               ("judge", judged - simulated), ("floor", floor_wall)):
                split[key].append(value)
    return split


def main(with_profile: bool = False) -> int:
    factors = {}
    for name, duration in LOOPS.items():
        factors[name] = real_time_factor(name, duration)
        print(f"{name} closed loop, headless: real-time factor "
              f"{factors[name]:.1f} (median of 3, {duration:g} s each)")
    for name in ("braking_human_walking", "exp5_human_approach"):
        print(f"{name} / pd_steps real-time factor (same run): "
              f"{factors[name] / factors['pd_steps']:.2f}x")
    split = sweep_case_split()
    medians = {k: float(np.median(v)) for k, v in split.items()}
    case = medians["load"] + medians["simulate"] + medians["judge"]
    print(f"3 s static sweep case (medians of {len(split['load'])} seeds, s): load "
          f"{medians['load']:.3f}, simulate {medians['simulate']:.3f}, judge "
          f"{medians['judge']:.3f}, whole {case:.3f}; floor (its plant under PD+g alone) "
          f"{medians['floor']:.3f}; case / floor {case / medians['floor']:.2f}x")
    compiled, reference = pd_gravity_call_times()
    print(f"PD+g actuation per call: compiled chain {compiled:.1f} µs, pydrake g(q) "
          f"{reference:.1f} µs (ratio {reference / compiled:.2f}x)")
    if with_profile:
        rows = profile()
        total = sum(seconds for _, seconds in rows)
        print(f"\nprofile of {PROFILED}, 6 s headless (cProfile adds its own overhead): "
              f"{total:.3f} s wall per simulated second")
        print("| part | s per simulated s | share |\n|---|---|---|")
        for part, seconds in rows:
            print(f"| {part} | {seconds:.3f} | {seconds / total:.0%} |")
    return 0
