"""Model mismatch and sensing faults (`faults:`).

Dataclasses only. No `from __future__ import annotations`: Drake's typed YAML loader
reads the field types themselves.
"""

import dataclasses as dc
import math  # noqa: F401 (defaults written with math)
import typing  # noqa: F401


@dc.dataclass
class FaultsConfig:
    """Model mismatch and sensing faults, off by default (erg_drake.station.faults,
    erg_drake.obstacles.sensing)."""

    friction: bool = False
    """Gaz et al.'s joint friction on the plant."""
    friction_scale: float = 1.0
    """Multiplies Gaz et al.'s friction torque (with friction true); >= 0."""
    noise_q: float = 0.0
    """σ of the measured q [rad]."""
    noise_v: float = 0.0
    """σ of the measured q̇ [rad/s]."""
    noise_seed: int = 0
    """Seed of the measurement noise: each draw is a function of (seed, sample index), so a
    run repeats."""
    actuation_delay_steps: int = 0
    """Plant periods between the command and the plant."""
    obstacle_period: float = 0.0
    """[s] between obstacle captures; 0: perfect, instantaneous sensing (no sensor)."""
    obstacle_latency: float = 0.0
    """[s] from capture to delivery."""
    obstacle_noise: float = 0.0
    """σ on sphere centres and cylinder ends [m]."""
    obstacle_accuracy: typing.Optional[float] = None
    """[m] the position error the controllers allow for (sensed primitives grow by it);
    null: 4·obstacle_noise, the 99.9 % radius of that 3-D Gaussian error."""
    obstacle_drop_rate: float = 0.0
    """Probability that a capture is lost."""
    obstacle_freeze_after: typing.Optional[float] = None
    """[s]: no capture after this time."""
    obstacle_seed: int = 0
    """Seed of the obstacle captures' noise and drops, drawn per (seed, capture index)."""
    obstacle_speed_bound: float = 2.0
    """[m/s] old data are inflated by this speed × age (for the ERG in modes ssm and pfl, by
    the faster of it and erg.human_safety.speed), and the braking QP then assumes people
    at least this fast (eq. 4); beyond obstacle_max_age the ERG brakes to rest (its
    failsafe) and the braking QP's obstacles keep growing (it stops along its braking
    capability)."""
    obstacle_max_age: float = 0.2
    """[s] older data count as none; must exceed obstacle_latency + obstacle_period (the
    oldest a delivered capture gets before the next)."""
