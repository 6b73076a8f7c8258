"""Seed 000's claim for moving obstacles: when a human is faster than the robot can evade,
the robot is (nearly) at standstill at contact. Seeded fast approaches into the links.

    python analysis/human_contact_study.py [--runs 30]

Prints, over the runs with contact, the distribution of the robot's largest kinetic energy
while a human primitive penetrates a link, and the contact durations.
"""

from __future__ import annotations

import argparse

import numpy as np

from erg_drake.judge.metrics import run_metrics
from erg_drake.resources import diagrams_dir
from erg_drake.scenario.load import load_scenario
from erg_drake.sim.runlog import run_scenario
from erg_drake.sweep.random_cases import random_human_approach_case


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=30)
    args = parser.parse_args(argv)
    base = load_scenario(diagrams_dir() / "exp5_human_approach.yaml")
    energy, duration, peak = [], [], []
    for seed in range(args.runs):
        m = run_metrics(run_scenario(random_human_approach_case(base, seed), quiet=True).log)
        peak.append(m["max_kinetic_energy"])
        if m["contact_time"] > 0:
            energy.append(m["max_kinetic_energy_in_contact"])
            duration.append(m["contact_time"])
    energy, duration = np.array(energy), np.array(duration)
    print(f"{args.runs} runs, {len(energy)} with contact")
    if len(energy):
        q = np.percentile(energy, [0, 25, 50, 75, 90, 100])
        print("kinetic energy at contact [J]: min {:.3f}, p25 {:.3f}, median {:.3f}, p75 {:.3f}, "
              "p90 {:.3f}, max {:.3f}".format(*q))
        print(f"contact duration [s]: median {np.median(duration):.3f}, max {duration.max():.3f}")
    print(f"largest kinetic energy over each whole run [J]: median {np.median(peak):.3f}, "
          f"max {np.max(peak):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
