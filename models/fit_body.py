"""Fits capsules to Franka's collision hulls: the `body` block of panda_parameters.yaml.

    python models/fit_body.py

1. Converts every binary STL in models/hulls/ (Franka's convex collision hulls, see
   models/hulls/README.md) into an OBJ next to it: unique vertices in order of first
   appearance, the STL's triangles (outward, counter-clockwise), metres, in the mesh's own
   frame. The URDF visuals use the OBJ files; the fit and tests/test_body.py read them.
2. Fits capsules fixed in link frames that contain every region of the robot: link0 ...
   link7 (each hull in its own frame panda_linkN) and the payload variants, in panda_link8:
   `flange_mass_2p5kg` (its cylinder, as the prism on its rims, 64 points each) and
   `franka_hand_0p7kg` (the hand hull, and each finger's hull swept from closed to fully
   open: the convex hull of the finger at both extreme positions).
3. Rewrites the block of models/panda_parameters.yaml between the lines BEGIN_MARKER and
   END_MARKER (appended the first time), leaving every other line as it is.
4. Prints a fit report.

What is contained. A region is a union of convex parts (one hull for a link; the hand and
two finger sweeps for the hand). Its capsules must contain every part as a solid, not only
its vertices: a capsule is convex, so it contains a convex part when it contains the part's
vertices, but a union of two capsules can hold all of a hull's vertices and still miss the
hull between them. So every capsule covers whole convex pieces: a part, or one side of a
part cut by a plane (the cut adds the points where the hull's edges cross the plane). Every
vertex of a piece lies at least CLEARANCE (1 mm) inside the piece's capsule, so the solid
piece lies 1 mm inside (the capsule shrunk by 1 mm is convex too).

Method. A capsule (p0, p1, r) holds a point v with slack r - dist(v, [p0, p1]); its volume
is pi r^2 L + 4/3 pi r^3, L = |p1 - p0| (a sphere when p0 = p1).

- One capsule: minimise the volume over (p0, p1, r) with SLSQP, one smooth constraint per
  point, (r - CLEARANCE)^2 >= dist^2 (the squared distance to a segment is continuously
  differentiable in p0, p1: its gradient is that at the nearest point). Starts: the
  principal axes and the frame axes of the points (a segment along the axis, shortened at
  each end by the cloud's half width), and the smallest enclosing sphere; the best wins.
- One more capsule: every group of pieces (the points of one capsule) may be split in two,
  either by its parts (every way of sharing them out) or by a plane that cuts its pieces.
  The plane is searched over the group's principal and frame axes at tenths of its extent
  (each side scored by one SLSQP run from its major axis), then refined by a pattern
  search over its normal's two angles and its offset (steps halved down to 1e-4 rad). The
  split that leaves the least total volume wins. It is kept only when it cuts the region's
  volume by at least MIN_VOLUME_CUT (20 %), up to two capsules for a link or the flange
  mass and three for the hand. The search is local: it finds good splits, not provably
  optimal ones.
- Output: end points rounded to 1 um (the YAML's precision), then each radius recomputed
  for its pieces and rounded up to 1 um, so the numbers as written keep >= 1 mm. A
  capsule's `margin` is the smallest slack over the region's hull vertices that lie deepest
  in that capsule (of all the region's capsules); it is the same at every configuration, as
  the vertices and capsules of a region are fixed in one frame.

Everything is deterministic (fixed starts and search grids, no random numbers), and choices
between candidates within 1e-9 of each other go to the first, so last-bit differences
(BLAS threads, another machine) do not steer the search: a second run writes the same
files.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

# The fit solves a few thousand tiny SLSQP problems; OpenBLAS threads only add overhead to
# them (ten times the run time on a busy machine). This takes effect if scipy has not
# loaded its BLAS yet.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
from scipy.optimize import minimize
from scipy.spatial import ConvexHull, QhullError

HERE = Path(__file__).resolve().parent
HULLS = HERE / "hulls"
PARAMETERS = HERE / "panda_parameters.yaml"

CLEARANCE = 0.001        # [m] every vertex at least this far inside its capsule
MIN_VOLUME_CUT = 0.20    # one more capsule only if it cuts the region's volume by this
PLANE_FRACTIONS = np.arange(1, 10) / 10   # cutting planes searched, fractions of the extent
PLANE_POLISH_EVALUATIONS = 150            # pattern-search budget for the best cutting plane

# Franka hand (franka_description, as in models/generate_panda_urdf.py): the hand frame is
# panda_link8 turned by -pi/4 about z; each finger frame sits at z = FINGER_Z in the hand
# frame and slides along +y (left) or -y (right) by d in [0, FINGER_TRAVEL]; the right
# finger's mesh is turned by pi about z.
HAND_YAW = -math.pi / 4
FINGER_Z = 0.0584
FINGER_TRAVEL = 0.04
# The flange-mass payload (PAYLOADS in models/generate_panda_urdf.py): a solid cylinder of
# radius 0.04 m from z = 0 to z = 0.06 m in panda_link8, its rims sampled at RIM_POINTS.
FLANGE_MASS_RADIUS = 0.04
FLANGE_MASS_LENGTH = 0.06
RIM_POINTS = 64

BEGIN_MARKER = "# BEGIN body (generated by models/fit_body.py; do not edit)"
END_MARKER = "# END body"
BLOCK_HEADER = """\
# Capsules fixed in link frames that contain Franka's collision hulls (models/hulls/), every
# hull as a solid, with >= 1 mm to spare: p0, p1 [m] in `frame`, radius [m]; margin [m] is
# the smallest radius - distance over the hull vertices the capsule covers (deepest in it).
"""

ARM_LINKS = [f"link{i}" for i in range(8)]
FLANGE_FRAME = "panda_link8"


# ---------------------------------------------------------------------------------------
# Meshes: STL -> OBJ

def read_stl(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (unique, order of first appearance; float32 as stored) and triangles."""
    data = path.read_bytes()
    (count,) = np.frombuffer(data, "<u4", 1, 80)
    if len(data) != 84 + 50 * count:
        raise ValueError(f"{path} is not a binary STL ({len(data)} bytes, {count} triangles)")
    record = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attr", "<u2")])
    corners = np.frombuffer(data, record, count, 84)["vertices"].reshape(-1, 3)
    index: dict[tuple[float, float, float], int] = {}
    faces = [index.setdefault(tuple(map(float, c)), len(index)) for c in corners]
    vertices = np.array(list(index), dtype=np.float32).reshape(-1, 3)
    return vertices, np.array(faces, dtype=np.int64).reshape(-1, 3)


def obj_text(name: str, vertices: np.ndarray, faces: np.ndarray) -> str:
    lines = [
        f"# {name}.obj: Franka's collision hull {name}.stl (franka_description, Apache-2.0,",
        "# see LICENSE), converted by models/fit_body.py. Metres, in the mesh's own frame.",
        f"# {len(vertices)} vertices, {len(faces)} triangles.",
    ]
    lines += ["v " + " ".join(f"{float(x):.9g}" for x in v) for v in vertices]
    lines += ["f " + " ".join(str(int(i) + 1) for i in f) for f in faces]
    return "\n".join(lines) + "\n"


def obj_files() -> dict[Path, str]:
    """The OBJ file of every STL in models/hulls/ (path -> text)."""
    return {stl.with_suffix(".obj"): obj_text(stl.stem, *read_stl(stl))
            for stl in sorted(HULLS.glob("*.stl"))}


def parse_obj(text: str) -> np.ndarray:
    """The vertices (n, 3) of an OBJ text [m]."""
    return np.array([[float(x) for x in line.split()[1:4]]
                     for line in text.splitlines() if line.startswith("v ")])


# ---------------------------------------------------------------------------------------
# Regions: the points every region's capsules must contain, in the region's frame

def rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def hand_parts(hand: np.ndarray, finger: np.ndarray) -> tuple[np.ndarray, ...]:
    """The hand hull and each finger swept from closed to fully open, in panda_link8: the
    vertices of each finger at both extreme openings (their convex hull is the sweep)."""
    to_flange = rot_z(HAND_YAW)
    left = np.vstack([finger + [0.0, d, FINGER_Z] for d in (0.0, FINGER_TRAVEL)])
    right = np.vstack([finger @ rot_z(math.pi).T + [0.0, -d, FINGER_Z]
                       for d in (0.0, FINGER_TRAVEL)])
    return tuple(part @ to_flange.T for part in (hand, left, right))


def cylinder_rim_points(radius: float, length: float, count: int = RIM_POINTS) -> np.ndarray:
    """`count` points on each rim of a cylinder along z from 0 to `length`."""
    angle = 2 * np.pi * np.arange(count) / count
    circle = np.column_stack([radius * np.cos(angle), radius * np.sin(angle), np.zeros(count)])
    return np.vstack([circle, circle + [0.0, 0.0, length]])


@dataclass(frozen=True)
class Region:
    """A rigid part of the robot: convex parts its capsules must contain, in `frame`."""

    name: str                       # link3, flange_mass_2p5kg, franka_hand_0p7kg
    frame: str
    parts: tuple[np.ndarray, ...]   # vertices (n, 3) of each convex part [m]
    max_capsules: int
    capsule_name: str               # of a single capsule
    part_names: tuple[str, ...]     # of its capsules, in order, when it has several

    @property
    def points(self) -> np.ndarray:
        """Every vertex of the region (the parts' vertices)."""
        return np.vstack(self.parts)

    def capsule_names(self, count: int) -> tuple[str, ...]:
        return (self.capsule_name,) if count == 1 else self.part_names[:count]


def regions(meshes: dict[str, np.ndarray]) -> list[Region]:
    """The arm links and the payload variants, from the hull vertices read from the OBJs."""
    out = [Region(name, f"panda_{name}", (meshes[name],), 2, name, (f"{name}a", f"{name}b"))
           for name in ARM_LINKS]
    out.append(Region("flange_mass_2p5kg", FLANGE_FRAME,
                      (cylinder_rim_points(FLANGE_MASS_RADIUS, FLANGE_MASS_LENGTH),), 2,
                      "payload", ("payload_a", "payload_b")))
    out.append(Region("franka_hand_0p7kg", FLANGE_FRAME,
                      hand_parts(meshes["hand"], meshes["finger"]), 3,
                      "hand", ("hand", "fingers", "fingertips")))
    return out


def hull_meshes() -> dict[str, np.ndarray]:
    return {path.stem: parse_obj(text) for path, text in obj_files().items()}


# ---------------------------------------------------------------------------------------
# Capsule geometry

@dataclass(frozen=True)
class Capsule:
    p0: np.ndarray
    p1: np.ndarray
    radius: float

    @property
    def volume(self) -> float:
        return capsule_volume(self.radius, float(np.linalg.norm(self.p1 - self.p0)))


def capsule_volume(radius: float, length: float) -> float:
    return math.pi * radius**2 * length + 4 / 3 * math.pi * radius**3


def segment_offsets(points: np.ndarray, p0: np.ndarray, p1: np.ndarray):
    """Per point, the vector from its nearest point on [p0, p1] and that point's parameter."""
    u = p1 - p0
    uu = float(u @ u)
    t = np.clip((points - p0) @ u / uu, 0.0, 1.0) if uu > 0 else np.zeros(len(points))
    return points - (p0 + t[:, None] * u), t


def segment_distances(points: np.ndarray, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    w, _ = segment_offsets(points, p0, p1)
    return np.sqrt(np.einsum("ij,ij->i", w, w))


def covering_capsule(points, p0, p1) -> Capsule:
    """The segment [p0, p1] with the least radius that covers `points` with CLEARANCE."""
    return Capsule(p0, p1, float(segment_distances(points, p0, p1).max()) + CLEARANCE)


# ---------------------------------------------------------------------------------------
# Deterministic choices: results computed in different processes may differ in the last
# bits (BLAS threads, SIMD alignment), so near-ties are broken by order, not by noise.

RELATIVE_TIE = 1e-9


def better(value: float, than: float) -> bool:
    """`value` is smaller than `than` beyond rounding noise."""
    return value < than - RELATIVE_TIE * abs(than)


def least(items, key):
    """The first of `items` whose key is within noise of the least."""
    items = list(items)
    low = min(key(item) for item in items)
    return next(item for item in items if not better(low, key(item)))


def principal_axes(points: np.ndarray) -> list[np.ndarray]:
    """The principal axes of `points`, major first, each signed so that its largest
    component is positive."""
    _, _, axes = np.linalg.svd(points - points.mean(axis=0))
    return [axis if axis[np.argmax(np.abs(axis))] > 0 else -axis for axis in axes]


# ---------------------------------------------------------------------------------------
# One capsule

def _slsqp(fun, jac, x0, constraint, constraint_jac) -> np.ndarray:
    result = minimize(fun, x0, jac=jac, method="SLSQP",
                      constraints=[{"type": "ineq", "fun": constraint, "jac": constraint_jac}],
                      options={"maxiter": 500, "ftol": 1e-14})
    return result.x


def enclosing_sphere(points: np.ndarray) -> Capsule:
    """The smallest sphere covering `points` with CLEARANCE."""
    c0 = points.mean(axis=0)
    x = _slsqp(
        lambda z: z[3], lambda z: np.array([0.0, 0.0, 0.0, 1.0]),
        np.r_[c0, np.linalg.norm(points - c0, axis=1).max() + CLEARANCE],
        lambda z: (z[3] - CLEARANCE) ** 2 - ((points - z[:3]) ** 2).sum(axis=1),
        lambda z: np.column_stack([2 * (points - z[:3]),
                                   np.full(len(points), 2 * (z[3] - CLEARANCE))]))
    return covering_capsule(points, x[:3], x[:3].copy())


def refine_capsule(points: np.ndarray, start: Capsule) -> Capsule:
    """SLSQP on (p0, p1, r) from `start`: least volume covering `points` (scaled to ~1)."""
    v0, r0 = start.volume, start.radius

    def volume(z):
        u = z[3:6] - z[:3]
        return capsule_volume(z[6], math.sqrt(float(u @ u) + 1e-18)) / v0

    def volume_gradient(z):
        u = z[3:6] - z[:3]
        length = math.sqrt(float(u @ u) + 1e-18)
        g = math.pi * z[6] ** 2 * u / length
        return np.r_[-g, g, 2 * math.pi * z[6] * length + 4 * math.pi * z[6] ** 2] / v0

    def cover(z):
        w, _ = segment_offsets(points, z[:3], z[3:6])
        return ((z[6] - CLEARANCE) ** 2 - np.einsum("ij,ij->i", w, w)) / r0**2

    def cover_jacobian(z):
        w, t = segment_offsets(points, z[:3], z[3:6])
        return np.column_stack([2 * w * (1 - t)[:, None], 2 * w * t[:, None],
                                np.full(len(points), 2 * (z[6] - CLEARANCE))]) / r0**2

    with np.errstate(all="ignore"):   # a diverging run is rejected below
        x = _slsqp(volume, volume_gradient, np.r_[start.p0, start.p1, start.radius],
                   cover, cover_jacobian)
        if not np.all(np.isfinite(x)) or np.abs(x[:6]).max() > 10.0:
            return start
        result = covering_capsule(points, x[:3], x[3:6])
    return result if result.volume < start.volume else start


def axis_starts(points: np.ndarray) -> list[Capsule]:
    """Segments along the principal axes (major first) and the frame axes of `points`,
    shortened at each end by the cloud's half width about the axis (to half the extent
    when that leaves nothing)."""
    centre = points.mean(axis=0)
    starts = []
    for axis in principal_axes(points) + list(np.eye(3)):
        s = (points - centre) @ axis
        half_width = np.linalg.norm(points - centre - np.outer(s, axis), axis=1).max()
        a, b = s.min() + half_width, s.max() - half_width
        if b - a < (s.max() - s.min()) / 2:
            mid, quarter = (s.max() + s.min()) / 2, (s.max() - s.min()) / 4
            a, b = mid - quarter, mid + quarter
        starts.append(covering_capsule(points, centre + a * axis, centre + b * axis))
    return starts


def fit_capsule(points: np.ndarray, thorough: bool = True) -> Capsule:
    """The least-volume capsule covering `points`: the best of the enclosing sphere and
    SLSQP from every axis start (SLSQP from the major principal axis when not `thorough`)."""
    starts = axis_starts(points)
    if not thorough:
        return refine_capsule(points, starts[0])
    candidates = [enclosing_sphere(points)] + [refine_capsule(points, s) for s in starts]
    return least(candidates, key=lambda c: c.volume)


# ---------------------------------------------------------------------------------------
# Several capsules: groups of convex pieces, split by parts or by planes

Group = tuple[np.ndarray, ...]   # the convex pieces (their vertices) one capsule covers


def group_capsule(group: Group, thorough: bool = True) -> Capsule:
    return fit_capsule(np.vstack(group), thorough)


def hull_edges(points: np.ndarray) -> np.ndarray:
    """The (m, 2) vertex index pairs of the edges of the convex hull of `points`."""
    try:
        triangles = ConvexHull(points).simplices
    except (QhullError, ValueError):   # flat or tiny: every pair (crossings stay inside)
        return np.array([(i, j) for i in range(len(points)) for j in range(i + 1, len(points))],
                        dtype=np.int64).reshape(-1, 2)
    edges = np.sort(np.vstack([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]),
                    axis=1)
    return np.unique(edges, axis=0)


def clip(points: np.ndarray, edges: np.ndarray, normal: np.ndarray, offset: float):
    """The vertices of the convex hull of `points` below and above the plane
    normal . x = offset (either may be empty)."""
    s = points @ normal - offset
    a, b = edges[:, 0], edges[:, 1]
    crossing = s[a] * s[b] < 0
    a, b = a[crossing], b[crossing]
    t = s[a] / (s[a] - s[b])
    cut = points[a] + t[:, None] * (points[b] - points[a])
    return (extreme_points(np.vstack([points[s <= 0], cut])),
            extreme_points(np.vstack([points[s >= 0], cut])))


def extreme_points(points: np.ndarray) -> np.ndarray:
    """The vertices of the convex hull of `points` (all of them if it is flat or tiny)."""
    if len(points) < 4:
        return points
    try:
        return points[np.sort(ConvexHull(points).vertices)]
    except QhullError:
        return points


def unit_vector(theta: float, phi: float) -> np.ndarray:
    return np.array([math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi),
                     math.cos(theta)])


def plane_split(group: Group) -> tuple[Group, Group] | None:
    """The group cut in two by the plane that leaves the least volume (searched), or None."""
    edges = [hull_edges(piece) for piece in group]
    points = np.vstack(group)

    def cut(normal, offset):
        below, above = [], []
        for piece, piece_edges in zip(group, edges):
            lower, upper = clip(piece, piece_edges, normal, offset)
            if len(lower):
                below.append(lower)
            if len(upper):
                above.append(upper)
        return tuple(below), tuple(above)

    def volume(x):   # x = (theta, phi, offset) of the plane
        below, above = cut(unit_vector(x[0], x[1]), x[2])
        if not below or not above:
            return math.inf
        return sum(group_capsule(side, thorough=False).volume for side in (below, above))

    grid = []
    for normal in principal_axes(points) + list(np.eye(3)):
        s = points @ normal
        theta, phi = math.acos(max(-1.0, min(1.0, normal[2]))), math.atan2(normal[1], normal[0])
        for fraction in PLANE_FRACTIONS:
            x = (theta, phi, s.min() + fraction * (s.max() - s.min()))
            grid.append((x, volume(x), s.max() - s.min()))
    x, best, extent = least(grid, key=lambda g: g[1])
    if not math.isfinite(best):
        return None
    # Pattern search: try a step up and down in each parameter, move to the best candidate
    # when it is better beyond noise, else halve the steps.
    steps = [0.2, 0.2, 0.1 * extent]
    evaluations = 0
    while steps[0] > 1e-4 and evaluations < PLANE_POLISH_EVALUATIONS:
        candidates = []
        for i, step in enumerate(steps):
            for sign in (1, -1):
                y = list(x)
                y[i] += sign * step
                candidates.append((tuple(y), volume(y)))
                evaluations += 1
        y, value = least(candidates, key=lambda c: c[1])
        if better(value, best):
            x, best = y, value
        else:
            steps = [step / 2 for step in steps]
    return cut(unit_vector(x[0], x[1]), x[2])


def part_splits(group: Group):
    """Every way of sharing the group's pieces out to two capsules."""
    n = len(group)
    for mask in range(1, 2 ** (n - 1)):
        first = tuple(group[i] for i in range(n) if mask >> i & 1)
        second = tuple(group[i] for i in range(n) if not mask >> i & 1)
        yield first, second


def fit_region(region: Region) -> tuple[list[Group], list[Capsule], list[float]]:
    """The pieces and capsules of a region, and its total volume with 1, 2, ... capsules
    (the best split found at each count, also where it was not kept)."""
    groups: list[Group] = [region.parts]
    capsules = [group_capsule(region.parts)]
    volumes = [capsules[0].volume]
    while len(capsules) < region.max_capsules:
        best = None
        for j, group in enumerate(groups):
            splits = list(part_splits(group))
            planar = plane_split(group)
            if planar is not None:
                splits.append(planar)
            rest = sum(c.volume for i, c in enumerate(capsules) if i != j)
            for first, second in splits:
                pair = [group_capsule(first), group_capsule(second)]
                total = rest + pair[0].volume + pair[1].volume
                if best is None or better(total, best[0]):
                    best = (total, j, (first, second), pair)
        if best is None:
            break
        total, j, split, pair = best
        volumes.append(total)
        if total > (1 - MIN_VOLUME_CUT) * volumes[-2]:
            break
        groups = groups[:j] + list(split) + groups[j + 1:]
        capsules = capsules[:j] + pair + capsules[j + 1:]
    return groups, capsules, volumes


# ---------------------------------------------------------------------------------------
# Rounding to the YAML's precision, margins

def to_micrometres(x: float) -> float:
    """x rounded to 1 um, exactly the value the YAML's 6 decimals read back as."""
    return float(f"{x:.6f}") + 0.0   # + 0.0: no negative zero


def rounded(capsule: Capsule, points: np.ndarray) -> Capsule:
    """End points to 1 um; the radius recomputed for `points` (the capsule's pieces) and
    rounded up to 1 um, keeping CLEARANCE."""
    p0 = np.array([to_micrometres(x) for x in capsule.p0])
    p1 = np.array([to_micrometres(x) for x in capsule.p1])
    need = float(segment_distances(points, p0, p1).max()) + CLEARANCE
    radius = to_micrometres(math.ceil(need * 1e6) / 1e6)
    while radius < need:
        radius = to_micrometres(radius + 1e-6)
    return Capsule(p0, p1, radius)


def margins(points: np.ndarray, capsules: list[Capsule]) -> list[float]:
    """Per capsule, the least slack over the vertices it covers best (NaN if none)."""
    slack = np.column_stack([c.radius - segment_distances(points, c.p0, c.p1) for c in capsules])
    best = slack.max(axis=1)
    owner = slack.argmax(axis=1)
    return [float(best[owner == j].min()) if np.any(owner == j) else math.nan
            for j in range(len(capsules))]


@dataclass(frozen=True)
class RegionFit:
    region: Region
    names: tuple[str, ...]
    capsules: list[Capsule]
    margins: list[float]
    volumes_tried: list[float]   # total volume with 1, 2, ... capsules (before rounding)
    hull_volume: float           # of the convex hull of the region's points


def in_order(capsules: list[Capsule]) -> list[Capsule]:
    """A stable order and orientation: p0 is the end nearer the frame origin; capsules by
    the distance of their midpoint from the origin (the hand before the fingers)."""
    def oriented(c):
        return c if np.linalg.norm(c.p0) <= np.linalg.norm(c.p1) else Capsule(c.p1, c.p0, c.radius)

    return sorted((oriented(c) for c in capsules),
                  key=lambda c: float(np.linalg.norm(c.p0 + c.p1)))


def fit_all() -> list[RegionFit]:
    """Fits every region (arm links, then payloads)."""
    fits = []
    for region in regions(hull_meshes()):
        groups, capsules, volumes = fit_region(region)
        capsules = in_order([rounded(c, np.vstack(g)) for c, g in zip(capsules, groups)])
        fits.append(RegionFit(region, region.capsule_names(len(capsules)), capsules,
                              margins(region.points, capsules), volumes,
                              float(ConvexHull(region.points).volume)))
    return fits


# ---------------------------------------------------------------------------------------
# The YAML block

def _vector(v) -> str:
    return "[" + ", ".join(f"{x:.6f}" for x in v) + "]"


def _entry(name: str, frame: str, capsule: Capsule, margin: float) -> str:
    return (f"    - {{name: {name}, frame: {frame}, p0: {_vector(capsule.p0)}, "
            f"p1: {_vector(capsule.p1)}, radius: {capsule.radius:.6f}, margin: {margin:.6f}}}\n")


def body_block(fits: list[RegionFit]) -> str:
    """The generated block, marker lines included."""
    out = [BEGIN_MARKER + "\n", BLOCK_HEADER, "body:\n", "  arm:\n"]
    for fit in fits:
        if fit.region.name in ARM_LINKS:
            for name, capsule, margin in zip(fit.names, fit.capsules, fit.margins):
                out.append(_entry(name, fit.region.frame, capsule, margin))
    out.append("  payloads:\n")
    for fit in fits:
        if fit.region.name not in ARM_LINKS:
            out.append(f"    {fit.region.name}:\n")
            for name, capsule, margin in zip(fit.names, fit.capsules, fit.margins):
                out.append("  " + _entry(name, fit.region.frame, capsule, margin))
    out.append(END_MARKER + "\n")
    return "".join(out)


def with_body_block(text: str, block: str) -> str:
    """`text` (panda_parameters.yaml) with its body block replaced, or appended."""
    pattern = re.compile(
        rf"^{re.escape(BEGIN_MARKER)}\n.*?^{re.escape(END_MARKER)}\n", re.MULTILINE | re.DOTALL)
    if pattern.search(text):
        return pattern.sub(lambda _: block, text, count=1)
    if text and not text.endswith("\n"):
        text += "\n"
    return text + "\n" + block


# ---------------------------------------------------------------------------------------

def report(fits: list[RegionFit]) -> str:
    """The fit table: per capsule its numbers and its volume over the region's hull volume."""
    lines = [(f"{'capsule':<10} {'frame':<12} {'p0 [m]':<33} {'p1 [m]':<33} "
              f"{'radius':>8} {'margin':>8} {'V/hull':>6}")]
    for fit in fits:
        for name, c, m in zip(fit.names, fit.capsules, fit.margins):
            lines.append(f"{name:<10} {fit.region.frame:<12} {_vector(c.p0):<33} "
                         f"{_vector(c.p1):<33} {c.radius:8.6f} {m:8.6f} "
                         f"{c.volume / fit.hull_volume:6.3f}")
    lines.append("")
    lines.append(f"{'region':<18} {'hull [L]':>8} {'capsules [L]':>12} {'ratio':>6}  "
                 "volume with 1, 2, ... capsules [L]")
    for fit in fits:
        total = sum(c.volume for c in fit.capsules)
        tried = ", ".join(f"{v * 1e3:.3f}" for v in fit.volumes_tried)
        lines.append(f"{fit.region.name:<18} {fit.hull_volume * 1e3:8.3f} {total * 1e3:12.3f} "
                     f"{total / fit.hull_volume:6.3f}  {tried}")
    return "\n".join(lines)


def generated_files(fits: list[RegionFit]) -> dict[Path, str]:
    """Every file this script writes (path -> text): the OBJs and panda_parameters.yaml."""
    files = obj_files()
    files[PARAMETERS] = with_body_block(PARAMETERS.read_text(), body_block(fits))
    return files


def main() -> None:
    fits = fit_all()
    for path, text in generated_files(fits).items():
        path.write_text(text)
        print(f"wrote {path.relative_to(HERE.parent)}")
    print(report(fits))


if __name__ == "__main__":
    main()
