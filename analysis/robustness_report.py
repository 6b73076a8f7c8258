"""Model mismatch vs. the ERG: violations with and without tightened DSM limits.

    python analysis/robustness_report.py [--cases N] [--out analysis/robustness.md]

For each fault (scenario `faults:` / `robot.controller_payload`) and each of exps. 1 and 3
plus N seeded random static cases, counts the runs with a violated constraint and the
worst usage/clearance, without mitigation and with `erg.dsm_tightening` (torque and speed
limits tightened by 10 %, joint range and obstacles by the static margins δ). Writes a
Markdown table.
"""

from __future__ import annotations

import argparse
import copy
from pathlib import Path

from erg_drake.metrics import run_metrics
from erg_drake.random_cases import random_static_case
from erg_drake.resources import diagrams_dir
from erg_drake.runlog import run_scenario
from erg_drake.scenario import load_scenario
from erg_drake.sweep import set_field

FAULTS = [
    ("none", {}),
    ("payload: plant 2.5 kg, model 0.7 kg hand", {"robot.controller_payload": "franka_hand_0p7kg"}),
    ("payload: plant 0.7 kg hand, model 2.5 kg", {"robot.payload": "franka_hand_0p7kg",
                                                  "robot.controller_payload": "flange_mass_2p5kg"}),
    ("joint friction (Gaz et al.)", {"faults.friction": True}),
    ("measurement noise σ_q 1e-3 rad, σ_v 1e-2 rad/s", {"faults.noise_q": 1e-3, "faults.noise_v": 1e-2}),
    ("actuation delay 1 period", {"faults.actuation_delay_steps": 1}),
]
MITIGATION = {"erg.dsm_tightening": 0.10}


def apply(scenario, changes):
    s = copy.deepcopy(scenario)
    for path, value in changes.items():
        set_field(s, path, value)
    return s


def worst(m):
    usage = max(m["torque_usage"], m["joint_speed_usage"], m["ee_linear_speed_usage"],
                m["ee_angular_speed_usage"])
    clearance = min(m["joint_range_margin"], m["wall_clearance"], m["sphere_clearance"],
                    m["cylinder_clearance"])
    return usage, clearance


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--cases", type=int, default=6)
    parser.add_argument("--out", default="analysis/robustness.md")
    args = parser.parse_args(argv)
    base = load_scenario(diagrams_dir() / "static_safety_base.yaml")
    scenarios = [load_scenario(diagrams_dir() / "exp1_obstacle_free.yaml"),
                 load_scenario(diagrams_dir() / "exp3_wall_with_dsm.yaml")]
    scenarios += [random_static_case(base, seed) for seed in range(args.cases)]
    rows = ["| fault | runs | violating (no mitigation) | worst usage / margin [m] | "
            "violating (DSM tightened 10 %, δ) | worst usage / margin [m] |", "|---|---|---|---|---|---|"]
    for name, changes in FAULTS:
        cells = []
        for mitigation in ({}, MITIGATION):
            bad, usage, clearance = 0, 0.0, float("inf")
            for scenario in scenarios:
                m = run_metrics(run_scenario(apply(scenario, {**changes, **mitigation}), quiet=True).log)
                bad += bool(m["violations"]) and any(v not in ("ee_linear_speed", "ee_angular_speed")
                                                     or scenario.erg.terms.ee_speed for v in m["violations"])
                u, c = worst(m)
                usage, clearance = max(usage, u), min(clearance, c)
            cells += [f"{bad}", f"{usage:.3f} / {clearance:.3f}"]
        rows.append(f"| {name} | {len(scenarios)} | " + " | ".join(cells) + " |")
        print(rows[-1], flush=True)
    text = ("Violations counted over the constraints the ERG enforces in each scenario "
            "(exp. 3 leaves the EE speed out, as in the paper; the worst-usage column still includes its EE speed, ~1.2).\n\n" + "\n".join(rows) + "\n")
    Path(args.out).write_text(text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
