"""After-the-fact checks of a run log: did the controller keep its promises?

`erg-drake check LOG.npz` prints one row per promise and exits 0 when all hold.
For the ERG (Merckaert et al. §IV-B3): Δ >= 0; q_v moved only when every enabled predicted
margin was >= 0 and the predicted V(T) <= E_term (eqs. 41, 43); and the realised
trajectory violates none of the constraints whose DSM term is on — clearances judged on
the robot's real hulls (erg_drake.judge.hulls) when the controller's body contains them
(robot.body: franka), on the paper chain it models otherwise (the hulls then reported).
Collision avoidance is not promised for moving obstacles (the paper's own statement);
those rows are reported as information.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from erg_drake.humans.model import energy_limit
from erg_drake.judge.metrics import braking_metrics, run_metrics
from erg_drake.scenario.load import scenario_from_log
from erg_drake.runlog import load_log

TOLERANCE = 1e-9
# The judge's "at rest" for ssm [m/s]: the governor keeps 0.02 m/s (erg.human_safety.rest_speed).
SSM_CONTACT_SPEED = 0.05


@dataclass
class Check:
    promise: str
    value: str
    passed: bool | None  # None: reported, not promised


def erg_checks(log) -> list[Check]:
    scenario = scenario_from_log(log)
    return governor_checks(log, scenario) + realised_checks(log, scenario)


def governor_checks(log, scenario) -> list[Check]:
    """What the governor's own record says (Δ, the terms and V(T) of every move)."""
    terms = dataclasses.asdict(scenario.erg.terms)
    names = [str(n) for n in log["erg_diagnostic_names"]]
    diag = log["erg_diagnostics"]
    column = {n: i for i, n in enumerate(names)}
    ticks = slice(1, None)  # the first sample is the initialization, before any update
    moved = diag[ticks, column["step_norm"]] > 0
    braking = (diag[ticks, column["braking"]] > 0 if "braking" in column
               else np.zeros_like(moved))
    dsm = log["dsm"][ticks][~braking]  # a braking tick evaluates no margin (NaN)
    checks = [Check("Δ >= 0 at every ERG tick not braking (eq. 43)",
                    f"min Δ = {np.min(dsm, initial=np.inf):.4g}", bool(np.all(dsm >= 0)))]
    dsm_names = [str(n) for n in log["dsm_names"]]
    enabled = [i for i, n in enumerate(dsm_names) if terms.get(n, True)]
    if braking.any():  # the failsafe moves q_v toward its braking reference (erg.failsafe)
        checks.append(Check("ticks executing the failsafe (braking, erg_drake.erg.failsafe)",
                            f"{int(braking.sum())} of {braking.size}, first at "
                            f"{log['erg_t'][ticks][braking][0]:.3f} s", None))
    governed = moved & ~braking
    if governed.any():
        worst = np.min(log["dsm_terms"][ticks][governed][:, enabled])
        checks.append(Check("q_v moved (not braking) only with every enabled κΔ term >= 0",
                            f"min over {int(governed.sum())} moves = {worst:.4g}",
                            bool(worst >= -TOLERANCE)))
        if terms["terminal_energy"]:
            v_t = diag[ticks, column["predicted_terminal_energy"]][governed]
            e_term = scenario.erg.e_term
            checks.append(Check(f"q_v moved only with predicted V(T) <= E_term = {e_term:g} J (eq. 41)",
                                f"max V(T) = {v_t.max():.4g} J", bool(v_t.max() <= e_term + TOLERANCE)))
    if "envelope_breach" in column:
        breaches = diag[ticks, column["envelope_breach"]] > 0
        checks.append(Check("ticks whose state was outside the last prediction's envelope "
                            "(it braked; reported)", f"{int(breaches.sum())}", None))
    return checks


def realised_checks(log, scenario) -> list[Check]:
    """What the ERG promises of the realised run, judged on the robot's truth (the plant's
    state and the commanded τ, the hulls, the true people): what a robot side's log (LCM)
    is checked by, without the governor's record."""
    terms = dataclasses.asdict(scenario.erg.terms)
    checks = []
    m = run_metrics(log)
    moving = bool(scenario.humans)
    limits = [("torque", "torque_usage", "|τ| / τ_max <= 1 (commanded)", 1.0),
              ("joint_range", "joint_range_margin", "joint range margin >= 0 [rad]", 0.0),
              ("joint_speed", "joint_speed_usage", "|q̇| / q̇_max <= 1", 1.0),
              ("ee_speed", "ee_linear_speed_usage", "EE linear speed / 1.7 m/s <= 1", 1.0),
              ("ee_speed", "ee_angular_speed_usage", "EE angular speed / 2.5 rad/s <= 1", 1.0)]
    for term, key, text, bound in limits:
        value = m[key]
        ok = value <= bound + TOLERANCE if key.endswith("_usage") else value >= bound - TOLERANCE
        promised = terms.get(term, True)
        note = "" if promised else " (DSM term off: not promised)"
        checks.append(Check(f"realised {text}{note}", f"{value:.4g}", bool(ok) if promised else None))
    checks += obstacle_checks(m, scenario, terms, moving)
    checks.append(base_check(m))
    if moving:
        checks += contact_checks(m, scenario.erg.human_safety.mode)
    return checks


def _part_text(m) -> str:
    """The body part of the worst contact energy and its region, e.g. "left_hand, region
    hand"."""
    part, region = m["contact_human_part"], m["contact_human_region"]
    if not part:
        return "-"
    return part if part.split()[-1] == region else f"{part}, region {region}"


def _closest_text(m) -> str:
    """Which body part came closest, and every part touched."""
    touched = m["contact_parts"].replace(",", ", ") or "none"
    return (f"closest {m['closest_human_part'] or '-'} at {m['human_clearance']:.3g} m; "
            f"touched: {touched}")


def base_check(m) -> Check:
    """The moving hulls' deepest point inside the fixed base's hull (panda_link1, which
    stands on it, left out): self-collision is not promised (neither paper keeps it), so
    reported; the base is in no obstacle constraint because it cannot move."""
    depth = m["base_penetration"]
    where = f" ({m['base_penetration_part']})" if depth > 0 else ""
    return Check("moving hulls inside the fixed base (self-collision: not promised, reported)",
                 f"{max(depth, 0.0):.3g} m{where}", None)


def contact_checks(m, mode: str) -> list[Check]:
    """What the human-safety mode promises wherever a person's primitive holds a vertex of
    the robot's hulls: ssm, the vertex's speed toward the person <= SSM_CONTACT_SPEED; pfl,
    the energy it can transfer there (½ m_eff v_n²) within the region's ISO/TS 15066 limit;
    paper (and the braking QP): reported."""
    where = (f"{m['contact_time']:.3f} s of contact; speed toward the person "
             f"{m['contact_speed']:.3g} m/s ({m['contact_speed_part'] or '-'}); energy "
             f"{m['contact_energy']:.3g} J ({_part_text(m)}); kinetic energy "
             f"{m['max_kinetic_energy_in_contact']:.3g} J; {_closest_text(m)}")
    if mode == "ssm":
        return [Check(f"ssm: at every hull contact, speed toward the person <= "
                      f"{SSM_CONTACT_SPEED:g} m/s", where, m["contact_speed"] <= SSM_CONTACT_SPEED)]
    if mode == "pfl":
        by_region = {k[len("contact_energy_"):]: v for k, v in m.items()
                     if k.startswith("contact_energy_")}
        over = {r: e for r, e in by_region.items() if e > energy_limit(r) + TOLERANCE}
        return [Check("pfl: at every hull contact, ½ m_eff v_n² within the region's ISO/TS "
                      "15066 limit", where + "; by region " + (", ".join(
                          f"{r} {e:.3g}/{energy_limit(r):g} J"
                          for r, e in sorted(by_region.items())) or "none"), not over)]
    return [Check("at hull contact (a human primitive holds a vertex; mode paper: reported)",
                  where, None)]


def obstacle_checks(m, scenario, terms, moving) -> list[Check]:
    """Clearance rows. With robot.body: franka the ERG keeps capsules that contain the real
    hulls off obstacles, so it promises the hulls' clearance; with robot.body: paper it
    promises only the paper chain's (its model), and the hulls' clearance is reported."""
    checks = []
    paper = scenario.robot.body == "paper"
    for term in ("wall", "sphere", "cylinder"):
        hull, model = m[f"{term}_clearance"], m[f"model_{term}_clearance"]
        if not np.isfinite(hull):
            continue
        promised = terms.get(term, True) and not (moving and term in ("sphere", "cylinder"))
        reason = ("DSM term off" if not terms.get(term, True) else "moving obstacle") \
            if not promised else ""
        if paper:
            checks.append(Check(f"realised {term} clearance of the paper chain >= 0 [m]"
                                + (f" ({reason}: not promised)" if reason else ""),
                                f"{model:.4g}", bool(model >= -TOLERANCE) if promised else None))
            checks.append(Check(f"realised {term} clearance of the robot's hulls [m] (robot.body: "
                                "paper does not contain them: reported)", f"{hull:.4g}", None))
        else:
            checks.append(Check(f"realised {term} clearance of the robot's hulls >= 0 [m]"
                                + (f" ({reason}: not promised)" if reason else ""),
                                f"{hull:.4g}", bool(hull >= -TOLERANCE) if promised else None))
    return checks


BRAKING_REST_SPEED = 1e-2  # [rad/s] Joseph et al.'s "at rest"


def braking_checks(log) -> list[Check]:
    """Joseph et al.'s promises: every command in the safe box (eq. 6); at rest at contact —
    where its separation is 0 and wherever a person's primitive holds a vertex of the
    robot's real hulls; the commanded torque within the limits."""

    b = braking_metrics(log)
    m = run_metrics(log)
    return [
        Check("every command |q̇_cmd| <= |q̇_brake| (eqs. 5-6, 10)",
              f"max excess {b['box_excess_command']:.3g} rad/s", b["box_excess_command"] <= TOLERANCE),
        Check(f"robot at rest (‖q̇‖ < {BRAKING_REST_SPEED:g} rad/s) whenever d_s = 0",
              f"max ‖q̇‖ {b['speed_at_contact']:.3g} rad/s over {b['contact_ticks']} ticks",
              b["speed_at_contact"] < BRAKING_REST_SPEED),
        Check(f"robot at rest (‖q̇‖ <= {BRAKING_REST_SPEED:g} rad/s) at every contact with "
              "its real hulls", f"max ‖q̇‖ {m['max_joint_speed_in_contact']:.3g} rad/s over "
              f"{m['contact_time']:.3f} s of contact",
              m["max_joint_speed_in_contact"] <= BRAKING_REST_SPEED),
        Check("realised |τ| / τ_max <= 1 (commanded)", f"{m['torque_usage']:.4g}",
              m["torque_usage"] <= 1 + TOLERANCE),
        Check("measured |q̇| beyond the box (velocity-loop lag, reported)",
              f"max {b['box_excess_measured']:.3g} rad/s", None),
        Check("QP fallbacks (reported)", f"{b['fallbacks']:.0f}", None),
        Check("final tracking error (reported)", f"{b['final_tracking_error'] * 1e3:.3g} mm", None),
        Check("realised limits (reported)", ", ".join(m["violations"]) or "none violated", None),
        base_check(m),
        Check("at contact with the robot's hulls (a human primitive holds a vertex, reported)",
              f"{m['contact_time']:.3f} s; speed toward the person {m['contact_speed']:.3g} m/s "
              f"({m['contact_speed_part'] or '-'}); energy {m['contact_energy']:.3g} J "
              f"({_part_text(m)}); kinetic energy {m['max_kinetic_energy_in_contact']:.3g} J; "
              f"{_closest_text(m)}", None),
    ]


def seam_checks(log, scenario) -> list[Check]:
    """The LCM seam's records: the robot side's reflexes (none may trip: a real Panda stops
    and its driver exits) and, from the controller side, commands the limits clipped before
    they left (the governor promises commands within the limits: a clipped one is a broken
    promise; for pd, reported)."""
    checks = []
    if "lcm_robot" in log:
        robot = dict(zip([str(n) for n in log["lcm_robot_names"]], log["lcm_robot"].T))
        reflex = robot["reflex"].max() if "reflex" in robot else 0.0
        checks.append(Check("robot side: no reflex tripped (a Panda would stop, its driver exit)",
                            "none" if reflex == 0 else f"reflex {int(reflex)} at "
                            f"{log['lcm_t'][np.argmax(robot['reflex'] > 0)]:.3f} s", reflex == 0))
        if "expired_ticks" in robot:
            checks.append(Check("robot side: ticks on the driver's expiry fallback (reported)",
                                f"{robot['expired_ticks'][-1]:.0f}", None))
    if "lcm_outbox_counts" in log:
        names = [str(n) for n in log["lcm_outbox_count_names"]]
        counts = dict(zip(names, log["lcm_outbox_counts"][-1]))
        clipped = counts.get("clipped", 0.0)
        promised = scenario.controller.type != "pd"
        checks.append(Check("controller side: commands beyond the robot's limits at the seam "
                            "(clipped; position mode: withheld)",
                            f"{clipped:.0f} of {counts.get('sent', 0):.0f} sent",
                            bool(clipped == 0) if promised else None))
        withheld = {k[len("withheld_"):]: v for k, v in counts.items() if k.startswith("withheld_")}
        checks.append(Check("controller side: commands withheld (reported; the robot keeps "
                            "its last)", ", ".join(f"{v:.0f} {k}" for k, v in withheld.items()),
                            None))
    return checks


def check_log(log) -> list[Check]:
    scenario = scenario_from_log(log)
    seam = seam_checks(log, scenario)
    if "interrupted_at" in log:  # Ctrl-C: the checks judge the part that was simulated
        seam = [Check("run interrupted (the checks cover the simulated part)",
                      f"at t = {float(log['interrupted_at']):.2f} of {scenario.duration:.2f} s",
                      None)] + seam
    if "dsm" in log:
        return erg_checks(log) + seam
    if "braking_diagnostics" in log:
        return braking_checks(log) + seam
    if scenario.controller.type == "erg" and "lcm_robot" in log:  # a robot side's log
        return realised_checks(log, scenario) + seam
    m = run_metrics(log)
    return [Check("realised constraints (no governor: nothing promised)",
                  ", ".join(m["violations"]) or "none violated", None)] + seam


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
