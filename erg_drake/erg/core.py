"""The trajectory-based Explicit Reference Governor (seed 000 §IV-B) as a LeafSystem.

Every period T_s the governor moves the applied reference along the navigation field,
scaled by the dynamic safety margin (eq. 12 integrated over one period):

    q_v ← q_v + T_s · ρ(q_v, q_r) · Δ(q, q̇, q_v)

With `step_guard` a step is accepted only if the prediction from the measured state
with the *new* q_v keeps every enabled margin >= 0 (terminal energy at T included), else
it is halved (up to `max_step_halvings` times) and finally refused. Without it, a step
taken from a positive Δ can still cross a margin between two evaluations; with it, the
held q_v always has a safe prediction from the state it was accepted in. The guard's
prediction looks further ahead than T (`guard_extension_steps` more samples): with the paper's E_term = 12 J the set {V <= E_term} is not always
constraint-admissible (near gravity-loaded configurations the PD transient after T can
still exceed a torque limit), so a safe 200 ms alone does not make the held q_v safe
forever. The extension is a longer look, not a proof of invariance.

With `hypothesis_plants` (erg.payload_hypotheses) the plant may differ from the
controller's model: each hypothesis is rolled out with the controller's gravity term in
τ̂ and its own dynamics, Δ is the smallest over the model and every hypothesis, and the
guard checks them all. Vertices of a payload set, not a proof for the set between them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from erg_drake.erg import safety_margin as sm
from erg_drake.erg.navigation_field import NavigationFieldParams, navigation_field
from erg_drake.erg.predictor import Prediction, make_predictor
from erg_drake.model.body import Body
from erg_drake.model.chain import ChainModel, point_jacobians
from erg_drake.obstacles.geometry import ObstacleSet


NF_TERMS = ("attraction", "joint_range", "wall", "sphere", "cylinder")

GOVERNOR_DIAGNOSTICS = (
    ("dsm",)
    + tuple(f"dsm_{t}" for t in sm.TERMS)
    + tuple(f"nf_{t}" for t in NF_TERMS)
    + ("predicted_terminal_energy", "step_norm", "guard_halvings", "nonfinite_inputs")
)
"""Names of the governor's diagnostics vector, in order: Δ (eq. 43), each κΔ term, the NF
term norms, the predicted V(T) [J], ‖step‖ [rad], guard halvings, and the count of updates
with non-finite inputs."""


@dataclass(frozen=True)
class GovernorParams:
    period: float
    prediction_dt: float
    prediction_steps: int
    step_guard: bool
    max_step_halvings: int
    guard_extension_steps: int
    guard_thresholds: np.ndarray  # per TERMS: the smallest raw margin the guard accepts
    navigation: NavigationFieldParams
    margins: sm.SafetyMarginParams


@dataclass
class GovernorStep:
    q_v: np.ndarray
    diagnostics: np.ndarray


class GovernorCore:
    """The governor's update on numpy arrays: rollout, DSM, NF, guarded step."""

    def __init__(self, *, plant, body: Body, kp, kd, params: GovernorParams, predictor: str = "fast",
                 hypothesis_plants=()):
        self.params = params
        self._predictors = [make_predictor(predictor, plant=plant, body=body,
                                           kp=kp, kd=kd)]
        self._predictors += [make_predictor(predictor, plant=other, controller_plant=plant,
                                            body=body, kp=kp, kd=kd)
                             for other in hypothesis_plants]
        self._chain = ChainModel.from_body(plant, body)

    @property
    def hypotheses(self) -> int:
        """Plant hypotheses besides the controller's model."""
        return len(self._predictors) - 1

    def predict(self, q, v, q_v, steps=None, hypothesis: int = 0):
        """The rollout on the controller's model (0) or on plant hypothesis i (i >= 1)."""
        p = self.params
        return self._predictors[hypothesis].rollout(q, v, q_v, p.prediction_dt,
                                                    steps or p.prediction_steps)

    def margins(self, q, v, q_v, obstacles):
        """Δ, the κ-scaled terms and the raw margins of holding q_v from (q, q̇): each the
        smallest over the model and the plant hypotheses."""
        results = [sm.dynamic_safety_margin(self.predict(q, v, q_v, hypothesis=h), obstacles,
                                            self.params.margins)
                   for h in range(len(self._predictors))]
        if len(results) == 1:
            return results[0]
        return (min(r[0] for r in results), np.min([r[1] for r in results], axis=0),
                np.min([r[2] for r in results], axis=0))

    def guard_prediction(self, q, v, q_v, hypothesis: int = 0) -> Prediction:
        """The prediction over T continued for the guard's extension (same step, so the
        energy at sample prediction_steps is V(T))."""
        p = self.params
        return self.predict(q, v, q_v, p.prediction_steps + p.guard_extension_steps, hypothesis)

    def is_safe_to_hold(self, q, v, q_v, obstacles) -> bool:
        """Every enabled margin >= its guard threshold over the guard's prediction
        (terminal energy at T), on the model and on every plant hypothesis."""
        p = self.params
        for h in range(len(self._predictors)):
            raw = sm.raw_margins(self.guard_prediction(q, v, q_v, h), obstacles, p.margins,
                                 terminal_index=p.prediction_steps)
            if not sm.all_enabled_margins_nonnegative(raw - p.guard_thresholds, p.margins):
                return False
        return True

    def update(self, q, v, q_v, q_r, obstacles: ObstacleSet) -> GovernorStep:
        p = self.params
        delta, scaled, raw = self.margins(q, v, q_v, obstacles)
        P, J = point_jacobians(self._chain, q_v)
        rho, parts = navigation_field(q_v, q_r, P, J, p.margins.body, obstacles, p.navigation)
        step = p.period * delta * rho
        halvings = 0
        if p.step_guard and np.any(step != 0):
            while True:
                if self.is_safe_to_hold(q, v, q_v + step, obstacles):
                    break
                if halvings == p.max_step_halvings:
                    step = np.zeros_like(step)
                    halvings += 1
                    break
                step = step / 2
                halvings += 1
        diagnostics = np.concatenate([
            [delta], scaled, [np.linalg.norm(parts[t]) for t in NF_TERMS],
            [p.margins.e_term - raw[sm.TERMS.index("terminal_energy")],
             np.linalg.norm(step), halvings, 0.0]])
        return GovernorStep(q_v=q_v + step, diagnostics=diagnostics)


def governor_params(erg_config, limits, body: Body) -> GovernorParams:
    """GovernorParams from a scenario's `erg:` block (erg_drake.scenario.schema.ErgConfig),
    the arm's limits and the body the ERG keeps off obstacles."""
    e = erg_config
    g = e.guard_margins
    tight = e.dsm_tightening
    static = e.dsm_static_margins
    kappa = {
        "torque": e.kappa_tau, "joint_range": e.kappa_q, "joint_speed": e.kappa_qd,
        "ee_speed": e.kappa_ee, "wall": e.kappa_w, "sphere": e.kappa_s, "cylinder": e.kappa_c,
        "terminal_energy": e.kappa_e,
    }
    return GovernorParams(
        period=e.period, prediction_dt=e.prediction_dt, prediction_steps=e.prediction_steps,
        step_guard=e.step_guard, max_step_halvings=e.max_step_halvings,
        guard_extension_steps=e.guard_extension_steps,
        guard_thresholds=np.array([
            {"torque": g.torque, "joint_range": g.joint_range, "joint_speed": g.joint_speed,
             "ee_speed": g.ee_speed, "terminal_energy": 0.0}.get(t, g.obstacle) for t in sm.TERMS]),
        navigation=NavigationFieldParams(
            eta=e.eta, delta_q=e.delta_q, zeta_q=e.zeta_q, q_min=limits.q_min, q_max=limits.q_max,
            eta_w=e.eta_w, delta_w=e.delta_w, zeta_w=e.zeta_w, eta_s=e.eta_s, delta_s=e.delta_s,
            zeta_s=e.zeta_s, eta_c=e.eta_c, delta_c=e.delta_c, zeta_c=e.zeta_c),
        margins=sm.SafetyMarginParams(
            kappa={k: v * e.kappa_scale for k, v in kappa.items()},
            enabled={t: bool(getattr(e.terms, t)) for t in sm.TERMS},
            e_term=e.e_term, tau_max=limits.tau_max * (1 - tight),
            q_min=limits.q_min + (e.delta_q if static else 0.0),
            q_max=limits.q_max - (e.delta_q if static else 0.0),
            qd_max=limits.qd_max * (1 - tight),
            ee_linear_speed=limits.ee_linear_speed * (1 - tight),
            ee_angular_speed=limits.ee_angular_speed * (1 - tight),
            body=body,
            obstacle_margins=(e.delta_w, e.delta_s, e.delta_c) if static else (0.0, 0.0, 0.0)),
    )
