"""`erg-drake bench worst [--repeats N]`: the governor's worst updates, in the closed loop.

A deadline is judged by the slowest tick, not the median. Every shipped ERG scenario, and
the variants no shipped scenario has (exp. 6 in ssm and pfl on the real body, two people,
one payload hypothesis), is simulated `repeats` times; each run's governor times its own
updates (erg_compute_s: the whole update, inputs to q_v, as the 100 Hz event runs it). Per
case: the median, p99, p99.9 and max of every run, and their spread over the runs (this
machine's speed varies about 2× from run to run: a figure of one run is not a property of
the code). The payload hypothesis is reported as a ratio of medians and of p99.9 against
the same case without it, in the same repeat. Targets (erg_drake issue on certification):
p99.9 under 1 ms (a tenth of the 10 ms period) with at most one payload hypothesis, a
hypothesis at most 2× the update without it. Every case first runs 0.1 s untimed (a
process's first updates compile the kernels). Printed, never asserted.
"""

from __future__ import annotations

import copy
import dataclasses
import io
import time

import numpy as np

from erg_drake.resources import diagrams_dir
from erg_drake.run.simulate import run_scenario
from erg_drake.scenario.load import load_scenario
from erg_drake.schema import Scenario

DEADLINE_MS = 1.0
HYPOTHESIS = "franka_hand_0p7kg"


def _two_people() -> Scenario:
    """The first certification case with two people (random_certify_human_case)."""
    from erg_drake.sweep.random_cases import random_certify_human_case

    base = load_scenario(diagrams_dir() / "certify_human_base.yaml")
    for seed in range(50):
        case = random_certify_human_case(base, seed)
        if len(case.humans) == 2:
            case.name = f"two_people (certify_human seed {seed})"
            return case
    raise RuntimeError("no two-person case in the first 50 seeds")


def _variant(name: str, mode: str | None = None, hypothesis: bool = False) -> Scenario:
    scenario = load_scenario(diagrams_dir() / f"{name}.yaml")
    if mode is not None:
        scenario.erg.human_safety.mode = mode
        scenario.robot.body, scenario.robot.segment_radii = "franka", None
        scenario.name += f"_{mode}"
    if hypothesis:
        scenario.erg.payload_hypotheses = [HYPOTHESIS]
        scenario.name += " + 1 payload hypothesis"
    return scenario


def cases() -> list[tuple[Scenario, str | None]]:
    """(scenario, the case it is a payload-hypothesis variant of, or None)."""
    out = []
    for path in sorted(diagrams_dir().glob("*.yaml")):
        scenario = load_scenario(path)
        if scenario.controller.type == "erg":
            out.append((scenario, None))
    for mode in ("ssm", "pfl"):
        out.append((_variant("exp6_plate_and_human", mode), None))
    out.append((_two_people(), None))
    for base, mode in (("exp6_plate_and_human", "ssm"), ("hrc_pick_place_close", None),
                       ("exp1_obstacle_free", None)):
        plain = _variant(base, mode)
        out.append((_variant(base, mode, hypothesis=True), plain.name))
    return out


def _percentiles(samples_s: np.ndarray) -> dict[str, float]:
    ms = 1e3 * samples_s
    return {"median": float(np.median(ms)), "p99": float(np.percentile(ms, 99)),
            "p99.9": float(np.percentile(ms, 99.9)), "max": float(ms.max()), "n": len(ms)}


def _spread(values) -> str:
    values = sorted(values)
    return f"{values[0]:.2f}" if len(values) == 1 or values[-1] - values[0] < 5e-3 \
        else f"{values[0]:.2f}–{values[-1]:.2f}"


def main(repeats: int = 3) -> int:
    chosen = cases()
    figures: dict[str, list[dict]] = {s.name: [] for s, _ in chosen}
    for scenario, _ in chosen:  # warm-up: a process's first updates compile the kernels
        run_scenario(dataclasses.replace(copy.deepcopy(scenario), duration=0.1), quiet=True,
                     stream=io.StringIO())
    start = time.perf_counter()
    for _ in range(repeats):  # every case once per repeat: the machine's drift hits all alike
        for scenario, _ in chosen:
            log = run_scenario(copy.deepcopy(scenario), quiet=True, stream=io.StringIO()).log
            figures[scenario.name].append(_percentiles(np.asarray(log["erg_compute_s"])[1:]))
    print(f"governor update in the closed loop, {repeats} runs per case "
          f"({time.perf_counter() - start:.0f} s): ranges over the runs [ms]")
    print("| case | updates/run | median | p99 | p99.9 | max | p99.9 < 1 ms |")
    print("|---|---|---|---|---|---|---|")
    for scenario, _ in chosen:
        runs = figures[scenario.name]
        worst = max(r["p99.9"] for r in runs)
        print(f"| {scenario.name} | {runs[0]['n']} | {_spread(r['median'] for r in runs)} | "
              f"{_spread(r['p99'] for r in runs)} | {_spread(r['p99.9'] for r in runs)} | "
              f"{_spread(r['max'] for r in runs)} | {'yes' if worst < DEADLINE_MS else 'no'} |")
    print("\none payload hypothesis against the same case without it (ratios per run, same repeat):")
    print("| case | median ratio | p99.9 ratio | ≤ 2× |\n|---|---|---|---|")
    for scenario, plain in chosen:
        if plain is None:
            continue
        pairs = list(zip(figures[scenario.name], figures[plain]))
        medians = [a["median"] / b["median"] for a, b in pairs]
        tails = [a["p99.9"] / b["p99.9"] for a, b in pairs]
        print(f"| {scenario.name} | {_spread(medians)} | {_spread(tails)} | "
              f"{'yes' if max(medians) <= 2 else 'no'} |")
    return 0
