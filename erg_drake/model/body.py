"""The robot's body as the controllers see it: capsules fixed in link frames.

A `Body` is a set of points fixed in link frames (frame name + offset in that frame) and
capsules between pairs of them: capsule k joins points a[k] and b[k] with radius r[k] (a
sphere when both are the same point). Two bodies ship:

- `franka` (the default): capsules fitted to Franka's own collision hulls of every link and
  of the payload variant (models/fit_body.py writes them into models/panda_parameters.yaml):
  the union contains every hull vertex with >= 1 mm to spare (tests/test_body.py).
- `paper`: Merckaert et al.'s chain of segments between the joint origins p_1 ... p_8 (the flange),
  with one radius per segment (0 in the paper's experiments). Joints 1/2 and 5/6 share an
  origin, so two of its segments are points.

Every geometric term of the ERG (walls, spheres, cylinders; the navigation field and the
DSM) and the braking QP's capsule separation work on a Body; the paper's formulas are the
special case of the `paper` body.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from erg_drake.model.robot import NO_PAYLOAD, model_parameters

BODIES = ("franka", "paper")


@dataclass(frozen=True)
class Body:
    """Capsules between points fixed in link frames.

    point_frames (P,): the frame of each point; point_offsets (P, 3): its position in that
    frame [m]; capsule_a, capsule_b (C,): the end points of each capsule (indices into the
    points); radii (C,) [m]; names (C,): the body region of each capsule (link3, hand, ...).
    """

    point_frames: tuple[str, ...]
    point_offsets: np.ndarray
    capsule_a: np.ndarray
    capsule_b: np.ndarray
    radii: np.ndarray
    names: tuple[str, ...]

    def __post_init__(self):
        offsets = np.array(self.point_offsets, float).reshape(-1, 3)
        a = np.array(self.capsule_a, dtype=np.int64).reshape(-1)
        b = np.array(self.capsule_b, dtype=np.int64).reshape(-1)
        radii = np.array(self.radii, float).reshape(-1)
        if len(offsets) != len(self.point_frames):
            raise ValueError(f"{len(self.point_frames)} point frames, {len(offsets)} offsets")
        if not (len(a) == len(b) == len(radii) == len(self.names)):
            raise ValueError("capsule_a, capsule_b, radii and names need one entry per capsule")
        if len(a) and (min(a.min(), b.min()) < 0 or max(a.max(), b.max()) >= len(offsets)):
            raise ValueError("a capsule end point index is out of range")
        if np.any(radii < 0) or not np.all(np.isfinite(radii)):
            raise ValueError(f"radii must be finite and >= 0, got {radii.tolist()}")
        for name, value in (("point_offsets", offsets), ("capsule_a", a), ("capsule_b", b),
                            ("radii", radii)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "point_frames", tuple(self.point_frames))
        object.__setattr__(self, "names", tuple(self.names))

    @property
    def num_capsules(self) -> int:
        return len(self.radii)

    @functools.cached_property
    def point_radii(self) -> np.ndarray:
        """Per point, the largest radius of the capsules that end there [m] (walls use it:
        the farthest point of a capsule beyond a plane is at one of its end points)."""
        r = np.zeros(len(self.point_frames))
        np.maximum.at(r, self.capsule_a, self.radii)
        np.maximum.at(r, self.capsule_b, self.radii)
        r.setflags(write=False)
        return r

    def capsule_ends(self, points):
        """The end points (A, B) of every capsule, (..., C, 3) each, from points (..., P, 3)."""
        points = np.asarray(points)
        return points[..., self.capsule_a, :], points[..., self.capsule_b, :]


def paper_body(radii=None) -> Body:
    """Merckaert et al.'s chain: segments between consecutive frame origins of the data file, with
    its radii (models/panda_parameters.yaml `segments`) or the given ones."""
    data = model_parameters()["segments"]
    frames = tuple(data["frames"])
    radii = np.array(data["radii"] if radii is None else radii, float)
    if radii.shape != (len(frames) - 1,):
        raise ValueError(f"the paper body needs {len(frames) - 1} radii, got {radii.size}")
    n = len(frames) - 1
    return Body(point_frames=frames, point_offsets=np.zeros((len(frames), 3)),
                capsule_a=np.arange(n), capsule_b=np.arange(1, n + 1), radii=radii,
                names=tuple(f"segment{i + 1}" for i in range(n)))


def _capsules_body(entries) -> Body:
    frames, offsets, a, b, radii, names = [], [], [], [], [], []
    for entry in entries:
        for key in ("p0", "p1"):
            frames.append(entry["frame"])
            offsets.append(entry[key])
        a.append(len(frames) - 2)
        b.append(len(frames) - 1)
        radii.append(entry["radius"])
        names.append(entry["name"])
    return Body(point_frames=tuple(frames), point_offsets=np.array(offsets, float),
                capsule_a=np.array(a), capsule_b=np.array(b), radii=np.array(radii, float),
                names=tuple(names))


@functools.cache
def franka_body(payload: str = NO_PAYLOAD) -> Body:
    """The capsules fitted to Franka's hulls of every link and of `payload`'s variant."""
    data = model_parameters()["body"]
    entries = list(data["arm"])
    if payload != NO_PAYLOAD:
        if payload not in data["payloads"]:
            raise ValueError(f"no fitted body for payload {payload!r} "
                             f"(known: {', '.join(data['payloads'])})")
        entries += list(data["payloads"][payload])
    return _capsules_body(entries)


def make_body(kind: str, *, payload: str = NO_PAYLOAD, segment_radii=None) -> Body:
    """`franka` (with the payload's capsules) or `paper` (with segment_radii)."""
    if kind == "franka":
        return franka_body(payload)
    if kind == "paper":
        return paper_body(segment_radii)
    raise ValueError(f"unknown body {kind!r} (known: {', '.join(BODIES)})")


FIXED_FRAMES = frozenset({"panda_link0"})
"""Frames welded to the world: the base stands on what it is mounted on (a table under the
robot touches it by design), and no command changes its clearance to anything."""


def moving_part(body: Body) -> Body:
    """`body` without the capsules fixed to the world (both ends in FIXED_FRAMES)."""
    keep = [k for k in range(body.num_capsules)
            if not (body.point_frames[body.capsule_a[k]] in FIXED_FRAMES
                    and body.point_frames[body.capsule_b[k]] in FIXED_FRAMES)]
    used = sorted({int(body.capsule_a[k]) for k in keep} | {int(body.capsule_b[k]) for k in keep})
    index = {old: new for new, old in enumerate(used)}
    return Body(point_frames=tuple(body.point_frames[i] for i in used),
                point_offsets=np.asarray(body.point_offsets)[used],
                capsule_a=np.array([index[int(body.capsule_a[k])] for k in keep], int),
                capsule_b=np.array([index[int(body.capsule_b[k])] for k in keep], int),
                radii=np.asarray(body.radii)[keep], names=tuple(body.names[k] for k in keep))


def robot_body(robot) -> Body:
    """The body a controller keeps off obstacles, from a scenario's `robot:` block
    (erg_drake.schema.RobotConfig): its `body` kind, with the capsules of the
    payload the controller models (`controller_payload`, else `payload`) or the paper
    chain's `segment_radii`; the moving part only (`moving_part`: the fixed base's
    clearance is the mounting's, not the controller's)."""
    payload = robot.payload if robot.controller_payload is None else robot.controller_payload
    return moving_part(make_body(robot.body, payload=payload, segment_radii=robot.segment_radii))
