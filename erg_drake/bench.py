"""Benchmarks: `erg-drake bench erg` times the governor update on states of real runs.

For each case the shipped scenario is simulated once; the governor update (prediction,
DSM, navigation field, step guard) is then re-timed on states sampled from that run,
with the compiled predictor and with the pydrake reference (one pydrake call per
quantity per prediction step), in the same process. Timings are printed, never asserted.
"""

from __future__ import annotations

import copy
import time

import numpy as np

from erg_drake.braking import bench as braking_bench
from erg_drake.obstacles.geometry import ObstacleSet
from erg_drake.resources import diagrams_dir
from erg_drake.scenario.load import load_scenario
from erg_drake.sim.diagram import controller_plant_for, make_governor
from erg_drake.sim.runlog import run_scenario

CASES = {"exp1": "exp1_obstacle_free.yaml", "exp3": "exp3_wall_with_dsm.yaml",
         # Exp. 3 on the real body (robot.body: franka, 10 capsules) instead of the paper's
         # 7-segment chain: what the body costs per update.
         "exp3_franka_body": "exp3_wall_with_dsm_capsules.yaml"}


def _states(scenario, count):
    """(q, v, q_v, q_r) at `count` ERG ticks of a run, q_v as held before the tick."""
    log = run_scenario(scenario, quiet=True).log
    ticks = np.linspace(1, len(log["erg_t"]) - 1, count).astype(int)
    plant_index = np.clip(np.searchsorted(log["t"], log["erg_t"][ticks] - 1e-9), 0, len(log["t"]) - 1)
    return [(log["q"][i], log["v"][i], log["q_v"][k - 1], log["q_r"][k])
            for i, k in zip(plant_index, ticks)]


def _time(core, states, obstacles, repeats=1):
    samples, results = [], []
    for q, v, q_v, q_r in states:
        for _ in range(repeats):
            start = time.perf_counter()
            step = core.update(q, v, q_v, q_r, obstacles)
            samples.append(time.perf_counter() - start)
        results.append(step.q_v)
    return np.array(samples), np.array(results)


def _line(label, samples):
    ms = samples * 1e3
    return (f"{label}: median {np.median(ms):.3f} ms, p90 {np.percentile(ms, 90):.3f}, "
            f"p99 {np.percentile(ms, 99):.3f}, max {ms.max():.3f} (n = {len(ms)})")


def bench_erg(fast_samples: int = 400, reference_samples: int = 40) -> None:
    medians = {}
    for name, file in CASES.items():
        scenario = load_scenario(diagrams_dir() / file)
        obstacles = ObstacleSet.from_config(scenario.obstacles)
        states = _states(scenario, fast_samples)
        fast = make_governor(scenario, controller_plant_for(scenario)).core
        scenario.erg.predictor = "drake"
        reference = make_governor(scenario, controller_plant_for(scenario)).core
        fast.update(*states[0], obstacles)  # compile outside the timing
        t_fast, q_fast = _time(fast, states, obstacles)
        subset = states[:: max(1, len(states) // reference_samples)]
        t_ref, q_ref = _time(reference, subset, obstacles)
        _, q_fast_subset = _time(fast, subset, obstacles)
        print(_line(f"{name} governor update ({scenario.robot.body} body, "
                    f"{fast.params.margins.body.num_capsules} capsules)", t_fast))
        medians[name] = np.median(t_fast)
        print(_line(f"{name} governor update, pydrake reference", t_ref))
        print(f"{name} ratio reference / fast (medians): {np.median(t_ref) / np.median(t_fast):.1f}x; "
              f"largest q_v difference {np.max(np.abs(q_fast_subset - q_ref)):.2e} rad")
        no_guard = make_governor(_without_guard(scenario), controller_plant_for(scenario)).core
        no_guard.update(*states[0], obstacles)
        t_ng, _ = _time(no_guard, states, obstacles)
        print(_line(f"{name} governor update without step guard", t_ng))
        robust = make_governor(_with_payload_set(scenario), controller_plant_for(scenario)).core
        robust.update(*states[0], obstacles)
        t_rb, _ = _time(robust, states, obstacles)
        print(_line(f"{name} governor update with a payload hypothesis", t_rb))
        print(f"{name} ratio payload hypothesis / nominal (medians): "
              f"{np.median(t_rb) / np.median(t_fast):.2f}x")
    print(f"exp3 real body / paper chain (medians, each on its own run's states): "
          f"{medians['exp3_franka_body'] / medians['exp3']:.2f}x")


def _with_payload_set(scenario):
    s = copy.deepcopy(scenario)
    s.erg.predictor = "fast"
    s.erg.payload_hypotheses = ["franka_hand_0p7kg", "flange_mass_2p5kg"]
    return s


def _without_guard(scenario):
    s = copy.deepcopy(scenario)
    s.erg.predictor = "fast"
    s.erg.step_guard = False
    return s


def main(what: str = "erg") -> int:
    if what == "erg":
        bench_erg()
        return 0
    if what == "braking":
        return braking_bench.main()
    raise ValueError(f"unknown benchmark {what!r}")
