"""After-the-fact checks of a run log: did the controller keep its promises?

`erg-drake check LOG.npz` prints one row per promise and exits 0 when all hold.
For the ERG (seed 000 §IV-B3): Δ >= 0; q_v moved only when every enabled predicted
margin was >= 0 and the predicted V(T) <= E_term (eqs. 41, 43); and the realised
trajectory violates none of the constraints whose DSM term is on. Collision avoidance is
not promised for moving obstacles (the paper's own statement); those rows are reported
as information.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from erg_drake.judge.metrics import braking_metrics, run_metrics
from erg_drake.scenario.load import scenario_from_log
from erg_drake.sim.runlog import load_log

TOLERANCE = 1e-9


@dataclass
class Check:
    promise: str
    value: str
    passed: bool | None  # None: reported, not promised


def erg_checks(log) -> list[Check]:
    scenario = scenario_from_log(log)
    terms = dataclasses.asdict(scenario.erg.terms)
    names = [str(n) for n in log["erg_diagnostic_names"]]
    diag = log["erg_diagnostics"]
    column = {n: i for i, n in enumerate(names)}
    ticks = slice(1, None)  # the first sample is the initialization, before any update
    dsm = log["dsm"][ticks]
    moved = diag[ticks, column["step_norm"]] > 0
    checks = [Check("Δ >= 0 at every ERG tick (eq. 43)", f"min Δ = {dsm.min():.4g}",
                    bool(np.all(dsm >= 0)))]
    dsm_names = [str(n) for n in log["dsm_names"]]
    enabled = [i for i, n in enumerate(dsm_names) if terms.get(n, True)]
    if moved.any():
        worst = np.min(log["dsm_terms"][ticks][moved][:, enabled])
        checks.append(Check("q_v moved only with every enabled κΔ term >= 0",
                            f"min over {int(moved.sum())} moves = {worst:.4g}", bool(worst >= -TOLERANCE)))
        if terms["terminal_energy"]:
            v_t = diag[ticks, column["predicted_terminal_energy"]][moved]
            e_term = scenario.erg.e_term
            checks.append(Check(f"q_v moved only with predicted V(T) <= E_term = {e_term:g} J (eq. 41)",
                                f"max V(T) = {v_t.max():.4g} J", bool(v_t.max() <= e_term + TOLERANCE)))
    m = run_metrics(log)
    moving = bool(scenario.humans)
    rows = [("torque", "torque_usage", "|τ| / τ_max <= 1 (commanded)", 1.0, "usage"),
            ("joint_range", "joint_range_margin", "joint range margin >= 0 [rad]", 0.0, "margin"),
            ("joint_speed", "joint_speed_usage", "|q̇| / q̇_max <= 1", 1.0, "usage"),
            ("ee_speed", "ee_linear_speed_usage", "EE linear speed / 1.7 m/s <= 1", 1.0, "usage"),
            ("ee_speed", "ee_angular_speed_usage", "EE angular speed / 2.5 rad/s <= 1", 1.0, "usage"),
            ("wall", "wall_clearance", "wall clearance >= 0 [m]", 0.0, "margin"),
            ("sphere", "sphere_clearance", "sphere clearance >= 0 [m]", 0.0, "margin"),
            ("cylinder", "cylinder_clearance", "cylinder clearance >= 0 [m]", 0.0, "margin")]
    for term, key, text, bound, kind in rows:
        value = m[key]
        if not np.isfinite(value):
            continue
        ok = value <= bound + TOLERANCE if kind == "usage" else value >= bound - TOLERANCE
        promised = terms.get(term, True) and not (moving and term in ("sphere", "cylinder"))
        note = "" if promised else (" (moving obstacle: not promised)" if moving and term in
                                    ("sphere", "cylinder") else " (DSM term off: not promised)")
        checks.append(Check(f"realised {text}{note}", f"{value:.4g}", bool(ok) if promised else None))
    if moving:
        checks.append(Check("kinetic energy while a human primitive penetrates a link (reported)",
                            f"max {m['max_kinetic_energy_in_contact']:.4g} J over "
                            f"{m['contact_time']:.3f} s of contact", None))
    return checks


def braking_checks(log) -> list[Check]:
    """Seed 001's promises: every command in the safe box (eq. 6); at rest at contact."""

    b = braking_metrics(log)
    m = run_metrics(log)
    return [
        Check("every command |q̇_cmd| <= |q̇_brake| (eqs. 5-6, 10)",
              f"max excess {b['box_excess_command']:.3g} rad/s", b["box_excess_command"] <= TOLERANCE),
        Check("robot at rest (‖q̇‖ < 1e-2 rad/s) whenever d_s = 0",
              f"max ‖q̇‖ {b['speed_at_contact']:.3g} rad/s over {b['contact_ticks']} ticks",
              b["speed_at_contact"] < 1e-2),
        Check("measured |q̇| beyond the box (velocity-loop lag, reported)",
              f"max {b['box_excess_measured']:.3g} rad/s", None),
        Check("QP fallbacks (reported)", f"{b['fallbacks']:.0f}", None),
        Check("final tracking error (reported)", f"{b['final_tracking_error'] * 1e3:.3g} mm", None),
        Check("realised limits (reported)", ", ".join(m["violations"]) or "none violated", None),
    ]


def check_log(log) -> list[Check]:
    if "dsm" in log:
        return erg_checks(log)
    if "braking_diagnostics" in log:
        return braking_checks(log)
    m = run_metrics(log)
    return [Check("realised constraints (no governor: nothing promised)",
                  ", ".join(m["violations"]) or "none violated", None)]


def format_table(checks: list[Check]) -> str:
    width = max(len(c.promise) for c in checks)
    lines = []
    for c in checks:
        status = {True: "PASS", False: "FAIL", None: "info"}[c.passed]
        lines.append(f"{status}  {c.promise:<{width}}  {c.value}")
    return "\n".join(lines)


def main(path) -> int:

    checks = check_log(load_log(path))  # InputError: the CLI's one-line error
    print(format_table(checks))
    return 0 if all(c.passed is not False for c in checks) else 1
