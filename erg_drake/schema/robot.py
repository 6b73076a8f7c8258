"""The scenario's robot and its PD+g gains (`robot:`, `controller:`).

Dataclasses only. No `from __future__ import annotations`: Drake's typed YAML loader
reads the field types themselves.
"""

import dataclasses as dc
import math  # noqa: F401 (defaults written with math)
import typing  # noqa: F401


PAPER_Q0 = [0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4]
"""Merckaert et al. §V-C: the initial configuration of every experiment [rad]."""


@dc.dataclass
class UncertaintyConfig:
    """A stated model uncertainty: the plants a lab with a Franka Hand and an unknown tool
    of up to 1 kg would expect (robot.uncertainty). The random-plant study draws its
    plants from it (sweep kind uncertain_static, and 2× beyond it to show where the
    promises stop); the governor's failsafe is verified on the controller's model alone
    (no tube over this set yet: analysis/robustness.md)."""

    extra_mass_kg: list[float] = dc.field(default_factory=lambda: [0.0, 1.0])
    """[kg] the plant's unknown tool (robot.tool_kg): a point mass in this interval."""
    extra_mass_centre: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.1])
    """[m] in the flange frame: where the tool sits (between the hand's fingers, 0.1 m
    down the flange axis)."""
    extra_mass_radius: float = 0.05
    """[m] the tool's centre of mass anywhere within this of extra_mass_centre."""
    link_mass_error: float = 0.05
    """Each link's mass and inertia within this relative error (robot.link_mass_scale in
    [1 − ε, 1 + ε]): the spread of Gaz et al.'s identified parameters over their feasible
    set is of this order."""
    friction_scale: float = 1.5
    """Joint friction up to this × Gaz et al.'s identified model (faults.friction_scale in
    [0, this]): friction changes with temperature and wear."""
    actuation_delay_steps: int = 1
    """Plant periods of actuation delay, up to (faults.actuation_delay_steps)."""
    noise_q: float = 0.001
    """σ of the measured q up to this [rad] (faults.noise_q)."""
    noise_v: float = 0.01
    """σ of the measured q̇ up to this [rad/s] (faults.noise_v)."""


@dc.dataclass
class RobotConfig:
    """The simulated Panda and the controller's model of it."""

    payload: str = "flange_mass_2p5kg"
    """Payload variant welded to the flange (models/payloads/*.urdf, or "none")."""
    payload_kg: typing.Optional[float] = None
    """Overrides the variant's mass [kg] (its inertia scales with it)."""
    controller_payload: typing.Optional[str] = None
    """The controller's model of the payload; null: the simulated one."""
    controller_payload_kg: typing.Optional[float] = None
    """The controller model's payload mass [kg]; null: the variant's (or payload_kg)."""
    initial_q: list[float] = dc.field(default_factory=lambda: list(PAPER_Q0))
    """Initial joint configuration [rad] (Merckaert et al.'s q0)."""
    body: str = "franka"
    """The body the controller keeps off obstacles: "franka" (capsules that contain every
    vertex of Franka's collision hulls and of the payload) or "paper" (Merckaert et al.'s chain of
    segments between joint origins, with segment_radii)."""
    segment_radii: typing.Optional[list[float]] = None
    """With body "paper": the radius of each of its 7 segments [m]; null: the data file's
    radii; zeros: the paper's experiments."""
    position_limits: bool = False
    """Joint position limits in the simulated plant: off, so that a violation shows in the
    log instead of hiding behind a hard stop (SAP) or a spring (TAMSI)."""
    tool_kg: float = 0.0
    """The simulated plant only: a point mass the controller does not know, welded to the
    flange at tool_at [kg] (a model-mismatch study draws it)."""
    tool_at: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.1])
    """Where tool_kg sits, in the flange frame [m] (default: between the Franka Hand's
    fingers)."""
    link_mass_scale: typing.Optional[list[float]] = None
    """The simulated plant only: multiplies link k's mass and rotational inertia (7 factors,
    k = 1..7); null: the model's."""
    uncertainty: typing.Optional[UncertaintyConfig] = None
    """The stated model uncertainty (UncertaintyConfig); null: its defaults where a study
    draws plants."""
    reflex: bool = False
    """A Franka-like reflex: stop the run (exit 3, log kept) when the commanded torque, a
    joint speed or the EE speed exceeds its hardware limit."""


@dc.dataclass
class ControllerConfig:
    """Which controller drives the arm, and the gains of its PD+g control layer."""

    type: str = "pd"
    """"pd" (PD+g alone), "erg" (ERG + PD+g, Merckaert et al.) or "braking_qp" (Joseph et al.)."""
    kp: list[float] = dc.field(
        default_factory=lambda: [120.0, 120.0, 120.0, 100.0, 50.0, 45.0, 15.0])
    """PD+g stiffness K_P (Merckaert et al. §V-B, eq. 9) [N·m/rad]."""
    kd: list[float] = dc.field(default_factory=lambda: [8.0, 8.0, 8.0, 5.0, 2.0, 2.0, 1.0])
    """PD+g damping K_D [N·m·s/rad]."""
