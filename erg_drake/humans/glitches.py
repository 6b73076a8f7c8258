"""Tracking glitches as gaps: samples that would move a marker faster than a person can.

A motion-capture segment or marker sometimes jumps for a frame or a few (a label swapped
to a neighbouring marker, a segment fit flipping) and comes back. Replayed as it is, such a
jump moves the human obstacle by tens of centimetres in 10 ms; as a gap it is held and,
when long, grown into the conservative obstacle (`erg_drake.humans.model`), which is what
a measurement that cannot be trusted should become.

The rule
--------
For each marker, walking forward in time, a valid sample p(t) is accepted when

    |p(t) − p(t_a)| / (t − t_a) <= max_speed

where (t_a, p(t_a)) is the marker's last *accepted* sample; otherwise it becomes a gap and
the anchor stays. The deciding speed is thus the mean speed over the whole time since the
last sample that was trusted, not the frame-to-frame speed: measured from a true sample, a
limb whose speed never exceeds max_speed never fails the test (a mean over an interval is
at most the peak), so real motion is not cut, while the frames after a spike are compared
with the last good sample, not with the spike, so a one-frame jump costs one frame. The
same mean is the re-acquisition rule: after a gap (in the input or made here) a marker
that reappears somewhere else is accepted as soon as the elapsed time makes the move
plausible, i.e. after |jump| / max_speed. Consequences: a wrong position that persists
longer than |jump| / max_speed is accepted (and its end is then cut as long again), and so
is the first valid sample of a marker (there is nothing to compare it with; were it a
glitch, the true samples after it would be cut for |jump| / max_speed). Between
consecutive accepted samples the speed is at most max_speed, by construction.

The bound
---------
DEFAULT_GLITCH_SPEED = 3.0 m/s. A human hand peaks around 2–3 m/s in tasks like these;
ISO 13855's hand/arm approach speed K = 2.0 m/s (`ISO13855_ARM_SPEED`) is a design value
for safety distances, not a peak, and would cut real motion. In the 22 hrc trials
(the data set of diagrams/data/humans/README.md, `hrc/`; `analysis/hrc_peak_speeds.py DIR`
prints the per-segment table)
the 10 trials without a frame-to-frame speed above 3 m/s peak at 0.4–1.9 m/s, and the
fastest hand anywhere is at 2.3 m/s (PickPlaceCloseHuman_3, left hand). The other 12 peak
at 3.4–25 m/s, and every speed above 3 m/s there is a jump the segment does not keep (over
the 0.2 s around it, it moves at 2.0 m/s at most on average): 3.4–4.1 m/s in
CollaborativeLifting_0/_1/_3/_7/_10, CollaborativeStacking_0 and ObjectInspection_3,
6–25 m/s in CollaborativeHammering_1 and HumanRobotHandover_0/_2, above 10 m/s in
PickPlaceCloseHuman_1 and _3. 3.0 m/s keeps a 30 % margin over the fastest real motion and
cuts all of those (1–56 samples per trial, none in the 10 clean ones). Jitter below the
bound stays: after the cut a hip still moves at 2.8 m/s for a frame in
CollaborativeLifting_3; a bound per body part would be tighter.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np

from erg_drake.errors import InputError
from erg_drake.humans.recorded import MarkerData

DEFAULT_GLITCH_SPEED = 3.0  # [m/s] (module docstring)


def peak_speeds(data: MarkerData) -> np.ndarray:
    """(M,) [m/s] each marker's largest speed between consecutive valid samples (over the
    elapsed time, across gaps); 0 for a marker with fewer than two valid samples."""
    peaks = np.zeros(len(data.names))
    for m in range(len(data.names)):
        valid = data.valid[:, m]
        if valid.sum() > 1:
            p, t = data.positions[valid, m], data.times[valid]
            peaks[m] = np.max(np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(t))
    return peaks


@dc.dataclass(frozen=True)
class GlitchReport:
    """What `glitches_as_gaps` removed.

    max_speed: the bound [m/s]. names: the markers. removed: (N, M) bool, valid in the
    input and a gap in the output. peak_speed_in, peak_speed_out: (M,) [m/s] `peak_speeds`
    before and after (after: at most max_speed).
    """

    max_speed: float
    names: tuple[str, ...]
    removed: np.ndarray
    peak_speed_in: np.ndarray
    peak_speed_out: np.ndarray

    def __post_init__(self):
        for array in (self.removed, self.peak_speed_in, self.peak_speed_out):
            array.setflags(write=False)

    @property
    def counts(self) -> dict[str, int]:
        """Marker → number of samples made gaps."""
        return {name: int(n) for name, n in zip(self.names, self.removed.sum(axis=0))}

    @property
    def total(self) -> int:
        return int(self.removed.sum())


def glitches_as_gaps(data: MarkerData,
                     max_speed: float = DEFAULT_GLITCH_SPEED) -> tuple[MarkerData, GlitchReport]:
    """The markers with every sample that implies more than `max_speed` [m/s] from the
    marker's last accepted sample made a gap (module docstring), and what was removed."""
    if isinstance(max_speed, bool) or not isinstance(max_speed, (int, float)) \
            or not (math.isfinite(max_speed) and max_speed > 0):
        raise InputError(data.source, "max_speed", f"expected a speed > 0 [m/s], got {max_speed!r}")
    valid = data.valid.copy()
    times, positions = data.times, data.positions
    for m in range(len(data.names)):
        anchor = -1
        for j in np.flatnonzero(valid[:, m]):
            if anchor >= 0:
                distance = math.dist(positions[j, m], positions[anchor, m])
                if distance > max_speed * (times[j] - times[anchor]):
                    valid[j, m] = False
                    continue
            anchor = j
    cleaned = MarkerData(times=times, names=data.names, positions=positions, valid=valid,
                         source=data.source)
    report = GlitchReport(max_speed=float(max_speed), names=data.names, removed=data.valid & ~valid,
                          peak_speed_in=peak_speeds(data), peak_speed_out=peak_speeds(cleaned))
    return cleaned, report
