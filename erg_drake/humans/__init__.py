"""Humans as moving obstacles: primitives from key points, scripted and recorded motion,
and the Drake systems that output and draw them.

- `model`: key points → head sphere, arm cylinders (seed 000 §V-E), inflation, the
  conservative obstacle for lost tracking.
- `scripted`: keyframes joined by minimum-jerk segments; approach/retreat motions.
- `recorded`: motion-capture replay from C3D (ezc3d) or CSV marker files.
- `systems`: `HumanObstacleSource`, `HumanVisualizer`.
"""

from erg_drake.humans.model import (
    ISO13855_ARM_SPEED,
    ISO13855_WALKING_SPEED,
    KEY_POINTS,
    REQUIRED_KEY_POINTS,
    TRACKING_HELD,
    TRACKING_LOST,
    TRACKING_OK,
    HumanLayout,
    HumanModel,
    KeyPointSample,
    conservative_margin,
    human_layout,
    human_obstacles,
    human_primitives,
    inflate,
    inflate_rows,
    tracked_primitives,
)
from erg_drake.humans.recorded import (
    BOX_LIFT_MAPPING,
    BOX_LIFT_MAPPING_FULL,
    BOX_LIFT_PREFIX,
    BOX_LIFT_TRANSFORM,
    CaptureTransform,
    MarkerData,
    RecordedMotion,
    box_lift_motion,
    box_lift_path,
    read_c3d,
    read_marker_csv,
    read_markers,
    write_c3d,
    write_marker_csv,
)
from erg_drake.humans.scripted import (
    Keyframe,
    ScriptedMotion,
    approach_retreat,
    min_jerk,
    min_jerk_duration,
    standing_human,
)
from erg_drake.humans.systems import HumanObstacleSource, HumanVisualizer

__all__ = [
    "BOX_LIFT_MAPPING", "BOX_LIFT_MAPPING_FULL", "BOX_LIFT_PREFIX", "BOX_LIFT_TRANSFORM",
    "CaptureTransform", "HumanLayout", "HumanModel", "HumanObstacleSource", "HumanVisualizer",
    "ISO13855_ARM_SPEED", "ISO13855_WALKING_SPEED", "KEY_POINTS", "KeyPointSample", "Keyframe",
    "MarkerData", "REQUIRED_KEY_POINTS", "RecordedMotion", "ScriptedMotion", "TRACKING_HELD",
    "TRACKING_LOST", "TRACKING_OK", "approach_retreat", "box_lift_motion", "box_lift_path",
    "conservative_margin", "human_layout", "human_obstacles", "human_primitives", "inflate",
    "inflate_rows", "min_jerk", "min_jerk_duration", "read_c3d", "read_marker_csv",
    "read_markers", "standing_human", "tracked_primitives", "write_c3d", "write_marker_csv",
]
