"""Timing from limits (``trajgen.planning.timing`` and ``plan`` without times).

Limits are checked on the very samples ``plan`` returns (what a controller would be sent), with relative
slack 1e-9 (the planner's own rescaling margin). The durations are compared with the trapezoid lower bound,
which no rest-to-rest motion through the same total angle can beat.
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat
from trajgen.planning.planner import plan
from trajgen.planning.timing import Limits, limit_ratios, rest_to_rest, time_waypoints, trapezoid_lower_bound
from trajgen.splines.hermite_spline import spherical_spline

from walks import random_walk_quats

W, A = 2.0, 5.0
SLACK = 1e-9


def assert_within_limits(traj, w_max, a_max):
    w = np.linalg.norm(traj.omega, axis=1).max()
    a = np.linalg.norm(traj.alpha, axis=1).max()
    assert w <= w_max * (1 + SLACK), f"|ω| = {w!r} > {w_max} (ratio {w / w_max!r})"
    assert a <= a_max * (1 + SLACK), f"|α| = {a!r} > {a_max} (ratio {a / a_max!r})"


# --------------------------------------------------------------------------- Limits, trapezoid bound
@pytest.mark.parametrize("w, a", [(0, 1), (1, 0), (-1, 1), (1, -2), (np.inf, 1), (1, np.nan), (None, 1)])
def test_limits_must_be_positive_and_finite(w, a):
    with pytest.raises(InputError):
        Limits(w, a)


def test_trapezoid_lower_bound_formulas():
    lim = Limits(2.0, 4.0)  # ω²/α = 1 rad is where the cruise phase starts
    # bang-bang (triangle): T = 2 √(Φ/α)
    assert trapezoid_lower_bound(0.25, lim) == pytest.approx(2 * np.sqrt(0.25 / 4.0), rel=1e-15)
    # trapezoid: accelerate ω/α, cruise, decelerate: T = Φ/ω + ω/α
    assert trapezoid_lower_bound(3.0, lim) == pytest.approx(3.0 / 2.0 + 2.0 / 4.0, rel=1e-15)
    # continuous at the switch, increasing in Φ
    assert trapezoid_lower_bound(1.0, lim) == pytest.approx(2 * np.sqrt(1.0 / 4.0), rel=1e-15)
    phis = np.linspace(0, 5, 101)
    vals = [trapezoid_lower_bound(p, lim) for p in phis]
    assert np.all(np.diff(vals) > 0)


def test_trapezoid_bound_is_the_time_of_the_bang_coast_bang_profile():
    """Independent: integrate the profile that saturates both limits and compare the angle covered."""
    lim = Limits(1.5, 2.0)
    for phi in (0.3, 1.125, 4.0):
        T = trapezoid_lower_bound(phi, lim)
        t = np.linspace(0, T, 200_001)
        speed = np.minimum.reduce([lim.max_angular_acceleration * t, lim.max_angular_acceleration * (T - t),
                                   np.full_like(t, lim.max_angular_velocity)])
        assert np.trapezoid(speed, t) == pytest.approx(phi, rel=1e-6)


# --------------------------------------------------------------------------- time_waypoints
def test_time_waypoints_basic():
    q, ang = random_walk_quats(12, seed=2, lo_deg=5, hi_deg=50)
    q = quat.align_signs(q)
    lim = Limits(W, A)
    times, info = time_waypoints(q, lim)
    assert times[0] == 0.0 and np.all(np.diff(times) > 0)
    assert info["duration_s"] == times[-1]
    assert info["total_angle_rad"] == pytest.approx(ang.sum(), rel=1e-12)
    assert info["lower_bound_s"] == pytest.approx(trapezoid_lower_bound(ang.sum(), lim), rel=1e-15)
    assert info["ratio_to_lower_bound"] == pytest.approx(times[-1] / info["lower_bound_s"], rel=1e-12)
    assert times[-1] >= info["lower_bound_s"]
    # feasible on the search grid by construction (scaled by max ρ), for the clamped rest-to-rest spline
    assert limit_ratios(spherical_spline(q, times, **rest_to_rest(4)), lim).max() <= 1 + 1e-9


def test_time_scaling_property_behind_the_search():
    """Scaling all times by k leaves the path and divides ω by k and α by k² (what ρ relies on)."""
    q, _ = random_walk_quats(9, seed=4, lo_deg=5, hi_deg=50)
    q = quat.align_signs(q)
    times = np.cumsum(np.r_[0, np.full(8, 0.7)])
    k = 1.7
    s1, s2 = spherical_spline(q, times), spherical_spline(q, k * times)
    u = np.linspace(0, times[-1], 777)
    a = s1.derivatives(u, 2)
    b = s2.derivatives(k * u, 2)
    np.testing.assert_allclose(b[0], a[0], atol=1e-12)
    np.testing.assert_allclose(b[1] * k, a[1], atol=1e-11)
    np.testing.assert_allclose(b[2] * k * k, a[2], atol=1e-10)
    lim = Limits(1.0, 1.0)
    r1, r2 = limit_ratios(s1, lim), limit_ratios(s2, lim)
    np.testing.assert_allclose(r2 * k, r1, rtol=1e-9)


# --------------------------------------------------------------------------- plan without times
def _walk_plan(seed):
    q, _ = random_walk_quats(50, seed=seed)
    return q, plan(q, None, rate=50, max_angular_velocity=W, max_angular_acceleration=A)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_untimed_50_waypoints_respect_limits(seed):
    _q, traj = _walk_plan(seed)
    assert np.all(np.isfinite(traj.as_array()))
    assert_within_limits(traj, W, A)


# Limits on the samples for a whole family of inputs (no single input pinned: which ones are hard depends on
# the timing search). Regression: the sample re-check used to stop over the limit or refuse feasible input.
SWEEP = [(rate, seed) for rate in (10, 50) for seed in range(15)]


def test_limits_hold_on_samples_sweep():
    bad = []
    for rate, seed in SWEEP:
        q, _ = random_walk_quats(12, seed=seed, lo_deg=5, hi_deg=60)
        try:
            traj = plan(q, None, rate=rate, max_angular_velocity=W, max_angular_acceleration=A)
        except InputError as exc:  # feasible (slower always works): refusing is a failure too
            bad.append((rate, seed, str(exc)))
            continue
        w = np.linalg.norm(traj.omega, axis=1).max() / W
        a = np.linalg.norm(traj.alpha, axis=1).max() / A
        if max(w, a) > 1 + SLACK:
            bad.append((rate, seed, w, a))
    assert not bad, bad


@pytest.mark.parametrize("seed", [0, 1])
def test_untimed_50_waypoints_shape_and_bound(seed):
    q, traj = _walk_plan(seed)
    info = traj.info
    timing = info["timing"]
    assert {"ratio_to_lower_bound", "lower_bound_s", "duration_s"} <= timing.keys()
    times = np.asarray(info["waypoint_times"])
    assert len(times) == len(q) and times[0] == 0 and np.all(np.diff(times) > 0)
    # duration at least the trapezoid bound of the waypoints' total angle (any path through them is longer)
    angle = quat.rotation_angle(q[:-1], q[1:]).sum()
    bound = trapezoid_lower_bound(angle, Limits(W, A))
    assert timing["lower_bound_s"] >= bound * (1 - 1e-12)
    assert info["duration_s"] >= timing["lower_bound_s"]
    assert timing["ratio_to_lower_bound"] >= 1.0
    assert info["duration_s"] == pytest.approx(times[-1], rel=1e-12)
    # rest to rest, unit norm, and ω continuous on the samples: |Δω| ≤ h·max|α| (mean value theorem;
    # the sampled max of α underestimates the true one by O(h·jerk), 10 % covers it)
    h = 1 / 50
    assert np.abs(traj.omega[[0, -1]]).max() <= 1e-12 and np.abs(traj.alpha[[0, -1]]).max() <= 1e-12
    assert np.abs(np.linalg.norm(traj.q, axis=1) - 1).max() <= 1e-12
    a_max = np.linalg.norm(traj.alpha, axis=1).max()
    assert np.linalg.norm(np.diff(traj.omega, axis=0), axis=1).max() <= 1.1 * h * a_max


def test_untimed_passes_the_waypoints():
    """The samples pass every waypoint: at 1 kHz the nearest sample is within 0.5 ms of its planned time."""
    q, _ = random_walk_quats(6, seed=5, lo_deg=10, hi_deg=50)
    traj = plan(q, None, rate=1000, max_angular_velocity=W, max_angular_acceleration=A)
    times = np.asarray(traj.info["waypoint_times"])
    k = np.rint(times * 1000).astype(int)
    # the nearest sample is within 0.5 ms of the waypoint time: angle ≤ 0.5e-3 · max|ω|
    w_max = np.linalg.norm(traj.omega, axis=1).max()
    assert np.all(quat.rotation_angle(traj.q[k], q) <= 0.5e-3 * w_max * (1 + 1e-6) + 1e-12)


def test_reported_ratio_matches_the_planned_duration():
    bad = []
    for seed in range(6):
        _, traj = _walk_plan(seed)
        timing, duration = traj.info["timing"], traj.info["duration_s"]
        ratio = duration / timing["lower_bound_s"]
        if abs(timing["duration_s"] - duration) > 1e-12 * duration or abs(timing["ratio_to_lower_bound"] - ratio) \
                > 1e-12 * ratio:
            bad.append((seed, timing["duration_s"], duration, timing["ratio_to_lower_bound"], ratio))
    assert not bad, bad


@pytest.mark.parametrize("rate", [20, 200])
def test_two_waypoints_single_axis_near_the_bound(rate):
    """One rotation about a fixed axis: limits hold and the duration is within 2× the trapezoid bound."""
    q = Rotation.from_rotvec([[0, 0, 0], [0, 0, 2.5]]).as_quat(scalar_first=True)
    traj = plan(q, None, rate=rate, max_angular_velocity=1.0, max_angular_acceleration=2.0)
    assert_within_limits(traj, 1.0, 2.0)
    bound = trapezoid_lower_bound(2.5, Limits(1.0, 2.0))
    assert bound <= traj.info["duration_s"] <= 2 * bound
    np.testing.assert_allclose(traj.omega[:, :2], 0, atol=1e-12)


def hold_runs(traj, point):
    """Sample times where the trajectory sits exactly (1e-12) at ``point``: (first, last) of each run."""
    at = quat.rotation_angle(traj.q, point) <= 1e-12
    idx = np.flatnonzero(at)
    if not len(idx):
        return []
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.r_[idx[0], idx[breaks + 1]]
    ends = np.r_[idx[breaks], idx[-1]]
    return [(traj.t[a], traj.t[b], a, b) for a, b in zip(starts, ends, strict=True)]


def test_dwell_dict_holds_still():
    q = Rotation.from_rotvec([[0, 0, 0], [0.8, 0, 0], [0.8, 0.9, 0], [0, 0.9, 0.4]]).as_quat(scalar_first=True)
    rate = 100
    traj = plan(q, None, rate=rate, max_angular_velocity=W, max_angular_acceleration=A, dwell={1: 0.5, 2: 0.25})
    for i, d in ((1, 0.5), (2, 0.25)):
        runs = hold_runs(traj, q[i])
        assert len(runs) == 1
        t0, t1, a, b = runs[0]
        assert t1 - t0 >= d - 2 / rate
        assert np.abs(traj.omega[a:b + 1]).max() <= 1e-12
        assert np.abs(traj.alpha[a:b + 1]).max() <= 1e-12
    timing = traj.info["timing"]
    assert timing["lower_bound_s"] >= 0.75  # the holds count towards the bound
    assert traj.info["duration_s"] >= timing["lower_bound_s"]
    assert np.linalg.norm(traj.omega, axis=1).max() <= W * (1 + SLACK)


def test_dwell_dict_holds_exactly_the_given_time():
    """The hold lasts the dwell: at 1 kHz the run of samples at the waypoint spans d − 2 ms … d."""
    bad = []
    for seed in range(4):
        q, _ = random_walk_quats(4, seed=seed, lo_deg=20, hi_deg=60)
        q = quat.align_signs(q)
        traj = plan(q, None, rate=1000, max_angular_velocity=1.0, max_angular_acceleration=2.0, dwell={1: 0.5})
        runs = hold_runs(traj, q[1])
        span = runs[0][1] - runs[0][0] if len(runs) == 1 else None
        if span is None or not 0.5 - 2e-3 - 1e-9 <= span <= 0.5 + 1e-9:
            bad.append((seed, runs))
    assert not bad, bad


@pytest.mark.parametrize("dwell", [{1: -1.0}, {1: np.inf}])
def test_bad_dwell(dwell):
    q = Rotation.from_rotvec([[0, 0, 0], [0.5, 0, 0], [0.5, 0.7, 0]]).as_quat(scalar_first=True)
    with pytest.raises(InputError, match="dwell"):
        plan(q, None, rate=10, max_angular_velocity=1.0, max_angular_acceleration=1.0, dwell=dwell)


@pytest.mark.parametrize("w, a", [(0.0, 1.0), (-1.0, 1.0), (1.0, 0.0), (1.0, np.nan)])
def test_bad_limits_through_plan(w, a):
    q = Rotation.from_rotvec([[0, 0, 0], [0.5, 0, 0]]).as_quat(scalar_first=True)
    with pytest.raises(InputError):
        plan(q, None, rate=10, max_angular_velocity=w, max_angular_acceleration=a)


def test_untimed_boundary_rates_are_kept_or_rejected():
    """Boundary rates with a plan from limits are either honoured or refused, never silently dropped."""
    for seed in range(6):
        q, _ = random_walk_quats(8, seed=seed, lo_deg=5, hi_deg=40)
        try:
            traj = plan(q, None, rate=50, max_angular_velocity=W, max_angular_acceleration=A,
                        start_velocity=[0.2, 0, 0], start_acceleration=[0, 0.3, 0])
        except InputError:
            continue
        np.testing.assert_allclose(traj.omega[0], [0.2, 0, 0], atol=1e-12)
        np.testing.assert_allclose(traj.alpha[0], [0, 0.3, 0], atol=1e-12)
