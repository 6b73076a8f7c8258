"""The promises a run makes, as numbers a sweep can count: one value and its limit each.

A run keeps a promise when value <= limit (+ TOLERANCE). The same judge as `erg-drake check`
(erg_drake.judge.checks): the realised trajectory on the robot's real hulls and the true
people, not the controller's prediction. Which promises a run makes follows from its
scenario:

- `static` (every governor or QP run): the constraints its controller enforces, as the
  largest depth by which one was exceeded (metrics.promised_depths; limit 0). Spheres and
  cylinders are left out when people are present (their primitives are moving obstacles:
  collision avoidance is not promised for them, Merckaert et al. §IV).
- `ssm` (erg with erg.human_safety.mode ssm and people): the largest speed of a hull vertex
  toward the person while a person's primitive holds it [m/s]; limit SSM_CONTACT_SPEED.
- `pfl` (mode pfl and people): the largest contact energy ½ m_eff v_n² over its region's
  ISO/TS 15066 limit [-]; limit 1.
- `braking_rest` (braking_qp with people): the largest ‖q̇‖ while a person's primitive holds
  a hull vertex [rad/s]; limit BRAKING_REST_SPEED.

Paper mode (erg.human_safety.mode paper) promises nothing about people: its runs make only
the static promise.
"""

from __future__ import annotations

import math

from erg_drake.judge.checks import BRAKING_REST_SPEED, SSM_CONTACT_SPEED, TOLERANCE
from erg_drake.judge.metrics import OBSTACLE_CONSTRAINTS, promised_depths
from erg_drake.schema import Scenario

PROMISES = ("static", "ssm", "pfl", "braking_rest")
UNITS = {"static": "depth (ratio-1, rad or m)", "ssm": "m/s", "pfl": "E / E_max",
         "braking_rest": "rad/s"}


def promise_values(metrics: dict, scenario: Scenario) -> dict[str, tuple[float, float]]:
    """Promise name -> (value, limit) for the promises this run makes (module docstring);
    `metrics` as run_metrics returns them."""
    kind = scenario.controller.type
    if kind == "pd":
        return {}
    depths = promised_depths(metrics, scenario)
    if scenario.humans:
        depths = {c: d for c, d in depths.items()
                  if c not in OBSTACLE_CONSTRAINTS[1:]}  # sphere, cylinder: the people
    finite = [d for d in depths.values() if math.isfinite(d)]
    out = {"static": (max([0.0] + finite), 0.0)}
    if not scenario.humans:
        return out
    mode = scenario.erg.human_safety.mode
    if kind == "erg" and mode == "ssm":
        out["ssm"] = (float(metrics["contact_speed"]), SSM_CONTACT_SPEED)
    elif kind == "erg" and mode == "pfl":
        out["pfl"] = (float(metrics["contact_limit_ratio"]), 1.0)
    elif kind == "braking_qp":
        out["braking_rest"] = (float(metrics["max_joint_speed_in_contact"]), BRAKING_REST_SPEED)
    return out


def broken(value: float, limit: float) -> bool:
    """A promise's value beyond its limit (NaN counts as broken: nothing was shown)."""
    return not value <= limit + TOLERANCE


def promise_columns(metrics: dict, scenario: Scenario) -> dict[str, float]:
    """promise_<name> and promise_<name>_limit row columns for a sweep's journal."""
    out = {}
    for name, (value, limit) in promise_values(metrics, scenario).items():
        out[f"promise_{name}"] = value
        out[f"promise_{name}_limit"] = limit
    return out
