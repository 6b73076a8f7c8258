"""Scripted motion: minimum-jerk keyframes and approach/retreat at a requested peak speed."""

import numpy as np
import pytest

from erg_drake.humans import (
    ISO13855_ARM_SPEED, ISO13855_WALKING_SPEED, Keyframe, ScriptedMotion, approach_retreat,
    min_jerk, min_jerk_duration, standing_human)

START = standing_human(shoulder=(0.9, 0.1, 0.6), facing=(-1.0, 0.0, 0.0))


def test_min_jerk_profile_by_hand():
    s, ds = min_jerk([0.0, 0.5, 1.0])
    np.testing.assert_array_equal(s, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(ds, [0.0, 1.875, 0.0])
    s, ds = min_jerk(0.25)
    assert s == pytest.approx(10 * 0.25**3 - 15 * 0.25**4 + 6 * 0.25**5)
    assert ds == pytest.approx(30 * 0.25**2 - 60 * 0.25**3 + 30 * 0.25**4)


def test_keyframes_are_hit_exactly_at_rest():
    rng = np.random.default_rng(3)
    frames = [Keyframe(t, {k: rng.normal(size=3) for k in START}) for t in (0.0, 0.37, 1.1, 2.0)]
    motion = ScriptedMotion(frames)
    sample = motion.sample([f.t for f in frames])
    for name in START:
        np.testing.assert_array_equal(sample.points[name], [f.points[name] for f in frames])
        np.testing.assert_array_equal(sample.velocities[name], 0.0)
    # Before the first and after the last keyframe the human stands still.
    early, late = motion.sample(-1.0), motion.sample(5.0)
    np.testing.assert_array_equal(early.points["wrist"], frames[0].points["wrist"])
    np.testing.assert_array_equal(late.points["wrist"], frames[-1].points["wrist"])
    assert np.all(sample.tracking_status == 0)


def test_velocities_are_the_derivative_of_positions():
    motion = approach_retreat(START, direction=(-1, 0.2, 0), distance=0.4, speed=1.0, hold=0.3)
    t = np.linspace(0.01, motion.time_range[1] - 0.01, 97)
    h = 1e-6
    sample = motion.sample(t)
    numeric = (motion.sample(t + h).points["wrist"] - motion.sample(t - h).points["wrist"]) / (2 * h)
    np.testing.assert_allclose(sample.velocities["wrist"], numeric, atol=1e-6)


@pytest.mark.parametrize("speed", [ISO13855_WALKING_SPEED, ISO13855_ARM_SPEED])
def test_peak_speed_equals_the_requested_speed(speed):
    distance = 0.5
    motion = approach_retreat(START, direction=(-1, 0, 0), distance=distance, speed=speed,
                              hold=0.2, t_start=0.3)
    duration = min_jerk_duration(distance, speed)
    assert duration == pytest.approx(1.875 * distance / speed)
    # The speed peaks mid-segment, on both legs.
    t_peak = np.array([0.3 + duration / 2, 0.3 + duration + 0.2 + duration / 2])
    peak = np.linalg.norm(motion.sample(t_peak).velocities["wrist"], axis=-1)
    np.testing.assert_allclose(peak, speed, rtol=1e-12)
    dense = np.linspace(*motion.time_range, 20001)
    assert np.linalg.norm(motion.sample(dense).velocities["head"], axis=-1).max() <= speed * (1 + 1e-12)
    arrived = motion.sample(0.3 + duration).points
    np.testing.assert_allclose(arrived["wrist"] - START["wrist"], [-distance, 0, 0], atol=1e-15)
    np.testing.assert_allclose(motion.sample(motion.time_range[1]).points["wrist"], START["wrist"])


def test_only_the_moving_key_points_move_and_retreat_can_differ():
    motion = approach_retreat(START, direction=(0, 0, -1), distance=0.2, speed=2.0, hold=0.0,
                              moving=("elbow", "wrist"), retreat_speed=0.5)
    t0, t1 = motion.time_range
    assert t1 == pytest.approx(1.875 * 0.2 / 2.0 + 1.875 * 0.2 / 0.5)
    s = motion.sample(np.linspace(t0, t1, 11))
    np.testing.assert_array_equal(s.points["shoulder"], np.broadcast_to(START["shoulder"], (11, 3)))
    assert np.ptp(s.points["wrist"][:, 2]) == pytest.approx(0.2)


@pytest.mark.parametrize("kwargs, problem", [
    (dict(distance=0.0), "distance"),
    (dict(speed=0.0), "peak_speed"),
    (dict(direction=(0, 0, 0)), "direction"),
    (dict(moving=("knee",)), "knee"),
])
def test_approach_retreat_rejects_bad_arguments(kwargs, problem):
    args = dict(direction=(1, 0, 0), distance=0.3, speed=1.0, hold=0.1) | kwargs
    with pytest.raises(ValueError, match=problem):
        approach_retreat(START, **args)


def test_keyframes_must_be_consistent():
    with pytest.raises(ValueError, match="does not follow"):
        ScriptedMotion([Keyframe(0.0, START), Keyframe(0.0, START)])
    with pytest.raises(ValueError, match="differ"):
        other = {k: START[k] for k in list(START)[:3]} | {"hand": [0, 0, 0]}
        ScriptedMotion([Keyframe(0.0, START), Keyframe(1.0, other)])
    with pytest.raises(ValueError, match="missing key point 'head'"):
        ScriptedMotion([Keyframe(0.0, {k: v for k, v in START.items() if k != "head"})])


def test_standing_human_faces_the_robot():
    p = standing_human(shoulder=(0.9, 0.1, 0.6), facing=(-1, 0, 0), torso=True)
    np.testing.assert_allclose(p["wrist"] - p["shoulder"], [-0.57, 0, 0])
    # Facing −x, the right shoulder is on +y: the head sits half a shoulder width towards −y.
    np.testing.assert_allclose(p["head"], [0.9, 0.1 - 0.19, 0.6 + 0.28])
    assert p["torso_bottom"][2] < p["torso_top"][2]


def test_one_time_sample_equals_the_vectorised_one():
    """sample(t) for a float t (the sources' per-tick path) against sample(array) at the same
    times, before the first keyframe, at keyframes, inside segments and after the last."""
    from erg_drake.humans import approach_retreat, standing_human

    motion = approach_retreat(standing_human(shoulder=(1.0, 0.1, 0.6), facing=(-1, 0, 0)),
                              direction=(-1, 0, 0), distance=0.4, speed=1.6, hold=0.3,
                              t_start=0.2)
    times = np.concatenate([[-1.0, 0.0, 0.2], np.linspace(0.2, 2.0, 97), [10.0],
                            [k.t for k in motion.keyframes]])
    vector = motion.sample(times)
    for i, t in enumerate(times):
        one = motion.sample(float(t))
        for name in motion.key_point_names:
            np.testing.assert_allclose(one.points[name], vector.points[name][i], rtol=0, atol=1e-12)
            np.testing.assert_allclose(one.velocities[name], vector.velocities[name][i], rtol=0,
                                       atol=1e-12)
            assert one.status[name] == vector.status[name][i] and one.age[name] == 0.0
