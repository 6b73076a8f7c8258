"""Recorded human motion: motion-capture marker trajectories replayed as key points.

Marker files
------------
C3D (read with ezc3d): POINT:LABELS (and LABELS2, ... past 255 markers), POINT:RATE [Hz],
POINT:UNITS ("mm", "cm" or "m"; converted to metres); frame j is at t = j / rate [s]. A
marker is missing in a frame when a coordinate is NaN or its residual is negative (ezc3d
reports both) or, with `zeros_are_gaps`, when it sits exactly at (0, 0, 0) (what many
exporters write for a gap).

CSV (this package's format), long form, one row per marker per frame:

    # comment lines and blank lines are ignored
    time,marker,x,y,z
    0.0,ACRO_tip,0.512,0.2,1.402
    0.0,EPICl,...

`time` [s], `x, y, z` [m] in the capture frame; the five columns in any order, no others;
marker names without commas. A gap is a *missing row*: the frames are the union of all
times, and a marker without a row at a frame is missing there. For each marker, time
strictly increases down the file. NaN or infinite values are errors, not gaps.

BVH files (`erg_drake.humans.bvh`) and Vicon Nexus CSV exports (`erg_drake.humans.vicon`)
have readers of their own; `read_markers` picks one by suffix and, for .csv, by first line.

From markers to key points
--------------------------
A mapping names, for each key point of `erg_drake.humans.model`, how to compute it from
markers (names are prefixed with `marker_prefix`, e.g. "Daphnee:"):

    "ACRO_tip"                          one marker
    ["EPICl", "EPICm"]                  the mean (midpoint) of several markers
    {"from": "T1",                      a marker (or a list: their mean) moved by
     "offset_along": ["T10", "T1"],     `distance` [m] along the unit vector from the
     "distance": 0.25}                  first to the second entry (each a marker or a list)

A key point is valid in a frame when all the markers it uses are. `wrist_offset` [m] is
Merckaert et al. §V-E's correction: their lower-arm marker sits between the elbow and the wrist,
and the wrist is found `wrist_offset` further along elbow → marker. The key points are
then mapped to the robot base frame by `CaptureTransform` (roll-pitch-yaw in degrees and
a translation [m]: p_robot = R p_capture + xyz).

Replay
------
At simulation time t the recording time is r = t + time_offset, clamped to the recording
(the human stands at the first/last frame outside it). Between two frames where a key
point is valid it is interpolated linearly (exact at the frames, status TRACKING_OK; its
velocity is the slope of the segment that starts at or before t, zero when not tracked
or outside the recording).
Otherwise it is held at its last valid value (status TRACKING_HELD while that value is at
most `hold_time` old, TRACKING_LOST after; a gap at the start uses the first valid value,
aged by the time until it), and `erg_drake.humans.model.tracked_primitives` turns a lost
key point into the conservative obstacle. Bad input raises `InputError` naming the file,
the line or field, and the problem, before any simulation.
"""

from __future__ import annotations

import dataclasses as dc
import math
import struct
from pathlib import Path
from typing import Mapping

import numpy as np
import yaml
from pydrake.math import RigidTransform, RollPitchYaw

from erg_drake.errors import InputError
from erg_drake.humans.model import (
    KeyPointSample, TRACKING_HELD, TRACKING_LOST, TRACKING_OK, human_layout)

CSV_COLUMNS = ("time", "marker", "x", "y", "z")
C3D_UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}
# Hold tolerance on the age of a held value [s], so that frame times such as j / 100 do
# not switch a point to lost one frame early through rounding.
_HOLD_EPS = 1e-9


@dc.dataclass(frozen=True)
class MarkerData:
    """Marker trajectories in the capture frame.

    times: (N,) [s], strictly increasing. names: M marker labels.
    positions: (N, M, 3) [m], NaN where missing. valid: (N, M) bool.
    source: the file they came from (named in errors).
    """

    times: np.ndarray
    names: tuple[str, ...]
    positions: np.ndarray
    valid: np.ndarray
    source: str = "<markers>"

    def __post_init__(self):
        times = np.array(self.times, float).reshape(-1)
        positions = np.array(self.positions, float).reshape(len(times), len(self.names), 3)
        valid = np.array(self.valid, bool).reshape(len(times), len(self.names))
        valid &= np.all(np.isfinite(positions), axis=2)
        positions[~valid] = np.nan
        if len(times) == 0:
            raise InputError(self.source, "", "no frames")
        if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
            raise InputError(self.source, "time", "frame times must be finite and strictly increasing")
        for name, value in (("times", times), ("positions", positions), ("valid", valid)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "names", tuple(str(n) for n in self.names))

    def index(self, name: str, field: str = "mapping") -> int:
        """The column of marker `name`; InputError if it is unknown or ambiguous."""
        hits = [i for i, n in enumerate(self.names) if n == name]
        if len(hits) == 1:
            return hits[0]
        if hits:
            raise InputError(self.source, field, f"marker {name!r} appears {len(hits)} times")
        shown = ", ".join(self.names[:12]) + (", ..." if len(self.names) > 12 else "")
        raise InputError(self.source, field,
                            f"unknown marker {name!r} (the file has {len(self.names)}: {shown})")


# ---------------------------------------------------------------------------------------
# Readers and writers.


def _check_file(path) -> Path:
    path = Path(path)
    if not path.exists():
        raise InputError(str(path), "", "file not found")
    if not path.is_file():
        raise InputError(str(path), "", "not a file")
    return path


def marker_validity(points, residuals=None, *, zeros_are_gaps: bool = True) -> np.ndarray:
    """(...) bool: a marker sample (..., 3) is valid unless a coordinate is NaN, its residual
    is negative, or (with `zeros_are_gaps`) it is exactly (0, 0, 0)."""
    points = np.asarray(points, float)
    valid = np.all(np.isfinite(points), axis=-1)
    if residuals is not None:
        valid &= ~(np.asarray(residuals, float) < 0)
    if zeros_are_gaps:
        valid &= ~np.all(points == 0.0, axis=-1)
    return valid


def _c3d_declared_frames(path) -> int | None:
    """The frame count a C3D file's header declares (words 4–5: first and last frame,
    1-based, in the byte order of the parameter section's processor type), or None where
    the header cannot say (not a C3D header, or a count beyond its 16 bits)."""
    with open(path, "rb") as f:
        header = f.read(512)
        if len(header) < 512 or header[1] != 0x50:
            return None
        f.seek(512 * (header[0] - 1))
        parameters = f.read(4)
    order = ">" if len(parameters) == 4 and parameters[3] == 86 else "<"  # 86: MIPS
    first, last = struct.unpack(order + "2H", header[6:10])
    if not 1 <= first <= last or last == 0xFFFF:
        return None
    return last - first + 1


def read_c3d(path, *, zeros_are_gaps: bool = True) -> MarkerData:
    """Marker trajectories of a C3D file [m] (module docstring)."""
    import ezc3d

    path = _check_file(path)
    source = str(path)
    try:
        c3d = ezc3d.c3d(str(path))
    except Exception as e:  # ezc3d raises plain RuntimeError/ValueError on a bad file
        reason = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise InputError(source, "", f"cannot read C3D: {reason}") from None
    point = c3d["parameters"]["POINT"]
    count = int(np.asarray(point["USED"]["value"]).reshape(-1)[0])
    labels = []
    for key in ["LABELS"] + [f"LABELS{i}" for i in range(2, 100)]:
        if key not in point or len(labels) >= count:
            break
        labels += [str(s).strip() for s in point[key]["value"]]
    labels = labels[:count]
    if len(labels) != count:
        raise InputError(source, "POINT:LABELS", f"{len(labels)} labels for {count} markers")
    units = [str(u).strip() for u in point["UNITS"]["value"]] if "UNITS" in point else []
    unit = units[0] if units else "mm"
    if unit not in C3D_UNITS:
        raise InputError(source, "POINT:UNITS", f"unknown unit {unit!r} (known: {', '.join(C3D_UNITS)})")
    rate = float(np.asarray(point["RATE"]["value"]).reshape(-1)[0])
    if not (math.isfinite(rate) and rate > 0):
        raise InputError(source, "POINT:RATE", f"must be > 0, got {rate!r}")
    data = c3d["data"]["points"]  # (4, M, N)
    declared = _c3d_declared_frames(path)
    if declared is not None and data.shape[2] < declared:  # ezc3d reads what is there
        raise InputError(source, "", f"truncated: {data.shape[2]} of the {declared} frames "
                         f"its header declares")
    points = np.moveaxis(np.asarray(data[:3], float), (0, 1, 2), (2, 1, 0))  # (N, M, 3)
    residuals = None
    meta = c3d["data"].get("meta_points") or {}
    if "residuals" in meta and np.asarray(meta["residuals"]).size:
        residuals = np.asarray(meta["residuals"], float)[0].T  # (N, M)
    valid = marker_validity(points, residuals, zeros_are_gaps=zeros_are_gaps)
    times = np.arange(points.shape[0]) / rate
    return MarkerData(times=times, names=tuple(labels), positions=points * C3D_UNITS[unit],
                      valid=valid, source=source)


def write_c3d(path, data: MarkerData, *, rate: float | None = None) -> None:
    """Writes markers to a C3D file in millimetres (float32, as C3D stores them); missing
    samples get NaN and residual −1. The frames must be uniformly spaced at `rate` [Hz]
    (default: 1 / the first frame interval), starting at t = 0."""
    import ezc3d

    n = len(data.times)
    if rate is None:
        rate = 1.0 / (data.times[1] - data.times[0]) if n > 1 else 1.0
    if not np.allclose(data.times, np.arange(n) / rate, rtol=0, atol=1e-9):
        raise ValueError("write_c3d needs frames at t = j / rate")
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [float(rate)]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = tuple(data.names)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    points = np.ones((4, len(data.names), n))
    points[:3] = np.moveaxis(data.positions * 1000.0, (0, 1, 2), (2, 1, 0))
    c3d["data"]["points"] = points
    residuals = np.where(data.valid.T[None], 0.0, -1.0)
    c3d["data"]["meta_points"] = {"residuals": residuals,
                                  "camera_masks": np.zeros((7, len(data.names), n), bool)}
    c3d.write(str(path))


def _parse_number(text: str, source: str, line: int, column: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(source, f"line {line}", f"{column}: not a number {text.strip()!r}") from None
    if not math.isfinite(value):
        raise InputError(source, f"line {line}",
                            f"{column} is {text.strip()} (a gap is a missing row, not a NaN)")
    return value


def read_marker_csv(path) -> MarkerData:
    """Marker trajectories of a CSV file in the module docstring's format."""
    path = _check_file(path)
    source = str(path)
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(source, "", f"cannot read: {e}") from None
    header, columns = None, None
    rows: dict[str, list[tuple[float, np.ndarray]]] = {}
    last: dict[str, tuple[float, int]] = {}
    for number, text in enumerate(lines, start=1):
        stripped = text.strip()
        if not stripped or stripped.startswith("#"):
            continue
        fields = [f.strip() for f in stripped.split(",")]
        if header is None:
            header = number
            missing = [c for c in CSV_COLUMNS if c not in fields]
            if missing:
                raise InputError(source, f"line {number}",
                                    f"missing column {', '.join(map(repr, missing))} "
                                    f"(expected the header {','.join(CSV_COLUMNS)})")
            extra = [c for c in fields if c not in CSV_COLUMNS]
            if extra or len(fields) != len(CSV_COLUMNS):
                what = f"unknown column {extra[0]!r}" if extra else "a repeated column"
                raise InputError(source, f"line {number}",
                                    f"{what} (expected the header {','.join(CSV_COLUMNS)})")
            columns = {c: fields.index(c) for c in CSV_COLUMNS}
            continue
        if len(fields) != len(CSV_COLUMNS):
            raise InputError(source, f"line {number}",
                                f"expected {len(CSV_COLUMNS)} fields, got {len(fields)}")
        marker = fields[columns["marker"]]
        if not marker:
            raise InputError(source, f"line {number}", "empty marker name")
        t = _parse_number(fields[columns["time"]], source, number, "time")
        xyz = np.array([_parse_number(fields[columns[c]], source, number, c) for c in "xyz"])
        if marker in last:
            previous, previous_line = last[marker]
            if t < previous:
                raise InputError(source, f"line {number}",
                                    f"time goes backwards ({t!r} after {previous!r}) for marker {marker}")
            if t == previous:
                raise InputError(source, f"line {number}",
                                    f"time {t!r} repeats line {previous_line} for marker {marker}")
        last[marker] = (t, number)
        rows.setdefault(marker, []).append((t, xyz))
    if header is None:
        raise InputError(source, "", f"no header (expected {','.join(CSV_COLUMNS)})")
    if not rows:
        raise InputError(source, "", "no data rows")
    times = np.unique(np.array([t for r in rows.values() for t, _ in r]))
    names = tuple(rows)
    positions = np.full((len(times), len(names), 3), np.nan)
    valid = np.zeros((len(times), len(names)), bool)
    for m, name in enumerate(names):
        t = np.array([t for t, _ in rows[name]])
        j = np.searchsorted(times, t)
        positions[j, m] = np.array([p for _, p in rows[name]])
        valid[j, m] = True
    return MarkerData(times=times, names=names, positions=positions, valid=valid, source=source)


def write_marker_csv(path, data: MarkerData) -> None:
    """Writes markers in the CSV format (valid samples only; shortest exact float repr)."""
    out = ["# time [s], marker, x, y, z [m] in the capture frame; one row per marker per "
           "frame; a missing row is a gap",
           ",".join(CSV_COLUMNS)]
    for j, t in enumerate(data.times):
        for m, name in enumerate(data.names):
            if data.valid[j, m]:
                x, y, z = data.positions[j, m]
                out.append(f"{float(t)!r},{name},{float(x)!r},{float(y)!r},{float(z)!r}")
    Path(path).write_text("\n".join(out) + "\n")


def read_markers(path, **kwargs) -> MarkerData:
    """`read_c3d`, `read_bvh` (.bvh, kwargs passed on), `read_vicon_csv` (a .csv whose
    first line is a Vicon Nexus section header) or `read_marker_csv` by the file's suffix."""
    from erg_drake.humans import bvh, vicon  # they import this module

    suffix = Path(path).suffix.lower()
    if suffix == ".c3d":
        return read_c3d(path, **kwargs)
    if suffix == ".bvh":
        return bvh.read_bvh(path, **kwargs)
    if suffix == ".csv":
        if vicon.is_vicon_csv(path):
            return vicon.read_vicon_csv(path)
        return read_marker_csv(path)
    _check_file(path)
    raise InputError(str(path), "", f"unknown marker file type {suffix!r} (expected .c3d, .bvh or .csv)")


# ---------------------------------------------------------------------------------------
# Capture frame → robot base frame.


@dc.dataclass(frozen=True)
class CaptureTransform:
    """X_RC: the capture frame in the robot base frame, p_R = R(rpy) p_C + xyz.

    rpy_deg: roll, pitch, yaw [deg] (Drake's RollPitchYaw: R = Rz(yaw) Ry(pitch) Rx(roll)).
    xyz: translation [m].
    """

    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def rigid_transform(self) -> RigidTransform:
        return RigidTransform(RollPitchYaw(np.radians(np.asarray(self.rpy_deg, float))),
                              np.asarray(self.xyz, float))

    def apply(self, points) -> np.ndarray:
        """p_R for points p_C of shape (..., 3)."""
        X = self.rigid_transform()
        return np.asarray(points, float) @ X.rotation().matrix().T + X.translation()

    def inverse_apply(self, points) -> np.ndarray:
        """p_C for points p_R of shape (..., 3)."""
        X = self.rigid_transform()
        return (np.asarray(points, float) - X.translation()) @ X.rotation().matrix()


# ---------------------------------------------------------------------------------------
# Mapping markers → key points.


def _marker_list(spec, data: MarkerData, prefix: str, field: str) -> list[int]:
    names = [spec] if isinstance(spec, str) else spec
    if not isinstance(names, (list, tuple)) or not names or not all(isinstance(n, str) for n in names):
        raise InputError(data.source, field,
                            f"expected a marker name or a non-empty list of names, got {spec!r}")
    return [data.index(prefix + n, field) for n in names]


def _mean_of(indices: list[int], data: MarkerData):
    p = data.positions[:, indices]
    return np.mean(p, axis=1), np.all(data.valid[:, indices], axis=1)


def _evaluate_spec(spec, data: MarkerData, prefix: str, field: str):
    """(N, 3) positions and (N,) validity of one key point."""
    if isinstance(spec, Mapping):
        keys = {"from", "offset_along", "distance"}
        unknown = sorted(set(spec) - keys)
        if unknown:
            raise InputError(data.source, f"{field}.{unknown[0]}",
                                f"unknown key (known: {', '.join(sorted(keys))})")
        missing = sorted(keys - set(spec))
        if missing:
            raise InputError(data.source, field, f"missing key {missing[0]!r}")
        base, ok = _mean_of(_marker_list(spec["from"], data, prefix, f"{field}.from"), data)
        along = spec["offset_along"]
        if not isinstance(along, (list, tuple)) or len(along) != 2:
            raise InputError(data.source, f"{field}.offset_along",
                                f"expected [from, to] (two markers or lists), got {along!r}")
        a, ok_a = _mean_of(_marker_list(along[0], data, prefix, f"{field}.offset_along"), data)
        b, ok_b = _mean_of(_marker_list(along[1], data, prefix, f"{field}.offset_along"), data)
        distance = spec["distance"]
        if isinstance(distance, bool) or not isinstance(distance, (int, float)) or not math.isfinite(distance):
            raise InputError(data.source, f"{field}.distance", f"expected a number [m], got {distance!r}")
        d = b - a
        n = np.linalg.norm(d, axis=1)
        ok = ok & ok_a & ok_b & (n > 1e-9)
        with np.errstate(invalid="ignore", divide="ignore"):
            point = base + float(distance) * d / n[:, None]
        return point, ok
    return _mean_of(_marker_list(spec, data, prefix, field), data)


def _unit_rows(d):
    n = np.linalg.norm(d, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return d / n[..., None], n


class RecordedMotion:
    """Key points replayed from marker trajectories (module docstring).

    markers: the MarkerData (capture frame, metres). mapping: key point → marker spec.
    transform: capture → robot base frame. marker_prefix: prepended to every mapped name.
    wrist_offset: [m] moves the wrist along elbow → wrist marker (Merckaert et al. §V-E).
    hold_time: [s] how long a missing key point is held before it is lost.
    time_offset: [s] recording time = simulation time + time_offset.
    """

    def __init__(
        self,
        markers: MarkerData,
        mapping: Mapping[str, object],
        *,
        transform: CaptureTransform = CaptureTransform(),
        marker_prefix: str = "",
        hold_time: float,
        wrist_offset: float = 0.0,
        time_offset: float = 0.0,
    ):
        source = markers.source
        if not isinstance(mapping, Mapping) or not mapping:
            raise InputError(source, "mapping", f"expected a non-empty mapping, got {mapping!r}")
        try:
            human_layout(mapping)
        except ValueError as e:
            raise InputError(source, "mapping", str(e)) from None
        for name, value in (("hold_time", hold_time), ("wrist_offset", wrist_offset),
                            ("time_offset", time_offset)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InputError(source, name, f"expected a finite number, got {value!r}")
        if hold_time < 0:
            raise InputError(source, "hold_time", f"must be >= 0, got {hold_time!r}")
        points, valid = {}, {}
        for key, spec in mapping.items():
            points[key], valid[key] = _evaluate_spec(spec, markers, marker_prefix, f"mapping.{key}")
        if wrist_offset != 0.0:
            u, n = _unit_rows(points["wrist"] - points["elbow"])
            valid["wrist"] = valid["wrist"] & valid["elbow"] & (n > 1e-9)
            points["wrist"] = points["wrist"] + wrist_offset * u
        frames = np.arange(len(markers.times))
        for key in mapping:
            if not np.any(valid[key]):
                raise InputError(source, f"mapping.{key}",
                                    "no frame has all the markers of this key point")
            points[key] = np.where(valid[key][:, None], transform.apply(points[key]), np.nan)
            points[key].setflags(write=False)
            valid[key].setflags(write=False)
        # Stacked over key points (N, K, ...) for sample(): invalid samples zeroed, and per
        # frame the last valid frame at or before it (−1: none) and the first at or after it.
        self._valid_stack = np.stack([valid[k] for k in mapping], axis=1)
        self._filled = np.where(self._valid_stack[..., None],
                                np.stack([points[k] for k in mapping], axis=1), 0.0)
        self._prev = np.maximum.accumulate(np.where(self._valid_stack, frames[:, None], -1), axis=0)
        following = np.where(self._valid_stack, frames[:, None], len(frames))
        self._next = np.minimum.accumulate(following[::-1], axis=0)[::-1]
        self._markers = markers
        self._names = tuple(mapping)
        self._points = points
        self._valid = valid
        self._transform = transform
        self._hold_time = float(hold_time)
        self._time_offset = float(time_offset)

    @classmethod
    def from_file(cls, path, mapping, *, zeros_are_gaps: bool = True, bvh_options=None,
                  max_speed: float | None = None, **kwargs) -> "RecordedMotion":
        """Reads a .c3d, .bvh or .csv marker file (`read_markers`; `bvh_options` are
        read_bvh's keywords) and maps it; with `max_speed` [m/s] every marker sample
        faster than that from its last accepted one is a gap first
        (`erg_drake.humans.glitches`)."""
        suffix = Path(path).suffix.lower()
        if suffix == ".c3d":
            markers = read_c3d(path, zeros_are_gaps=zeros_are_gaps)
        elif suffix == ".bvh":
            markers = read_markers(path, **dict(bvh_options or {}))
        else:
            markers = read_markers(path)
        if max_speed is not None:
            from erg_drake.humans.glitches import glitches_as_gaps  # it imports this module

            markers, _ = glitches_as_gaps(markers, max_speed)
        return cls(markers, mapping, **kwargs)

    @property
    def key_point_names(self) -> tuple[str, ...]:
        return self._names

    @property
    def markers(self) -> MarkerData:
        return self._markers

    @property
    def transform(self) -> CaptureTransform:
        return self._transform

    @property
    def hold_time(self) -> float:
        return self._hold_time

    @property
    def times(self) -> np.ndarray:
        """Frame times of the recording [s] (recording time, before time_offset)."""
        return self._markers.times

    @property
    def frame_points(self) -> dict[str, np.ndarray]:
        """Key points at every frame, name → (N, 3) [m, robot frame], NaN where invalid."""
        return dict(self._points)

    @property
    def frame_valid(self) -> dict[str, np.ndarray]:
        return dict(self._valid)

    @property
    def time_range(self) -> tuple[float, float]:
        """The simulation times the recording spans [s]."""
        return (float(self.times[0]) - self._time_offset, float(self.times[-1]) - self._time_offset)

    def sample(self, t) -> KeyPointSample:
        """Key points at simulation times t (scalar or array) [s]."""
        t = np.asarray(t, float)
        times = self.times
        r = t + self._time_offset
        inside = (r >= times[0]) & (r < times[-1])  # velocities: right derivatives
        r = np.clip(r, times[0], times[-1])
        n = len(times)
        if n == 1:
            j = np.zeros(r.shape, int)
            j1, w, dt = j, np.zeros(r.shape), np.ones(r.shape)
        else:
            j = np.clip(np.searchsorted(times, r, side="right") - 1, 0, n - 2)
            j1 = j + 1
            dt = times[j1] - times[j]
            w = (r - times[j]) / dt
        k = np.arange(len(self._names))
        filled, v = self._filled, self._valid_stack
        vj, vj1 = v[j], v[j1]  # (..., K)
        w_, dt_, r_ = w[..., None], dt[..., None], r[..., None]
        both = vj & vj1
        at_j = vj & (w_ == 0.0)
        at_j1 = vj1 & (w_ == 1.0)
        tracked = both | at_j | at_j1
        pj, pj1 = filled[j], filled[j1]  # (..., K, 3)
        # Linear interpolation is exact at the frames: (1 − 0)·a + 0·b = a, 0·a + 1·b = b.
        interp = (1.0 - w_)[..., None] * pj + w_[..., None] * pj1
        previous = self._prev[j]
        has_previous = previous >= 0
        following = np.minimum(self._next[j1], n - 1)
        held_index = np.where(has_previous, previous, following)
        held_age = np.where(has_previous, r_ - times[np.maximum(previous, 0)], times[following] - r_)
        held = filled[held_index, k]
        point = np.where(both[..., None], interp,
                         np.where(at_j[..., None], pj, np.where(at_j1[..., None], pj1, held)))
        velocity = np.where((both & inside[..., None])[..., None], (pj1 - pj) / dt_[..., None], 0.0)
        age_all = np.where(tracked, 0.0, held_age)
        status_all = np.where(tracked, TRACKING_OK,
                              np.where(age_all <= self._hold_time + _HOLD_EPS, TRACKING_HELD, TRACKING_LOST))
        points, velocities, status, age = {}, {}, {}, {}
        for i, key in enumerate(self._names):
            points[key] = point[..., i, :]
            velocities[key] = velocity[..., i, :]
            status[key] = status_all[..., i]
            age[key] = age_all[..., i]
        return KeyPointSample(t=t, points=points, velocities=velocities, status=status, age=age)

    def key_points(self, t) -> dict[str, np.ndarray]:
        return dict(self.sample(t).points)


# ---------------------------------------------------------------------------------------
# Mapping files.


@dc.dataclass(frozen=True)
class MarkerMapping:
    """A marker → key point mapping read from a YAML file (`read_marker_mapping`)."""

    key_points: Mapping
    marker_prefix: str = ""


def read_marker_mapping(path) -> MarkerMapping:
    """A mapping file: `key_points` (key point → marker spec, as in the module docstring)
    and an optional `marker_prefix`; InputError naming the file and field otherwise."""
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(path, "", "marker mapping file not found") from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(path, "", f"cannot read a marker mapping: {e}") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark else ""
        raise InputError(path, "", f"YAML syntax error: {where}{getattr(e, 'problem', e)}") from None
    if not isinstance(raw, dict):
        raise InputError(path, "", "expected a mapping with key_points (and marker_prefix)")
    unknown = sorted(set(raw) - {"key_points", "marker_prefix"})
    if unknown:
        raise InputError(path, unknown[0], "unknown key (known: key_points, marker_prefix)")
    key_points = raw.get("key_points")
    if not isinstance(key_points, dict) or not key_points:
        raise InputError(path, "key_points", "expected a mapping from key points to markers")
    prefix = raw.get("marker_prefix", "")
    if not isinstance(prefix, str):
        raise InputError(path, "marker_prefix", f"expected a string, got {prefix!r}")
    return MarkerMapping(key_points=key_points, marker_prefix=prefix)
