"""Recorded motion: C3D/CSV readers, marker mapping, interpolation, gaps and bad input."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from erg_drake.errors import InputError
from erg_drake.humans import (
    CaptureTransform, HumanModel, MarkerData, RecordedMotion, TRACKING_HELD,
    TRACKING_LOST, TRACKING_OK, read_c3d, read_marker_mapping, read_marker_csv, read_markers,
    tracked_primitives,
    write_c3d, write_marker_csv)
from erg_drake.humans.recorded import marker_validity
from erg_drake.resources import diagrams_dir
from erg_drake.schema import HumanConfig
from schema_defaults import human_model

HOLD_TIME = HumanConfig().hold_time  # [s] a scenario's default

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data" / "humans"
SHIPPED = ROOT / "diagrams" / "data" / "humans"
IDENTITY = {k: k for k in ("shoulder", "elbow", "wrist", "head")}


def load_generator():
    path = ROOT / "analysis" / "make_human_samples.py"
    spec = importlib.util.spec_from_file_location("make_human_samples", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def generator():
    return load_generator()


@pytest.fixture(scope="module")
def samples(generator, tmp_path_factory):
    return generator.write_samples(tmp_path_factory.mktemp("humans"))


def test_generator_is_deterministic_and_matches_the_shipped_files(samples):
    """The shipped samples are what the generator writes: the same markers and frames, the
    same numbers to rounding (their last printed digit may differ from one machine's libm
    to another's, and a C3D stores float32 millimetres: 0.1 µm is a few of their ulps)."""
    for path in samples.values():
        fresh, shipped = read_markers(path), read_markers(SHIPPED / path.name)
        assert fresh.names == shipped.names, path.name
        np.testing.assert_array_equal(fresh.valid, shipped.valid, err_msg=path.name)
        np.testing.assert_allclose(fresh.times, shipped.times, rtol=0, atol=1e-12)
        np.testing.assert_allclose(fresh.positions, shipped.positions, rtol=0, atol=1e-7,
                                   err_msg=path.name)


def test_csv_round_trip_is_exact(generator, samples):
    truth = generator.scripted_arm_approach()
    times = generator.sample_times()
    written = generator.synthetic_markers(truth, times)
    read = read_marker_csv(samples["csv"])
    assert read.names == written.names
    np.testing.assert_array_equal(read.times, times)
    np.testing.assert_array_equal(read.positions, written.positions)
    motion = RecordedMotion(read, generator.SAMPLE_MAPPING, transform=generator.SAMPLE_TRANSFORM,
                            hold_time=HOLD_TIME)
    sample, expected = motion.sample(times), truth.key_points(times)
    for name in expected:
        np.testing.assert_allclose(sample.points[name], expected[name], rtol=0, atol=1e-9)
    assert np.all(sample.tracking_status == TRACKING_OK)


def test_c3d_round_trip_matches_the_stored_float32_millimetres(generator, samples):
    truth = generator.scripted_arm_approach()
    times = generator.sample_times()
    written = generator.synthetic_markers(truth, times)
    read = read_c3d(samples["c3d"])
    assert read.names == written.names
    np.testing.assert_allclose(read.times, times, rtol=0, atol=1e-12)
    # C3D stores float32 millimetres: compare with exactly those values.
    stored = (written.positions * 1000.0).astype(np.float32).astype(float) * 1e-3
    np.testing.assert_allclose(read.positions, stored, rtol=0, atol=1e-9)
    # Against the ground truth the float32 rounding (< 1.2e-4 mm at 2 m) is what remains.
    motion = RecordedMotion(read, generator.SAMPLE_MAPPING, transform=generator.SAMPLE_TRANSFORM,
                            hold_time=HOLD_TIME)
    sample, expected = motion.sample(read.times), truth.key_points(times)
    for name in expected:
        np.testing.assert_allclose(sample.points[name], expected[name], rtol=0, atol=1e-6)


def test_interpolation_is_linear_between_frames_and_exact_at_them():
    times = np.array([0.0, 0.01, 0.02])
    positions = np.zeros((3, 4, 3))
    positions[:, :, 0] = np.array([0.0, 1.0, 3.0])[:, None] + np.arange(4)
    data = MarkerData(times=times, names=tuple(IDENTITY), positions=positions, valid=np.ones((3, 4)))
    motion = RecordedMotion(data, IDENTITY, hold_time=HOLD_TIME)
    s = motion.sample([0.0, 0.005, 0.01, 0.015, 0.02, 0.5])
    np.testing.assert_allclose(s.points["elbow"][:, 0], [1.0, 1.5, 2.0, 3.0, 4.0, 4.0], atol=1e-12)
    np.testing.assert_array_equal(s.points["elbow"][[0, 2, 4], 0], [1.0, 2.0, 4.0])
    # Velocities are right derivatives: the segment starting at a frame; none after the end.
    np.testing.assert_allclose(s.velocities["elbow"][:, 0], [100.0, 100.0, 200.0, 200.0, 0.0, 0.0])


def test_transform_wrist_offset_and_offset_along():
    times = np.array([0.0])
    markers = {"S": [0.0, 0.0, 0.0], "E": [0.3, 0.0, 0.0], "F": [0.4, 0.0, 0.0],
               "A": [0.0, 0.0, 0.5], "B": [0.0, 0.0, 1.0]}
    data = MarkerData(times=times, names=tuple(markers), positions=[list(markers.values())],
                      valid=np.ones((1, 5)))
    mapping = {"shoulder": "S", "elbow": "E", "wrist": "F",
               "head": {"from": ["A", "B"], "offset_along": ["A", "B"], "distance": 0.2}}
    transform = CaptureTransform(rpy_deg=(0.0, 0.0, 90.0), xyz=(1.0, 2.0, 3.0))
    # Merckaert et al. §V-E: the forearm marker F sits 0.1 m before the wrist, along elbow → F.
    motion = RecordedMotion(data, mapping, transform=transform, wrist_offset=0.15,
                            hold_time=HOLD_TIME)
    p = motion.key_points(0.0)
    np.testing.assert_allclose(p["elbow"], [1.0, 2.3, 3.0], atol=1e-12)  # x → y under yaw 90°
    np.testing.assert_allclose(p["wrist"], [1.0, 2.55, 3.0], atol=1e-12)
    np.testing.assert_allclose(p["head"], [1.0, 2.0, 3.0 + 0.75 + 0.2], atol=1e-12)
    np.testing.assert_allclose(transform.inverse_apply(transform.apply(p["head"])), p["head"])


def _gap_data():
    """Four markers at 100 Hz for 0.3 s; the wrist is missing from 0.05 to 0.19 s and the
    head for the first three frames."""
    times = np.arange(31) / 100.0
    positions = np.zeros((31, 4, 3))
    positions[:, 0] = [0.8, 0.1, 0.6]
    positions[:, 1] = [0.55, 0.1, 0.55]
    positions[:, 2, 0] = 0.3 - times
    positions[:, 2, 1:] = [0.1, 0.5]
    positions[:, 3] = [0.9, -0.09, 0.9]
    valid = np.ones((31, 4), bool)
    valid[5:20, 2] = False
    valid[:3, 3] = False
    return MarkerData(times=times, names=tuple(IDENTITY), positions=positions, valid=valid)


@pytest.mark.parametrize("suffix", ["csv", "c3d"])
def test_gaps_read_back_from_both_formats(tmp_path, suffix):
    data = _gap_data()
    path = tmp_path / f"gap.{suffix}"
    (write_marker_csv if suffix == "csv" else write_c3d)(path, data)
    read = (read_marker_csv if suffix == "csv" else read_c3d)(path)
    np.testing.assert_array_equal(read.valid, data.valid)
    assert np.all(np.isnan(read.positions[~read.valid]))
    np.testing.assert_allclose(read.positions[read.valid], data.positions[data.valid], atol=1e-7)


def test_gap_is_held_then_lost_and_conservative_from_its_first_frame():
    motion = RecordedMotion(_gap_data(), IDENTITY, hold_time=0.1)
    model = human_model(speed_bound=2.0)
    t = np.array([0.04, 0.045, 0.05, 0.14, 0.15, 0.19, 0.2])
    s = motion.sample(t)
    np.testing.assert_array_equal(s.status["wrist"], [0, 1, 1, 1, 2, 2, 0])
    np.testing.assert_allclose(s.age["wrist"], [0.0, 0.005, 0.01, 0.10, 0.11, 0.15, 0.0], atol=1e-12)
    # Held and lost values are the last valid one (0.04 s); tracked again at 0.20 s.
    np.testing.assert_allclose(s.points["wrist"][:-1, 0], 0.26)
    assert s.points["wrist"][-1, 0] == pytest.approx(0.10)
    spheres, cylinders, status = tracked_primitives(s, model)
    assert spheres.shape == (7, 1, 4) and cylinders.shape == (7, 2, 7)  # never an empty human
    np.testing.assert_allclose(cylinders[:, 1, 6], 0.05 + 2.0 * s.age["wrist"])
    np.testing.assert_array_equal(cylinders[:, 0, 6], 0.05)  # upper arm unaffected
    np.testing.assert_array_equal(s.tracking_status, [0, 1, 1, 1, 2, 2, 0])
    np.testing.assert_array_equal(status[:, 2], [TRACKING_OK, TRACKING_HELD, TRACKING_HELD,
                                                 TRACKING_HELD, TRACKING_LOST, TRACKING_LOST, TRACKING_OK])


def test_gap_at_the_start_uses_the_first_valid_value():
    s = RecordedMotion(_gap_data(), IDENTITY, hold_time=0.02).sample([0.0, 0.01, 0.02, 0.03])
    np.testing.assert_array_equal(s.status["head"],
                                  [TRACKING_LOST, TRACKING_HELD, TRACKING_HELD, TRACKING_OK])
    np.testing.assert_allclose(s.age["head"], [0.03, 0.02, 0.01, 0.0], atol=1e-12)
    np.testing.assert_allclose(s.points["head"], np.broadcast_to([0.9, -0.09, 0.9], (4, 3)))


def test_missing_marker_means_nan_or_negative_residual_or_zeros():
    points = np.array([[1.0, 2.0, 3.0], [np.nan, 2.0, 3.0], [0.0, 0.0, 0.0], [1.0, 2.0, 3.0]])
    residuals = np.array([0.5, 0.0, 0.0, -1.0])
    np.testing.assert_array_equal(marker_validity(points, residuals), [True, False, False, False])
    np.testing.assert_array_equal(marker_validity(points, residuals, zeros_are_gaps=False),
                                  [True, False, True, False])


def message(path, field, problem):
    return f"{path}: {field}: {problem}"


@pytest.mark.parametrize("name, field, problem", [
    ("time_backwards.csv", "line 12", "time goes backwards (0.31 after 0.32) for marker elbow"),
    ("missing_column.csv", "line 1", "missing column 'z' (expected the header time,marker,x,y,z)"),
    ("unknown_column.csv", "line 1", "unknown column 'residual' (expected the header time,marker,x,y,z)"),
    ("nan_value.csv", "line 4", "y is nan (a gap is a missing row, not a NaN)"),
    ("not_a_number.csv", "line 3", "x: not a number 'abc'"),
    ("wrong_field_count.csv", "line 3", "expected 5 fields, got 4"),
    ("repeated_time.csv", "line 4", "time 0.01 repeats line 3 for marker shoulder"),
])
def test_bad_csv_gives_one_line_naming_file_line_and_problem(name, field, problem):
    path = DATA / name
    with pytest.raises(InputError) as error:
        RecordedMotion.from_file(path, IDENTITY, hold_time=HOLD_TIME)
    assert str(error.value) == message(path, field, problem)
    assert "\n" not in str(error.value)


def test_header_only_and_missing_file(tmp_path):
    with pytest.raises(InputError, match="header_only.csv: no data rows$"):
        read_marker_csv(DATA / "header_only.csv")
    for suffix in ("csv", "c3d"):
        missing = tmp_path / f"nothing.{suffix}"
        with pytest.raises(InputError) as error:
            RecordedMotion.from_file(missing, IDENTITY, hold_time=HOLD_TIME)
        assert str(error.value) == f"{missing}: file not found"


@pytest.mark.parametrize("mapping, field, problem", [
    (dict(IDENTITY, elbow=["elbow", "EPICx"]), "mapping.elbow", "unknown marker 'EPICx' (the file has 4: "
                                                                "shoulder, elbow, wrist, head)"),
    (dict(IDENTITY, head={"from": "head", "offset_along": ["elbow"], "distance": 0.1}),
     "mapping.head.offset_along", "expected [from, to] (two markers or lists), got ['elbow']"),
    (dict(IDENTITY, head={"from": "head", "along": 1}), "mapping.head.along",
     "unknown key (known: distance, from, offset_along)"),
    ({k: v for k, v in IDENTITY.items() if k != "wrist"}, "mapping",
     "missing key point 'wrist' (required: head, shoulder, elbow, wrist)"),
    (dict(IDENTITY, knee="elbow"), "mapping", "unknown key point 'knee' (known: head, shoulder, "
                                              "elbow, wrist, hand, torso_top, torso_bottom, "
                                              "left_shoulder, left_elbow, left_wrist, left_hand)"),
])
def test_bad_mapping_names_the_file_and_field(mapping, field, problem):
    path = DATA / "good.csv"
    with pytest.raises(InputError) as error:
        RecordedMotion.from_file(path, mapping, hold_time=HOLD_TIME)
    assert str(error.value) == message(path, field, problem)


def test_good_csv_loads():
    motion = RecordedMotion.from_file(DATA / "good.csv", IDENTITY, hold_time=HOLD_TIME)
    assert motion.time_range == (0.0, 0.02)
    np.testing.assert_allclose(motion.key_points(0.015)["wrist"], [0.27, 0.1, 0.5])


def box_lift_motion():
    """The shipped trial as box_lift_erg_hold.yaml places it in front of the robot."""
    mapping = read_marker_mapping(diagrams_dir() / "data/humans/upper_limb_box_lift.markers.yaml")
    return RecordedMotion.from_file(
        diagrams_dir() / "data/humans/upper_limb_box_lift.c3d", mapping.key_points,
        marker_prefix=mapping.marker_prefix, transform=CaptureTransform(xyz=(0.10, -0.35, 0.0)),
        hold_time=HOLD_TIME)


def test_real_trial_gives_finite_key_points_for_most_frames():
    motion = box_lift_motion()
    assert motion.key_point_names == ("shoulder", "elbow", "wrist", "head")
    assert len(motion.times) == 580 and motion.time_range == pytest.approx((0.0, 5.79))
    valid = np.all(np.stack(list(motion.frame_valid.values())), axis=0)
    assert valid.mean() > 0.94  # STYLu (wrist) is occluded for 29 of 580 frames
    sample = motion.sample(motion.times)
    assert all(np.all(np.isfinite(p)) for p in sample.points.values())
    assert np.mean(sample.tracking_status == TRACKING_OK) > 0.94
    assert 0 < np.sum(sample.tracking_status == TRACKING_LOST) < 10
    # README figures: the wrist peaks near 1.7 m/s, the head moves slowly.
    speed = {k: np.linalg.norm(v, axis=-1).max() for k, v in sample.velocities.items()}
    assert 1.4 < speed["wrist"] < 2.0 and speed["head"] < 0.6
    # In the robot frame the wrist sweeps the space in front of the Panda.
    wrist = motion.frame_points["wrist"]
    assert 0.2 < np.nanmin(wrist[:, 0]) < 0.3 and np.nanmax(wrist[:, 2]) > 0.9


@pytest.mark.parametrize("text, field, problem", [
    ("- a\n", "", "expected a mapping with key_points (and marker_prefix)"),
    ("key_points: {}\n", "key_points", "expected a mapping from key points to markers"),
    ("key_points: {head: a}\nprefix: x\n", "prefix", "unknown key (known: key_points, marker_prefix)"),
    ("key_points: {head: a}\nmarker_prefix: 3\n", "marker_prefix", "expected a string, got 3"),
    ("key_points: [\n", "", "YAML syntax error: line"),
])
def test_bad_mapping_file_names_the_file_and_field(text, field, problem, tmp_path):
    path = tmp_path / "m.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as error:
        read_marker_mapping(path)
    assert str(error.value).startswith(str(InputError(path, field, problem))), error.value


def test_a_c3d_cut_short_is_an_error_naming_how_much_it_holds(tmp_path):
    """ezc3d reads a truncated file's whole frames without a word (and shortens its parsed
    header to match); the header's own words say how many frames were written."""
    from erg_drake.errors import InputError
    from erg_drake.humans.recorded import read_c3d
    from erg_drake.resources import diagrams_dir
    whole = diagrams_dir() / "data" / "humans" / "upper_limb_box_lift.c3d"
    assert len(read_c3d(whole).times) == 580
    cut = tmp_path / "cut.c3d"
    cut.write_bytes(whole.read_bytes()[:1_125_000])
    with pytest.raises(InputError, match=r"cut\.c3d: truncated: 288 of the 580 frames"):
        read_c3d(cut)
