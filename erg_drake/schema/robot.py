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
