"""Runs every shipped paper scenario, writes its figures, and one Markdown table of what the
paper reports beside what we measure.

    python analysis/reproduce_paper.py [--out out/reproduction]

Writes OUT/report.md, OUT/<scenario>/*.png, OUT/<scenario>.npz and OUT/timing.png.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from erg_drake import plots
from erg_drake.checks import check_log
from erg_drake.metrics import run_metrics
from erg_drake.resources import diagrams_dir
from erg_drake.runlog import run_scenario, save_log
from erg_drake.scenario import load_scenario

EXPERIMENTS = [
    ("exp1_obstacle_free", "Exp. 1: references reached in a stable, safe way (Δ >= 0)"),
    ("exp2_wall_without_dsm", "Exp. 2: wall violated by almost 2 cm near 4.3 s (hardware)"),
    ("exp3_wall_with_dsm", "Exp. 3: no wall violation; inadmissible reference -> admissible q_v"),
    ("exp5_human_approach", "Exp. 5: moves away from the human, returns to q0; Δ = 0, standstill at contact"),
    ("box_lift_erg_hold", "(ours) real recorded arm, robot holding q0"),
]


def _reach_times(scenario, log):
    times = []
    for ref in scenario.references:
        error = np.max(np.abs(log["q"] - np.asarray(ref.q)), axis=1)
        after = np.flatnonzero((log["t"] >= ref.t) & (error < 0.03))
        times.append(f"{log['t'][after[0]] - ref.t:.2f} s" if len(after) else "not reached")
    return ", ".join(times)


def measured(name, scenario, log) -> str:
    m = run_metrics(log)
    failed = [c.promise for c in check_log(log) if c.passed is False]
    parts = [f"checks {'all pass' if not failed else 'FAIL: ' + '; '.join(failed)}"]
    if scenario.references:
        parts.append(f"|q_r − q|∞ < 0.03 rad after {_reach_times(scenario, log)}")
    if np.isfinite(m["wall_clearance"]):
        parts.append(f"min wall clearance {m['wall_clearance'] * 100:.2f} cm")
    if np.isfinite(m["cylinder_clearance"]):
        parts.append(f"min arm clearance {m['cylinder_clearance'] * 100:.1f} cm, head "
                     f"{m['sphere_clearance'] * 100:.1f} cm, KE at contact "
                     f"{m['max_kinetic_energy_in_contact']:.2f} J")
    parts.append(f"usage τ {m['torque_usage']:.2f}, q̇ {m['joint_speed_usage']:.2f}, EE "
                 f"{m['ee_linear_speed_usage']:.2f}/{m['ee_angular_speed_usage']:.2f}")
    compute = log["erg_compute_s"][1:] * 1e3
    parts.append(f"ERG update {np.mean(compute):.2f} ± {np.std(compute):.2f} ms (in-loop)")
    return "; ".join(parts)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/reproduction")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = ["| experiment | paper | measured here |", "|---|---|---|"]
    logs = {}
    for name, paper in EXPERIMENTS:
        scenario = load_scenario(diagrams_dir() / f"{name}.yaml")
        log = run_scenario(scenario, quiet=True).log
        save_log(out / f"{name}.npz", log)
        plots.plot_log(log, out / name)
        logs[name] = log
        rows.append(f"| `{name}` | {paper} | {measured(name, scenario, log)} |")
        print(rows[-1], flush=True)
    plots.plot_timing(logs, out)
    rows.append("")
    rows.append("Paper timing: ERG 1.07 ms mean per update for exp. 6 (C++, Ryzen 9 3900X).")
    (out / "report.md").write_text("\n".join(rows) + "\n")
    print(f"wrote {out / 'report.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
