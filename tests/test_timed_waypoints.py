"""Timed waypoints from a plan: holds taken out, and the uniform stretch that keeps every limit."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import trajgen
from trajgen.planning.timed_waypoints import limit_stretch, stretch_to_limits, without_holds

Q = Rotation.from_rotvec([[0, 0, 0], [0, 0, 1.0], [0.8, 0, 1.0], [0.8, 0.6, 0.2]]).as_quat(scalar_first=True)


def test_without_holds_moves_later_times_back():
    q = np.vstack([Q[:2], Q[1:2], Q[2:]])  # waypoint 1 held from t = 1 to t = 1.5
    quats, times, labels = without_holds(q, [0.0, 1.0, 1.5, 2.5, 4.0], ["a", "b", "b (end)", "c", "d"])
    np.testing.assert_array_equal(quats, Q)
    np.testing.assert_allclose(times, [0.0, 1.0, 2.0, 3.5])
    assert labels == ["a", "b", "c", "d"]


def test_limit_stretch_follows_the_order_of_each_limit():
    info = {"limit_violations": {"max_angular_velocity": {"peak": 3.0, "limit": 2.0},
                                 "max_angular_acceleration": {"peak": 9.0, "limit": 1.0},
                                 "max_joint_jerk": {"peak": [1.0, 64.0, 2.0], "limit": [1.0, 1.0, 1.0]}}}
    assert limit_stretch(info) == pytest.approx(4.0)  # jerk 64× over: k = 64^(1/3) beats 9^(1/2), 1.5
    assert limit_stretch({}) == 1.0


@pytest.mark.parametrize("wrist", [None, "shipped"])
def test_stretched_times_keep_every_limit_on_the_samples(wrist):
    wrist = trajgen.load_wrist() if wrist else None
    times = np.array([0.0, 0.4, 0.8, 1.2])
    limits = dict(max_angular_velocity=1.0, max_angular_acceleration=4.0)
    fast = trajgen.plan(Q, times, rate=200, wrist=wrist, **limits)
    assert "limit_violations" in fast.info  # these times are too fast
    stretched, traj = stretch_to_limits(Q, times, rate=200, wrist=wrist, **limits)
    assert "limit_violations" not in traj.info and stretched[0] == 0.0
    assert np.linalg.norm(traj.omega, axis=1).max() <= 1.0 and np.linalg.norm(traj.alpha, axis=1).max() <= 4.0
    if wrist is not None:
        assert np.all(np.abs(traj.joint_velocity).max(axis=0) <= wrist.max_joint_velocity)
    # a uniform stretch: the same path, so the times keep their proportions
    np.testing.assert_allclose(stretched / stretched[-1], times / times[-1], rtol=1e-12)


def test_a_velocity_bound_stretch_is_the_peak_ratio():
    """ω scales by 1/k under t → k t, so with only a speed limit the stretch is peak / limit (to the margin
    and the sample grid)."""
    times = np.array([0.0, 0.5, 1.0, 1.5])
    peak = trajgen.plan(Q, times, rate=1000).info["peak_angular_velocity"]
    stretched, _ = stretch_to_limits(Q, times, rate=1000, max_angular_velocity=peak / 2)
    assert stretched[-1] / times[-1] == pytest.approx(2.0, rel=2e-3)


def test_times_that_keep_the_limits_are_returned_as_given():
    times = np.array([0.0, 5.0, 10.0, 15.0])
    stretched, traj = stretch_to_limits(Q, times, rate=100, max_angular_velocity=1.0, max_angular_acceleration=4.0)
    np.testing.assert_array_equal(stretched, times)
