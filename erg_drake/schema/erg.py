"""The trajectory-based ERG (`erg:`): Merckaert et al.'s printed parameters, the failsafe, the people.

Dataclasses only. No `from __future__ import annotations`: Drake's typed YAML loader
reads the field types themselves.
"""

import dataclasses as dc
import math  # noqa: F401 (defaults written with math)
import typing  # noqa: F401


@dc.dataclass
class ErgTerms:
    """Which margins enter the dynamic safety margin (Merckaert et al. eqs. 33, 41).

    A term turned off is also left out of the step guard's and the failsafe's checks.
    """

    torque: bool = True
    """Δ^τ, the actuator-torque margin (eq. 34)."""
    joint_range: bool = True
    """Δ^q, the joint-range margin (eq. 35)."""
    joint_speed: bool = True
    """Δ^q̇, the joint-speed margin (eq. 36)."""
    ee_speed: bool = True
    """Δ^ẋe, the EE linear and angular speed margin (eq. 37); Merckaert et al. leaves it out
    in exps. 2-3."""
    wall: bool = True
    """Δ^w, the wall margin (eq. 38); exp. 2 leaves it out (the wall acts through the
    navigation field only)."""
    sphere: bool = True
    """Δ^s, the sphere margin (eq. 39)."""
    cylinder: bool = True
    """Δ^c, the cylinder margin (eq. 40)."""
    terminal_energy: bool = True
    """Δ_V, the terminal-energy margin E_term − V(T) (eq. 41)."""
    human: bool = True
    """The people's reachable sets (erg.human_safety, modes ssm and pfl)."""


@dc.dataclass
class HumanSafetyConfig:
    """What the ERG promises with a person who moves (erg_drake.erg.human_safety)."""

    mode: str = "ssm"
    """"ssm": at rest (speed <= rest_speed) wherever the person's reachable set can touch
    the robot; "pfl": the kinetic energy there within the ISO/TS 15066 limit of the body
    region; "paper": the person frozen over the prediction (Merckaert et al. as printed)."""
    speed: float = 2.0
    """v_h [m/s]: how fast any point of a person moves at most (ISO 13855's arm speed)."""
    rest_speed: float = 0.02
    """[m/s] "at rest" for ssm."""
    kappa: float = 150.0
    """κ of the human term of Δ (its margin is in metres, as the obstacles'; delta_term
    reachable)."""
    delta_term: str = "distance"
    """What the people add to Δ: "distance": their primitives as obstacles (the sphere and
    cylinder terms, grown by the data age only); "reachable": a human term on the reachable
    sets along the prediction (at rest / within energy wherever they reach), which makes
    the robot crawl near a person. Either way the failsafe keeps the mode's promise."""
    speed_margin: float = 0.005
    """[m/s] the failsafe keeps below rest_speed (the 2 ms prediction vs the 1 kHz plant)."""
    energy_margin: float = 0.01
    """[J] the failsafe keeps below each energy limit (pfl)."""


@dc.dataclass
class FailsafeConfig:
    """The step guard's failsafe (erg_drake.erg.failsafe): the new q_v held one period, then
    braking to rest."""

    beta: float = 0.8
    """The fraction of every mode's velocity the braking takes per ERG period."""
    torque_fraction: float = 0.9
    """Of each torque limit, what the braking may use beside gravity (the failsafe's check
    keeps the guard's torque margin on top)."""
    horizon: float = 0.6
    """[s] within which the failsafe must come to rest (else the candidate is refused)."""
    rest_displacement: float = 0.0005
    """[m] how far any body point may still move once at rest: sets E_rest."""
    braking: bool = True
    """true: after the period the failsafe brakes (the governor steps q_v along the braking
    setpoint every period, and executes that when nothing passes); false: it holds the new
    q_v for ever (verified to come to rest within `horizon`) — what a robot that keeps the
    last command does when the governor falls silent (drake-franka-driver's position mode;
    lcm.control_mode position needs it)."""
    hold_horizon: float = 1.0
    """[s] `horizon` of a failsafe that holds (braking false): within it the held PD+g must
    reach an energy below which every margin holds for ever (the terminal certificate);
    it is rolled out in pieces and ends as soon as it does."""
    hold_budget: float = 1.0
    """[s] of held prediction the step guard may roll out per tick over all its candidates
    (braking false). Once spent, the tick keeps q_v: the hold the last tick verified, which
    the robot executes anyway. It keeps one tick's compute bounded (a candidate that does
    not settle within hold_horizon costs the whole horizon)."""


@dc.dataclass
class Envelope:
    """How far the measured state may be from what the last tick's verified failsafe
    predicted for it; beyond, the governor brakes within the torque limits instead of
    stepping from a state no failsafe covered (a collision, a push, a model that is wrong)."""

    q: float = 0.05
    """[rad] on any joint."""
    v: float = 0.5
    """[rad/s] on any joint."""


@dc.dataclass
class GuardMargins:
    """How far inside each limit the step guard keeps its prediction (not Δ itself).

    The prediction runs at 2 ms and applies q_v at once; the 1 kHz plant applies it one
    period later. On 1,000 random cases a guard with zero margins let 0.1-3 mm/mrad and
    2e-4 rad/s slip past the joint range, walls, cylinders and EE speed.
    """

    torque: float = 0.5
    """[N·m]"""
    joint_range: float = 0.005
    """[rad]"""
    joint_speed: float = 0.02
    """[rad/s]"""
    ee_speed: float = 0.01
    """[m/s] and [rad/s]"""
    obstacle: float = 0.003
    """[m]: walls, spheres and cylinders."""


@dc.dataclass
class ErgConfig:
    """Trajectory-based ERG (Merckaert et al. §IV-B); the defaults are the paper's printed values."""

    period: float = 0.01
    """T_s [s]: q_v ← q_v + T_s ρ Δ every period (eq. 12)."""
    kappa_scale: float = 0.1
    """Multiplies every κ. The authors' code advanced q_v by ρΔ·1 ms once per 10 ms tick, so
    the printed κ assume q̇_v = ρΔ/10: 0.1 reproduces the paper's behaviour; 1.0 takes ten
    times its steps: the guard then halves and brakes between them, and its margins for the
    2 ms prediction against the 1 kHz plant are measured at 0.1, not proven — at 1.0 a
    review found joint speed 1.004–1.009 × q̇_max for 1 ms after large steps
    (hrc_pick_place_close)."""
    eta: float = 0.05
    """η of the attraction field (eq. 14) [rad]."""
    prediction_dt: float = 0.002
    """Step of the DSM rollout (eqs. 31-32) [s]."""
    prediction_steps: int = 100
    """Samples of the rollout: T = 100 × 2 ms = 0.2 s."""
    e_term: float = 12.0
    """E_term of the terminal energy term (eq. 41) [J]."""
    kappa_tau: float = 9.0
    """κ^τ: gain on the torque margin Δ^τ in Δ (eqs. 33-34) [rad/s per N·m]."""
    delta_q: float = 0.1
    """δ_q: the joint-range field is 1 at δ_q from a limit (eqs. 16-17) [rad]."""
    zeta_q: float = 0.15
    """ζ_q: influence margin of the joint-range field [rad]."""
    kappa_q: float = 115.0
    """κ^q: gain on the joint-range margin Δ^q (eqs. 33, 35) [rad/s per rad]."""
    kappa_qd: float = 70.0
    """κ^q̇: gain on the joint-speed margin Δ^q̇ (eqs. 33, 36) [rad/s per rad/s]."""
    kappa_ee: float = 70.0
    """κ^ẋe: gain on the EE speed margin Δ^ẋe (eqs. 33, 37) [rad/s per m/s, or per rad/s]."""
    kappa_e: float = 7.5
    """κ^E_term: gain on the terminal-energy margin E_term − V(T) (eq. 41) [rad/s per J]."""
    eta_w: float = 1e-3
    """η^w: smoothing of the wall repulsion's joint-space direction J†v / max(‖J†v‖, η^w),
    v the wall's unit normal reversed (eq. 20) [rad/m]."""
    delta_w: float = 0.01
    """δ^w: static safety margin; a wall repels with amplitude 1 at this clearance (eq. 21)
    [m]."""
    zeta_w: float = 0.25
    """ζ^w: influence margin; a wall farther than this does not repel (eq. 21) [m]
    (exp. 4: 0.10)."""
    kappa_w: float = 100.0
    """κ^w: gain on the wall margin Δ^w (eqs. 33, 38) [rad/s per m] (exp. 4: 150)."""
    eta_s: float = 1e-3
    """η^s: smoothing of the sphere repulsion's direction J†v / max(‖J†v‖, η^s), v from the
    centre to the closest point (eq. 24) [rad]."""
    delta_s: float = 0.01
    """δ^s: static safety margin; a sphere repels with amplitude 1 at this clearance
    (eq. 25) [m]."""
    zeta_s: float = 0.40
    """ζ^s: influence margin; a sphere farther than this does not repel (eq. 25) [m]."""
    kappa_s: float = 150.0
    """κ^s: gain on the sphere margin Δ^s (eqs. 33, 39) [rad/s per m]."""
    eta_c: float = 1e-3
    """η^c: smoothing of the cylinder repulsion's direction J†v / max(‖J†v‖, η^c), v between
    the closest points (eq. 28) [rad]."""
    delta_c: float = 0.01
    """δ^c: static safety margin; a cylinder repels with amplitude 1 at this clearance
    (eq. 29) [m]."""
    zeta_c: float = 0.40
    """ζ^c: influence margin; a cylinder farther than this does not repel (eq. 29) [m]."""
    kappa_c: float = 150.0
    """κ^c: gain on the cylinder margin Δ^c (eqs. 33, 40) [rad/s per m]."""
    terms: ErgTerms = dc.field(default_factory=ErgTerms)
    dsm_static_margins: bool = False
    """Robustness to model mismatch (off, as in the paper, whose δ act in the NF only): the
    DSM enforces the joint range shrunk by δ_q and the obstacles grown by δ_w, δ_s, δ_c."""
    dsm_tightening: float = 0.0
    """Fraction by which the DSM tightens the torque, joint-speed and EE-speed limits."""
    payload_hypotheses: list[str] = dc.field(default_factory=list)
    """Payloads the plant may carry besides the controller's model (names as in
    robot.payload): Δ is the smallest over the model and a rollout of each, with the
    controller's gravity compensation. Each costs a rollout."""
    verify_uncertainty: bool = False
    """Also roll out the uncertainty set's tool vertices (robot.uncertainty, its defaults if
    null: the model with the heaviest and the lightest unknown tool at its point) as plant
    hypotheses, like payload_hypotheses: vertices, not a proof for the set between them
    (analysis/uncertainty.md). Each costs a rollout."""
    step_guard: bool = True
    """Accept a step of q_v only if it passes the guard (halving the step up to
    max_step_halvings times, then trying to hold q_v)."""
    guard: str = "failsafe"
    """"failsafe": the new q_v held one period, then braking to rest, keeps every margin
    (erg_drake.erg.failsafe; if nothing passes, the governor brakes): a guarantee for all
    time on the exact model. "hold": the new q_v held over T plus guard_extension_steps
    (a longer look, not a proof; if nothing passes, q_v is held)."""
    max_step_halvings: int = 4
    """How often the step guard halves a refused step before it tries no step at all. guard
    "failsafe": if none passes (and the state is already inside a guard threshold), the same
    candidates against that threshold relaxed to its current value, then the governor
    brakes (or, failsafe.braking false, holds q_v); guard "hold": q_v is held."""
    guard_extension_steps: int = 200
    """guard "hold": the margins are also checked this many prediction steps beyond T (0.4 s
    more), because {V <= e_term} need not be constraint-admissible. 0: only the horizon T."""
    failsafe: FailsafeConfig = dc.field(default_factory=FailsafeConfig)
    guard_margins: GuardMargins = dc.field(default_factory=GuardMargins)
    human_safety: HumanSafetyConfig = dc.field(default_factory=HumanSafetyConfig)
    envelope: typing.Optional[Envelope] = dc.field(default_factory=Envelope)
    """The measured state's envelope around the last tick's prediction (guard failsafe);
    null: not checked."""
