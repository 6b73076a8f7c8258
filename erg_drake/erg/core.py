"""The trajectory-based Explicit Reference Governor (Merckaert et al. §IV-B): its update on numpy
arrays (the LeafSystem around it is erg_drake.erg.systems.ErgGovernor).

Every period T_s the governor moves the applied reference along the navigation field,
scaled by the dynamic safety margin (eq. 12 integrated over one period):

    q_v ← q_v + T_s · ρ(q_v, q_r) · Δ(q, q̇, q_v)

With `step_guard` a step is accepted only if it passes the guard, else it is halved (up to
`max_step_halvings` times), then holding q_v is tried. A step taken from a positive Δ can
still cross a margin between two evaluations, and with the paper's E_term = 12 J the set
{V <= E_term} is not always constraint-admissible (near gravity-loaded configurations the
PD transient after T can still exceed a torque limit), so Δ alone does not make the held
q_v safe forever. Two guards:

- "failsafe" (default; erg_drake.erg.failsafe): the new q_v held one period, then braking
  to rest, keeps every margin: a proof for all time on the exact model. When no candidate
  passes, the governor executes the failsafe verified one tick earlier (it brakes).
- "hold": the new q_v held over T and `guard_extension_steps` more samples. A longer look,
  not a proof: a lightly damped arm can still overshoot after the look ends.

With people who move (erg.human_safety, modes ssm and pfl) the failsafe also keeps the
people's condition on their reachable sets (erg_drake.erg.human_safety), and Δ has a human
term over T.

With `hypothesis_plants` (erg.payload_hypotheses) the plant may differ from the
controller's model: each hypothesis is rolled out with the controller's gravity term in
τ̂ and its own dynamics, Δ is the smallest over the model and every hypothesis, and the
guard checks them all. Vertices of a payload set, not a proof for the set between them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from erg_drake.erg import safety_margin as sm
from erg_drake.erg.navigation_field import NAMES, NavigationFieldParams, navigation_field_parts
from erg_drake.erg import failsafe, human_safety
from erg_drake.erg.failsafe import FailsafeParams
from erg_drake.erg.human_safety import HumanSafetyParams
from erg_drake.erg.predictor import Prediction, braking_setpoint, make_predictor
from erg_drake.kernels import COMPILED_KERNELS, Kernels
from erg_drake.model.body import Body
from erg_drake.model.chain import (
    ChainModel, dynamics_terms, mass_matrix, point_jacobians)
from erg_drake.obstacles.geometry import ObstacleSet


GUARDS = ("failsafe", "hold")
_HUMAN = sm.TERMS.index("human")
HOLD_PIECE = 0.1  # [s] a holding failsafe is rolled out this much at a time
_TERMINAL = sm.TERMS.index("terminal_energy")

NF_TERMS = NAMES  # the navigation field's parts, in its order

GOVERNOR_DIAGNOSTICS = (
    ("dsm",)
    + tuple(f"dsm_{t}" for t in sm.TERMS)
    + tuple(f"nf_{t}" for t in NF_TERMS)
    + ("predicted_terminal_energy", "step_norm", "guard_halvings", "braking", "nonfinite_inputs",
       "envelope_breach", "envelope_q", "envelope_v", "state_age")
)
"""Names of the governor's diagnostics vector, in order: Δ (eq. 43), each κΔ term, the NF
term norms, the predicted V(T) [J], ‖step‖ [rad], guard halvings, whether the failsafe is
being executed (1: braking, erg_drake.erg.failsafe), the count of updates with non-finite
inputs, whether the measured state was outside the envelope of the last verified failsafe's
prediction for the time it was measured (1: it brakes, or with a holding failsafe holds q_v)
and how far from it it was (the largest |q − q̂| [rad] and |q̇ − q̂̇| [rad/s], NaN without a
prediction), and the age [s] of the state the update started from.
Ticks spent braking evaluate no margin: their Δ and terms are NaN."""
_DIAG = {name: i for i, name in enumerate(GOVERNOR_DIAGNOSTICS)}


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
    guard: str  # GUARDS
    failsafe: FailsafeParams
    human: HumanSafetyParams | None  # None: no person, or the paper's mode
    # (|q − q̂| [rad], |q̇ − q̂̇| [rad/s]) beyond which the measured state is outside the last
    # tick's prediction (GovernorCore.outside_envelope); None: not checked
    envelope: tuple[float, float] | None

    @staticmethod
    def from_config(config, limits, body: Body, people: bool) -> "GovernorParams":
        """From a scenario's `erg:` block (erg_drake.schema.ErgConfig), the arm's limits and
        the body the ERG keeps off obstacles; `people`: the scenario has moving people
        (their human-safety mode then applies)."""
        e = config
        g = e.guard_margins
        human = None
        if people and e.human_safety.mode != "paper":
            human = HumanSafetyParams.from_config(e.human_safety)
        return GovernorParams(
            period=e.period, prediction_dt=e.prediction_dt, prediction_steps=e.prediction_steps,
            step_guard=e.step_guard, max_step_halvings=e.max_step_halvings,
            guard_extension_steps=e.guard_extension_steps, guard=e.guard,
            failsafe=FailsafeParams.from_config(e.failsafe, e.prediction_dt),
            guard_thresholds=np.array([
                {"torque": g.torque, "joint_range": g.joint_range, "joint_speed": g.joint_speed,
                 "ee_speed": g.ee_speed, "terminal_energy": 0.0, "human": 0.0}.get(t, g.obstacle)
                for t in sm.TERMS]),
            navigation=NavigationFieldParams.from_config(e, limits),
            margins=sm.SafetyMarginParams.from_config(e, limits, body),
            human=human,
            envelope=None if e.envelope is None else (e.envelope.q, e.envelope.v))


@dataclass
class GovernorStep:
    q_v: np.ndarray
    diagnostics: np.ndarray
    braking: bool  # braking is being executed (the failsafe, or outside the envelope)
    # [q0; q̇0; t0]: the state the accepted q_v's failsafe was verified from and when it
    # holds, on the state's clock (t0 NaN: one period before the next update); NaN: none
    expected: np.ndarray


class GovernorCore:
    """The governor's update on numpy arrays: rollout, DSM, NF, guarded step."""

    def __init__(self, *, plant, body: Body, kp, kd, params: GovernorParams,
                 kernels: Kernels = COMPILED_KERNELS, hypothesis_plants=()):
        """`kernels`: the implementation of the rollout, the margins and the navigation field
        (erg_drake.kernels; the compiled ones and their oracles agree to rounding)."""
        self.params = params
        self.kernels = kernels
        self._predictors = [make_predictor(kernels.rollout, plant=plant, body=body,
                                           kp=kp, kd=kd)]
        self._predictors += [make_predictor(kernels.rollout, plant=other, controller_plant=plant,
                                            body=body, kp=kp, kd=kd)
                             for other in hypothesis_plants]
        self._chain = ChainModel.from_body(plant, body)
        self._kp = np.asarray(kp, float)
        self._kd = np.asarray(kd, float)
        self._arms = failsafe.lever_arms(self._chain, body)
        self._gravity_lipschitz = failsafe.gravity_lipschitz(self._chain)
        self._rest_static = failsafe.rest_energy_for(params.failsafe.rest_displacement, kp,
                                                     self._arms)
        # The static terms the failsafe keeps (sm.TERMS order): V(T) and the people are not.
        enabled = dict(params.margins.enabled, terminal_energy=False, human=False)
        self._failsafe_terms = np.array([enabled[t] for t in sm.TERMS])
        self._no_expectation = np.full(2 * self._kp.size + 1, np.nan)
        self._no_expectation.setflags(write=False)

    @property
    def hypotheses(self) -> int:
        """Plant hypotheses besides the controller's model."""
        return len(self._predictors) - 1

    def predict(self, q, v, q_v, steps=None, hypothesis: int = 0):
        """The rollout on the controller's model (0) or on plant hypothesis i (i >= 1)."""
        p = self.params
        return self._predictors[hypothesis].rollout(q, v, q_v, p.prediction_dt,
                                                    steps or p.prediction_steps)

    def margins(self, q, v, q_v, obstacles, prediction: Prediction | None = None):
        """Δ, the κ-scaled terms and the raw margins of holding q_v from (q, q̇): each the
        smallest over the model and the plant hypotheses (`prediction`: the model's, if
        already rolled out)."""
        results = [sm.dynamic_safety_margin(
            prediction if h == 0 and prediction is not None
            else self.predict(q, v, q_v, hypothesis=h), obstacles, self.params.margins,
            self.kernels.margins)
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
                                 terminal_index=p.prediction_steps,
                                 implementation=self.kernels.margins)
            if not sm.all_enabled_margins_nonnegative(raw - p.guard_thresholds, p.margins):
                return False
        return True

    def update(self, q, v, q_v, q_r, obstacles: ObstacleSet, braking: bool = False,
               state_age: float = 0.0, expected=None, state_time=None,
               braking_ticks: int = 0) -> GovernorStep:
        """One tick: q_v ← q_v + T_s Δ ρ, the step guarded (eq. 12; module docstring).
        `braking`: braking was being executed at the previous tick; it then continues
        until the arm is at rest (V <= E_rest), and the governor resumes from there.
        `braking_ticks`: for how many ticks it has been executed. Past the failsafe's
        horizon the plant is not the model (on the model the verified braking is at rest
        by then): each tick then also tries holding the q_v in force, and a hold whose
        failsafe passes ends the braking (`past_horizon`, `release_hold`).
        `state_age` [s]: how old (q, q̇) is (a robot heard over LCM, plus the command's way
        back): it is first advanced that long under the q_v in force. `state_time` [s]:
        when (q, q̇) was measured, on the clock of `expected` (None: one period after it).
        `expected`: the last tick's GovernorStep.expected, from which the state the
        accepted failsafe predicts for `state_time` is rolled out (holding q_v: what the
        loop executes until the next q_v, however late that is); a state outside
        GovernorParams.envelope around it was not predicted by any verified failsafe: the
        governor brakes (within the torque limits) instead of stepping from it, or, with a
        holding failsafe, holds q_v (the robot's own failsafe; a braking reference computed
        from late states would feed them back through the loop's delay)."""
        p = self.params
        deviation = self.deviation(q, v, q_v, expected, state_time)
        start_time = np.nan if state_time is None else float(state_time) + state_age
        if state_age > 0:
            q, v = self.advance(q, v, q_v, state_age)
        static, people = obstacles.split_people()
        human = p.human is not None and any(people.counts)
        if not human:
            static, people = obstacles, ObstacleSet.empty()
        bound = p.envelope
        breach = bool(not braking and bound is not None
                      and (deviation[0] > bound[0] or deviation[1] > bound[1]))
        if breach and not p.failsafe.braking:
            return self._braking_result(q_v, q_v, breach, deviation, state_age, braking=False)
        if braking or breach:
            rest = self.rest_energy(q, people)
            new_q_v, still_braking = self.braking_step(q, v, q_v, rest)
            if still_braking and braking and self.past_horizon(braking_ticks):
                # The verified failsafe holds its q_v from here on (erg_drake.erg.failsafe).
                new_q_v = q_v
                if self.release_hold(q, v, q_v, static, people, rest):
                    # This tick still executes the failsafe (its hold; the diagnostic says
                    # so, Δ is not evaluated); the next steps from the verified hold.
                    released = self._braking_result(q_v, q_v, breach, deviation, state_age)
                    released.braking = False
                    released.expected = np.concatenate([q, v, [start_time]])
                    return released
            if still_braking:  # not yet at rest
                return self._braking_result(q_v, new_q_v, breach, deviation, state_age)
        # With the reachable-set term, one rollout (with point speeds) serves the static
        # terms and the people's; with people as obstacles, the plain rollout does.
        distance = human and p.human.delta_term == "distance"
        extended = self._extended(q, v, q_v, p.prediction_steps) if human and not distance else None
        delta, scaled, raw = self.margins(q, v, q_v, obstacles if distance else static, extended)
        if human and not distance:
            h = human_safety.people_margin(extended, people, p.margins.body, p.human,
                                           p.prediction_dt)[0]
            raw[_HUMAN] = h
            scaled[_HUMAN] = p.margins.kappa["human"] * h if p.margins.enabled["human"] else np.inf
            delta = max(float(np.min(scaled)), 0.0)
        P, J = point_jacobians(self._chain, q_v)
        parts = navigation_field_parts(q_v, q_r, P, J, p.margins.body, obstacles, p.navigation,
                                       self.kernels.navigation)
        step = p.period * delta * parts.sum(axis=0)
        halvings, braking, expected = 0, False, self._no_expectation
        if p.step_guard and p.guard == "failsafe":
            step, halvings, braking, new_q_v, verified = self._failsafe_guard(
                q, v, q_v, step, static, people)
            if verified:
                expected = np.concatenate([q, v, [start_time]])
        elif p.step_guard and np.any(step != 0):
            while not self.is_safe_to_hold(q, v, q_v + step, obstacles):
                if halvings == p.max_step_halvings:
                    step = np.zeros_like(step)
                    halvings += 1
                    break
                step = step / 2
                halvings += 1
            new_q_v = q_v + step
        else:
            new_q_v = q_v + step
        diagnostics = np.concatenate([
            [delta], scaled, np.sqrt(np.einsum("ij,ij->i", parts, parts)),
            [p.margins.e_term - raw[_TERMINAL], np.sqrt(step @ step), halvings, float(braking),
             0.0, 0.0, deviation[0], deviation[1], state_age]])
        return GovernorStep(q_v=new_q_v, diagnostics=diagnostics, braking=braking,
                            expected=expected)

    def advance(self, q, v, q_v, duration: float):
        """(q, q̇) `duration` [s] on, with q_v held (steps of at most 1 ms)."""
        steps = max(1, int(np.ceil(duration / 1e-3 - 1e-9)))
        prediction = self._predictors[0].rollout(q, v, q_v, duration / steps, steps)
        return prediction.q[-1].copy(), prediction.v[-1].copy()

    def deviation(self, q, v, q_v, expected, state_time=None) -> tuple[float, float]:
        """(max |q − q̂| [rad], max |q̇ − q̂̇| [rad/s]) of the measured state from (q̂, q̂̇),
        the state `expected` = [q0; q̇0; t0] reaches holding q_v (the q_v in force) until
        `state_time` (None or t0 NaN: one period on). (NaN, NaN) without an expectation, or
        for a state measured before t0 (a status from before the q_v acted) or more than
        the failsafe's horizon after it."""
        n = q.shape[0]
        if expected is None or not np.all(np.isfinite(expected[:2 * n])):
            return np.nan, np.nan
        t0 = expected[2 * n]
        elapsed = (self.params.period if state_time is None or not np.isfinite(t0)
                   else float(state_time) - t0)
        if not (-1e-9 <= elapsed <= self.params.failsafe.steps * self.params.prediction_dt):
            return np.nan, np.nan
        q_hat, v_hat = expected[:n], expected[n:2 * n]
        if elapsed > 1e-9:
            q_hat, v_hat = self.advance(q_hat, v_hat, q_v, elapsed)
        return float(np.max(np.abs(q - q_hat))), float(np.max(np.abs(v - v_hat)))

    # -- the failsafe guard (erg_drake.erg.failsafe) ----------------------------------------

    def _braking_result(self, q_v, new_q_v, breach: bool = False, deviation=(np.nan, np.nan),
                        state_age: float = 0.0, braking: bool = True) -> GovernorStep:
        """A tick spent braking (or, `braking` false, holding q_v): Δ and the terms are not
        evaluated (NaN)."""
        diagnostics = np.full(len(GOVERNOR_DIAGNOSTICS), np.nan)
        diagnostics[_DIAG["step_norm"]] = np.linalg.norm(new_q_v - q_v)
        diagnostics[_DIAG["guard_halvings"]] = 0.0
        diagnostics[_DIAG["braking"]] = float(braking)
        diagnostics[_DIAG["nonfinite_inputs"]] = 0.0
        diagnostics[_DIAG["envelope_breach"]] = float(breach)
        diagnostics[_DIAG["envelope_q"]], diagnostics[_DIAG["envelope_v"]] = deviation
        diagnostics[_DIAG["state_age"]] = state_age
        return GovernorStep(q_v=new_q_v, diagnostics=diagnostics, braking=braking,
                            expected=self._no_expectation)

    def _failsafe_guard(self, q, v, q_v, step, static, people):
        """(step, halvings, braking, new q_v, verified): the first of step, step/2, ..., 0
        whose failsafe passes (verified: true), else
        the executed failsafe: braking, or with a holding failsafe (FailsafeParams.braking
        false) q_v held — the failsafe verified at the last tick, continued."""
        p = self.params
        rest = self.rest_energy(q, people)
        thresholds = (self.failsafe_thresholds(q, rest) if p.failsafe.braking
                      else p.guard_thresholds)  # a holding failsafe grows them at its end
        candidates = [step / 2 ** k for k in range(p.max_step_halvings + 1)] \
            if np.any(step != 0) else []
        budget = [p.failsafe.budget]  # samples a holding failsafe may still roll out
        for relaxed in (False, True):  # the recovery thresholds only when nothing passes
            limits = (self.recovery_thresholds(q, v, q_v, static, rest, thresholds) if relaxed
                      else thresholds)
            if limits is None:
                continue
            for halvings, candidate in enumerate(candidates + [np.zeros_like(step)]):
                if budget[0] is not None and budget[0] <= 0:
                    break  # spent: q_v is held below (the hold verified last tick)
                prediction = self._verified_failsafe(q, v, q_v + candidate, static, people, rest,
                                                     limits, budget)
                if prediction is not None:
                    return candidate, halvings, False, q_v + candidate, True
        if not p.failsafe.braking:
            return np.zeros_like(step), len(candidates) + 1, False, q_v, False
        new_q_v, _ = self.braking_step(q, v, q_v, rest)
        return new_q_v - q_v, len(candidates) + 1, True, new_q_v, False

    def _extended(self, q, v, q_v, steps, hypothesis: int = 0, **failsafe):
        return self._predictors[hypothesis].rollout_extended(
            q, v, q_v, self.params.prediction_dt, steps, **failsafe)

    def _period_steps(self) -> int:
        return max(1, int(round(self.params.period / self.params.prediction_dt)))

    def rest_energy(self, q, people: ObstacleSet) -> float:
        """E_rest [J] at q: the smaller of the static certificate's (erg_drake.erg.failsafe)
        and, with people, the human-safety mode's (erg_drake.erg.human_safety.rest_energy)."""
        rest = self._rest_static
        if self.params.human is not None and any(people.counts):
            _, J = point_jacobians(self._chain, q)
            rest = min(rest, human_safety.rest_energy(self.params.human, people, J,
                                                      mass_matrix(self._chain, q)))
        return rest

    def failsafe_thresholds(self, q, rest: float) -> np.ndarray:
        """The guard's thresholds grown by what may still change once V <= rest."""
        mobility = failsafe.joint_mobility(self._chain, q)
        bounds = failsafe.rest_bounds(rest, self._kp, self._kd, self._arms, mobility,
                                      self._gravity_lipschitz)
        return self.params.guard_thresholds + np.array([bounds.get(t, 0.0) for t in sm.TERMS])

    def recovery_thresholds(self, q, v, q_v, static: ObstacleSet, rest: float, thresholds):
        """Thresholds that let a state already inside some guard threshold move (else None).

        Every failsafe starts at the measured state, so if a margin there is below its
        threshold (a start 2 mm from a wall, against 3 mm + the rest travel), no candidate
        can pass and the arm, at rest, would never move again. Such a term's threshold
        becomes its current value, but not less than what the rest certificate needs (the
        rest bounds: the margin stays >= 0 once at rest): the arm may move where that
        margin does not shrink. The guard's slip margins are spent there."""
        now = self._extended(q, v, q_v, 0)
        current = sm.raw_margins(now, static, self.params.margins,
                                 implementation=self.kernels.margins)
        inside = self._failsafe_terms & (current < thresholds)
        if not np.any(inside):
            return None
        floor = thresholds - self.params.guard_thresholds
        return np.where(inside, np.maximum(current, floor), thresholds)

    def failsafe(self, q, v, q_v, rest: float, hypothesis: int = 0,
                 with_speeds: bool = False) -> Prediction:
        """Hold q_v for one period from (q, q̇), then brake until V <= rest (the prediction
        ends there) or for FailsafeParams.steps samples; with FailsafeParams.braking false,
        hold q_v throughout (until V <= rest, tested every period)."""
        p, f = self.params, self.params.failsafe
        period = self._period_steps()
        return self._extended(q, v, q_v, max(period, f.steps), hypothesis, brake_start=period,
                              brake_every=period, beta_over_period=f.beta / p.period,
                              torque_fraction=f.torque_fraction, tau_max=p.margins.tau_max,
                              rest_energy=rest, with_speeds=with_speeds, hold=not f.braking)

    def failsafe_holds(self, q, v, q_v, static: ObstacleSet, people: ObstacleSet, rest: float,
                       thresholds=None) -> bool:
        """Whether the failsafe from (q, q̇) with q_v is verified (`_verified_failsafe`)."""
        return self._verified_failsafe(q, v, q_v, static, people, rest, thresholds) is not None

    def _verified_failsafe(self, q, v, q_v, static: ObstacleSet, people: ObstacleSet,
                           rest: float, thresholds=None, budget=None) -> Prediction | None:
        if not self.params.failsafe.braking:
            return self._verified_hold(q, v, q_v, static, people, thresholds, budget)
        return self._verified_braking(q, v, q_v, static, people, rest, thresholds)

    def _terminal_set(self, q_v, static: ObstacleSet, thresholds):
        """energies ↦ whether {V <= E} about the held q_v keeps every enabled static margin
        above `thresholds` (failsafe.terminal_set_fits, with this arm's rooms at rest)."""
        m = self.params.margins
        rest = self._extended(q_v, np.zeros_like(q_v), q_v, 0)  # at rest at q_v: τ = g(q_v)
        at_rest = sm.raw_margins(rest, static, m, implementation=self.kernels.margins)
        on = dict(zip(sm.TERMS, self._failsafe_terms))
        limit = dict(zip(sm.TERMS, thresholds))
        off = np.full_like(q_v, np.inf)
        rooms = (m.tau_max - limit["torque"] if on["torque"] else off,
                 (np.minimum(q_v - m.q_min, m.q_max - q_v) - limit["joint_range"]
                  if on["joint_range"] else off),
                 m.qd_max - limit["joint_speed"] if on["joint_speed"] else off)
        ee = at_rest[sm.TERMS.index("ee_speed")] - limit["ee_speed"] if on["ee_speed"] else np.inf
        obstacle = min((at_rest[sm.TERMS.index(t)] - limit[t] if on[t] else np.inf)
                       for t in ("wall", "sphere", "cylinder"))
        chain = dict(kp=self._kp, kd=self._kd, arms=self._arms,
                     mobility=failsafe.joint_mobility(self._chain, q_v),
                     gravity_lipschitz=self._gravity_lipschitz, q_v=q_v, tau_rest=rest.tau[0],
                     limits_room=rooms, ee_room=ee, obstacle_room=obstacle)
        return lambda energies: failsafe.terminal_set_fits(energies, **chain)

    def _verified_hold(self, q, v, q_v, static: ObstacleSet, people: ObstacleSet,
                       thresholds=None, budget=None) -> Prediction | None:
        """A failsafe that holds q_v (FailsafeParams.braking false), verified for all time:
        the prediction holding q_v up to sample N, where N is the first ERG-period sample
        at which the terminal certificate holds (V <= V_N from then on keeps q within δ of
        q_v and |q̇_i| within ω_i: failsafe.terminal_set_fits, joint by joint, against the
        arm's room at rest at q_v); every sample up to N above `thresholds`
        (default the guard's); with
        people, V_N within the mode's rest energy and their condition up to N. None when no
        such N exists within FailsafeParams.steps samples (the whole prediction is returned:
        it predicts the next period's state). Plant hypotheses are held to
        `thresholds` grown by the static rest bounds over the whole horizon (they need not
        settle about q_v under the model's gravity). `budget`: a one-element list of the
        samples the tick may still roll out (None inside: no limit), decremented; once it is
        spent the hold is not verified (None)."""
        p, f = self.params, self.params.failsafe
        base = p.guard_thresholds if thresholds is None else thresholds
        human = p.human is not None and any(people.counts)
        e_human = np.inf
        if human:
            _, J = point_jacobians(self._chain, q)
            e_human = human_safety.rest_energy(p.human, people, J, mass_matrix(self._chain, q))
        terms = self._failsafe_terms
        period = self._period_steps()
        q_v = np.asarray(q_v, float)
        fits = self._terminal_set(q_v, static, base)
        # Rolled out a piece at a time (from each piece's last sample), ending at the first
        # piece that holds the terminal sample; after it the certificate keeps every margin,
        # so the samples checked against `base` are the prefix up to that piece.
        chunk = max(period, int(round(HOLD_PIECE / p.prediction_dt)) // period * period)
        parts, start, terminal = [], (np.asarray(q, float), np.asarray(v, float)), None
        done = 0
        while done < f.steps and terminal is None:
            steps = min(chunk, f.steps - done)
            if budget is not None and budget[0] is not None:
                if budget[0] <= 0:
                    return None
                budget[0] -= steps
            part = self._extended(start[0], start[1], q_v, steps, 0, brake_start=-1,
                                  with_speeds=human)
            raw = sm.raw_margins(part, static, p.margins, implementation=self.kernels.margins)
            if np.any(terms & ~(raw >= base)):
                return None
            energies = part.energy[::period]  # samples 0, period, ...
            ok = fits(energies) & (energies <= e_human)
            if np.any(ok):
                terminal = done + int(np.argmax(ok)) * period
            parts.append(part)
            done += steps
            start = (part.q[-1], part.v[-1])
        if terminal is None:
            return None
        prediction = Prediction.joined(parts)
        verified = prediction.samples(0, terminal + 1)
        if human and human_safety.people_margin(verified, people, p.margins.body, p.human,
                                                p.prediction_dt, margin=True)[0] < 0.0:
            return None
        if self.hypotheses:
            grown = self.failsafe_thresholds(q, self._rest_static) - p.guard_thresholds + base
            for hypothesis in range(1, len(self._predictors)):
                other = self._extended(q, v, q_v, f.steps, hypothesis, brake_start=-1,
                                       with_speeds=human)
                raw = sm.raw_margins(other, static, p.margins, implementation=self.kernels.margins)
                if np.any(terms & ~(raw >= grown)):
                    return None
                if human and human_safety.people_margin(other, people, p.margins.body, p.human,
                                                        p.prediction_dt, margin=True)[0] < 0.0:
                    return None
        prediction.at_rest = True  # verified for all time (the terminal certificate)
        return prediction

    def _verified_braking(self, q, v, q_v, static: ObstacleSet, people: ObstacleSet,
                          rest: float, thresholds=None) -> Prediction | None:
        """The model's failsafe prediction if the failsafe from (q, q̇) with q_v comes to rest (V <= rest) on the model and, on
        the model and every plant hypothesis, keeps every enabled static margin above
        `thresholds` (default: failsafe_thresholds) and, with people, the human-safety
        condition with its margins. A hypothesis need not come to rest: the braking
        reference follows q, so under the model's gravity another payload drifts at about
        (T/β) M⁻¹ Δg; the rest certificate is the model's. None when it does not."""
        p = self.params
        thresholds = self.failsafe_thresholds(q, rest) if thresholds is None else thresholds
        human = p.human is not None and any(people.counts)
        verified = None
        for hypothesis in range(len(self._predictors)):
            prediction = self.failsafe(q, v, q_v, rest, hypothesis, with_speeds=human)
            if hypothesis == 0 and not prediction.at_rest:
                return None
            raw = sm.raw_margins(prediction, static, p.margins, implementation=self.kernels.margins)
            if np.any(self._failsafe_terms & ~(raw >= thresholds)):
                return None
            if human and human_safety.people_margin(prediction, people, p.margins.body, p.human,
                                                    p.prediction_dt, margin=True)[0] < 0.0:
                return None
            verified = prediction if hypothesis == 0 else verified
        return verified

    def blind_braking_step(self, q, v, q_v) -> tuple[np.ndarray, bool]:
        """`braking_step` when the obstacles are unknown (stale sensing): the failsafe
        verified at the last good tick, continued, to the strictest rest energy (the static
        certificate's and, with people, ssm's). A holding failsafe (FailsafeParams.braking
        false) continues by holding q_v."""
        if not self.params.failsafe.braking:
            return q_v, False
        rest = self._rest_static
        if self.params.human is not None:
            _, J = point_jacobians(self._chain, q)
            strict = dataclasses.replace(self.params.human, mode="ssm")
            rest = min(rest, human_safety.rest_energy(strict, ObstacleSet.empty(), J,
                                                      mass_matrix(self._chain, q)))
        return self.braking_step(q, v, q_v, rest)

    def past_horizon(self, braking_ticks: int) -> bool:
        """Whether an executed braking has lasted the failsafe's horizon: the verified
        failsafe is at rest by then on the exact model (V <= E_rest) and holds its q_v from
        there on, so the governor holds it too, whatever V is.

        On a plant heavier than the model the arm rests sagged by about K_P⁻¹Δg below q_v
        and V never falls to E_rest; the braking setpoint, re-anchored at the measured q
        every tick, would let it creep down at about Δg/((β/T)·M) (0.05 rad/s for 10 N·m).
        A braking failsafe only (a holding one never brakes)."""
        p = self.params
        return (p.failsafe.braking
                and braking_ticks * p.period >= p.failsafe.steps * p.prediction_dt)

    def release_hold(self, q, v, q_v, static: ObstacleSet, people: ObstacleSet,
                     rest: float) -> bool:
        """Whether a braking held past its horizon ends: holding the q_v in force from
        (q, q̇) passes the failsafe (that hold is then the verified failsafe followed),
        against the failsafe's thresholds or, where the arm has sagged inside one, the
        recovery thresholds (`recovery_thresholds`: no such margin shrinks)."""
        thresholds = self.failsafe_thresholds(q, rest)
        for limits in (thresholds,
                       self.recovery_thresholds(q, v, q_v, static, rest, thresholds)):
            if limits is not None and self._verified_failsafe(
                    q, v, q_v, static, people, rest, limits) is not None:
                return True
        return False

    def braking_step(self, q, v, q_v, rest: float) -> tuple[np.ndarray, bool]:
        """(the executed failsafe's next q_v, whether it still brakes): q_v itself once
        V <= rest (at rest: the braking ends), else the braking setpoint."""
        p, f = self.params, self.params.failsafe
        M, g, c = dynamics_terms(self._chain, q, v)
        e = q_v - q
        if 0.5 * v @ M @ v + 0.5 * e @ (self._kp * e) <= rest:
            return q_v, False
        out = np.empty_like(q)
        braking_setpoint(M, g, c, np.asarray(v, float), np.asarray(q, float), self._kp, self._kd,
                         p.margins.tau_max, f.beta / p.period, f.torque_fraction, p.period, out)
        return out, True
