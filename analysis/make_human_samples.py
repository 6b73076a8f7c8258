"""Writes sample motion-capture files of a scripted arm approach, whose ground truth is known.

A person stands in front of the Panda (+x), facing it, right arm reaching forward, and
leans in along −x by 0.30 m with a minimum-jerk profile peaking at ISO 13855's arm speed
(2.0 m/s), holds, and leans back. The key points are turned into the markers that
the shipped box-lift mapping file reads
(diagrams/data/humans/upper_limb_box_lift.markers.yaml, without its name prefix): `ACRO_tip` at the shoulder,
`EPICl`/`EPICm` and `STYLr`/`STYLu` on either side of the elbow and the wrist, `T10` and
`T1` below the head on a vertical trunk axis (head = T1 + 0.25 m along T10 → T1). They are
expressed in a capture frame whose pose in the robot base is SAMPLE_TRANSFORM and sampled
at 100 Hz, then written as

    scripted_arm_approach.c3d   markers in mm (float32, as C3D stores them)
    scripted_arm_approach.csv   markers in m, exact decimal round trip

Deterministic: running it again writes the same files.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from erg_drake.humans import (
    CaptureTransform, ISO13855_ARM_SPEED, MarkerData, ScriptedMotion,
    approach_retreat, read_marker_mapping, standing_human, write_c3d, write_marker_csv)
from erg_drake.resources import diagrams_dir

SAMPLE_NAME = "scripted_arm_approach"
SAMPLE_RATE = 100.0  # [Hz]
SAMPLE_DURATION = 2.0  # [s]
# The capture frame in the robot base: a lab frame turned by 90° about z, origin elsewhere.
SAMPLE_TRANSFORM = CaptureTransform(rpy_deg=(0.0, 0.0, 90.0), xyz=(0.5, -1.0, 0.0))
SAMPLE_MAPPING = read_marker_mapping(
    diagrams_dir() / "data/humans/upper_limb_box_lift.markers.yaml").key_points
HEAD_ABOVE_T1 = 0.25  # [m], as in that mapping
T1_ABOVE_T10 = 0.30  # [m]
EPICONDYLE_HALF_WIDTH = 0.035  # [m]
STYLOID_HALF_WIDTH = 0.025  # [m]


def scripted_arm_approach() -> ScriptedMotion:
    """The ground truth: lean in 0.30 m at a 2.0 m/s peak from t = 0.5 s, hold 0.4 s, lean back."""
    start = standing_human(shoulder=(1.05, 0.10, 0.62), facing=(-1.0, 0.0, 0.0),
                           arm_direction=(-1.0, 0.0, -0.2))
    return approach_retreat(start, direction=(-1.0, 0.0, 0.0), distance=0.30,
                            speed=ISO13855_ARM_SPEED, hold=0.4, t_start=0.5)


def sample_times() -> np.ndarray:
    return np.arange(int(round(SAMPLE_DURATION * SAMPLE_RATE)) + 1) / SAMPLE_RATE


def synthetic_markers(motion: ScriptedMotion, times: np.ndarray,
                      transform: CaptureTransform = SAMPLE_TRANSFORM) -> MarkerData:
    """Markers placing `motion`'s key points under SAMPLE_MAPPING, in the capture frame [m]."""
    k = motion.key_points(times)
    up = np.array([0.0, 0.0, 1.0])
    lateral = np.array([0.0, 1.0, 0.0])  # the person's right (they face −x)
    t1 = k["head"] - HEAD_ABOVE_T1 * up
    robot = {
        "ACRO_tip": k["shoulder"],
        "EPICl": k["elbow"] + EPICONDYLE_HALF_WIDTH * lateral,
        "EPICm": k["elbow"] - EPICONDYLE_HALF_WIDTH * lateral,
        "STYLr": k["wrist"] + STYLOID_HALF_WIDTH * lateral,
        "STYLu": k["wrist"] - STYLOID_HALF_WIDTH * lateral,
        "T1": t1,
        "T10": t1 - T1_ABOVE_T10 * up,
    }
    names = tuple(robot)
    positions = np.stack([transform.inverse_apply(robot[n]) for n in names], axis=1)
    return MarkerData(times=times, names=names, positions=positions,
                      valid=np.ones(positions.shape[:2], bool), source="<synthetic>")


def write_samples(out_dir) -> dict[str, Path]:
    """Writes the C3D and CSV samples into `out_dir`; returns their paths by suffix."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    markers = synthetic_markers(scripted_arm_approach(), sample_times())
    paths = {"c3d": out_dir / f"{SAMPLE_NAME}.c3d", "csv": out_dir / f"{SAMPLE_NAME}.csv"}
    write_c3d(paths["c3d"], markers, rate=SAMPLE_RATE)
    write_marker_csv(paths["csv"], markers)
    return paths


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default = Path(__file__).resolve().parent.parent / "diagrams" / "data" / "humans"
    parser.add_argument("--out", type=Path, default=default, help=f"output folder (default {default})")
    args = parser.parse_args(argv)
    for path in write_samples(args.out).values():
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
