"""Timing from limits (``trajgen.planning.timing`` and ``plan`` without times).

Limits are checked on the very samples ``plan`` returns (what a controller would be sent), with relative
slack 1e-9 (the planner's own rescaling margin). The durations are compared with the trapezoid and double-S
lower bounds, which no rest-to-rest motion through the same total angle can beat; the double-S formula is
checked against an independent integration of its jerk profile.
"""

import math
from fractions import Fraction

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat
from trajgen.planning.double_s import double_s, double_s_duration
from trajgen.planning.planner import plan, plan_spline
from trajgen.planning.retimed import RetimedSpline
from trajgen.planning.speed_profile import Bounds, SpeedProfile, constraints, time_optimal_profile
from trajgen.planning.time_law import TimeLaw
from trajgen.planning.timing import Limits, geometric_path, path_rates, trapezoid_lower_bound

from walks import random_walk_quats

W, A = 2.0, 5.0
SLACK = 1e-9


def assert_within_limits(traj, w_max, a_max):
    w = np.linalg.norm(traj.omega, axis=1).max()
    a = np.linalg.norm(traj.alpha, axis=1).max()
    assert w <= w_max * (1 + SLACK), f"|ω| = {w!r} > {w_max} (ratio {w / w_max!r})"
    assert a <= a_max * (1 + SLACK), f"|α| = {a!r} > {a_max} (ratio {a / a_max!r})"


# --------------------------------------------------------------------------- Limits, trapezoid bound
@pytest.mark.parametrize("w, a, j", [(0, 1, None), (1, 0, None), (-1, 1, None), (1, -2, None), (np.inf, 1, None),
                                     (1, np.nan, None), (None, 1, None), (1, 1, 0), (1, 1, -3), (1, 1, np.inf)])
def test_limits_must_be_positive_and_finite(w, a, j):
    with pytest.raises(InputError):
        Limits(w, a, j)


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
# the timing search). The sample re-check must end within the limits and never refuse feasible input.
SWEEP = [(rate, seed) for rate in (10, 50) for seed in range(8)]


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
    assert {"ratio_to_lower_bound", "lower_bound", "duration"} <= timing.keys()
    times = np.asarray(info["waypoint_times"])
    assert len(times) == len(q) and times[0] == 0 and np.all(np.diff(times) > 0)
    # duration at least the trapezoid bound of the waypoints' total angle (any path through them is longer)
    angle = quat.rotation_angle(q[:-1], q[1:]).sum()
    bound = trapezoid_lower_bound(angle, Limits(W, A))
    assert timing["lower_bound"] >= bound * (1 - 1e-12)
    assert info["duration"] >= timing["lower_bound"]
    assert timing["ratio_to_lower_bound"] >= 1.0
    assert info["duration"] == pytest.approx(times[-1], rel=1e-12)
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
    for seed in range(3):
        _, traj = _walk_plan(seed)
        timing, duration = traj.info["timing"], traj.info["duration"]
        ratio = duration / timing["lower_bound"]
        if abs(timing["duration"] - duration) > 1e-12 * duration or abs(timing["ratio_to_lower_bound"] - ratio) \
                > 1e-12 * ratio:
            bad.append((seed, timing["duration"], duration, timing["ratio_to_lower_bound"], ratio))
    assert not bad, bad


@pytest.mark.parametrize("rate", [20, 200])
def test_two_waypoints_single_axis_near_the_bound(rate):
    """One rotation about a fixed axis: limits hold, and the duration is the double-S optimum under the jerk
    limit the control rate implies (j = 0.09 α_max · rate), to 1e-5 (the check on the samples)."""
    q = Rotation.from_rotvec([[0, 0, 0], [0, 0, 2.5]]).as_quat(scalar_first=True)
    traj = plan(q, None, rate=rate, max_angular_velocity=1.0, max_angular_acceleration=2.0)
    assert_within_limits(traj, 1.0, 2.0)
    bound = trapezoid_lower_bound(2.5, Limits(1.0, 2.0))
    best = double_s_duration(2.5, 1.0, 2.0, 0.09 * 2.0 * rate)
    assert bound < best <= traj.info["duration"] <= best * (1 + 1e-5)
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
    assert timing["lower_bound"] >= 0.75  # the holds count towards the bound
    assert traj.info["duration"] >= timing["lower_bound"]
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


def test_untimed_boundary_rates_are_refused():
    """A plan from limits goes from rest to rest: boundary rates are refused with one line, never dropped."""
    for seed in range(3):
        q, _ = random_walk_quats(8, seed=seed, lo_deg=5, hi_deg=40)
        with pytest.raises(InputError, match="rest to rest"):
            plan(q, None, rate=50, max_angular_velocity=W, max_angular_acceleration=A,
                 start_velocity=[0.2, 0, 0], start_acceleration=[0, 0.3, 0])


# --------------------------------------------------------------------------- the double-S bound
def _integrate_seven_segments(ds, jerk):
    """End position, speed, acceleration and the peaks of the seven-segment profile of ``ds``, integrated
    exactly segment by segment (constant jerk: cubic position)."""
    tj, ta, T = ds.jerk_time, ds.accel_time, ds.duration
    durations = [tj, ta - 2 * tj, tj, T - 2 * ta, tj, ta - 2 * tj, tj]
    jerks = [jerk, 0, -jerk, 0, -jerk, 0, jerk]
    assert min(durations) >= -1e-12 * T
    p = v = a = 0.0
    peak_v = peak_a = 0.0
    for d, j in zip(durations, jerks, strict=True):
        d = max(d, 0.0)
        p, v, a = p + v * d + a * d * d / 2 + j * d**3 / 6, v + a * d + j * d * d / 2, a + j * d
        # speed peaks where a = 0 and a is linear per segment: both are extreme at segment ends
        peak_v, peak_a = max(peak_v, abs(v)), max(peak_a, abs(a))
    return p, v, a, peak_v, peak_a


@pytest.mark.parametrize("phi, v, a, j", [(np.pi / 2, 2, 5, 50), (np.pi / 2, 2, 5, 5), (3.49, 2, 5, 20),
                                          (0.05, 2, 5, 50), (10, 1, 10, 20), (2.0, 3, 2, 1000), (0.3, 0.2, 5, 3)])
def test_double_s_profile_reaches_the_angle_at_rest_within_limits(phi, v, a, j):
    ds = double_s(phi, v, a, j)
    p, v_end, a_end, peak_v, peak_a = _integrate_seven_segments(ds, j)
    assert p == pytest.approx(phi, rel=1e-12)
    assert abs(v_end) <= 1e-12 * v and abs(a_end) <= 1e-12 * a
    assert peak_v <= v * (1 + 1e-12) and peak_a <= a * (1 + 1e-12)
    assert peak_v == pytest.approx(ds.peak_velocity, rel=1e-12)
    assert peak_a == pytest.approx(ds.peak_acceleration, rel=1e-12)
    # optimal: some limit binds (speed, acceleration, or the jerk all the way: no coasting at partial a)
    assert (peak_v >= v * (1 - 1e-12) or peak_a >= a * (1 - 1e-12)
            or ds.accel_time == pytest.approx(2 * ds.jerk_time, rel=1e-12))


def test_double_s_tends_to_the_trapezoid_and_is_increasing():
    lim = Limits(2.0, 5.0)
    for phi in (0.2, 1.0, 5.0):
        assert double_s_duration(phi, 2.0, 5.0, 1e9) == pytest.approx(trapezoid_lower_bound(phi, lim), abs=1e-8)
        assert double_s_duration(phi, 2.0, 5.0, 50.0) >= trapezoid_lower_bound(phi, lim)
    phis = np.linspace(1e-3, 6, 400)
    assert np.all(np.diff([double_s_duration(p, 2.0, 5.0, 20.0) for p in phis]) > 0)


# --------------------------------------------------------------------------- speed profile and time law
def _geodesic_path(angle=np.pi / 2, points=2):
    rv = np.outer(np.linspace(0, angle, points), [0.0, 0.0, 1.0])
    return geometric_path(Rotation.from_rotvec(rv).as_quat(scalar_first=True))


def test_speed_profile_on_a_geodesic_is_the_trapezoid():
    """Time-optimal timing does not depend on the parametrisation: along a geodesic, bang-coast-bang."""
    path, point_u = _geodesic_path()
    u = np.linspace(point_u[0], point_u[-1], 4001)
    profile = time_optimal_profile(path_rates(path, u), Bounds(W, A))
    assert profile.duration == pytest.approx(trapezoid_lower_bound(np.pi / 2, Limits(W, A)), rel=2e-3)
    assert profile.x[0] == 0 and profile.x[-1] == 0


def _passes_by_loops(prepared, cap):
    """K and x of the two passes as plain loops, down the grid and back up, from the sweep's terms."""
    s = prepared.sweep
    capl = np.concatenate([np.minimum(cap[:-1], s.static), cap[-1:]])
    n = len(capl) - 1
    big_k, x = np.zeros(n + 1), np.zeros(n + 1)
    for j in range(n - 1, -1, -1):
        rising, m, qa, cc, mmr, g2, ccgr, *linear = (a[j] for a in s.back)
        k, best = big_k[j + 1], capl[j]
        disc = cc * (mmr - g2 * k * k + ccgr)
        if rising and disc >= 0:
            best = min(best, (m * k + math.sqrt(disc)) / qa)
        best = min(best, *((k + he) / slope for he, slope in zip(linear[::2], linear[1::2], strict=True)))
        big_k[j] = max(best, 0.0)
    for j in range(n):
        w2, beta, g2, big_r, h2, *linear = (a[j] for a in s.fore)
        hi = (-beta * x[j] + math.sqrt(max(big_r - g2 * x[j] * x[j], 0.0))) / w2
        hi = min(hi, *(e - r * x[j] for e, r in zip(linear[::2], linear[1::2], strict=True)))
        x[j + 1] = min(max(x[j] + h2 * min((big_k[j + 1] - x[j]) / h2, hi), 0.0), big_k[j + 1])
    return big_k, x


@pytest.mark.parametrize("seed", range(4))
def test_speed_profile_passes_equal_plain_loops(seed):
    """The passes step every interval whose neighbour changed at once until nothing changes, and from an
    earlier profile only where the caps changed: K and x are those of plain loops down the grid and back up,
    bit for bit, on random paths, limits and lowered caps (stretches of braking many intervals long)."""
    rng = np.random.default_rng(seed)
    q, _ = random_walk_quats(int(rng.integers(3, 30)), seed=seed, lo_deg=1, hi_deg=60)
    path, point_u = geometric_path(quat.align_signs(q))
    rates = path_rates(path, np.linspace(0, point_u[-1], int(rng.integers(100, 1500))))
    bounds = Bounds(rng.uniform(0.5, 3.0), rng.uniform(0.5, 20.0))
    prepared, profile, extra = constraints(rates, bounds), None, None
    for _ in range(5):
        profile = time_optimal_profile(rates, bounds, extra, prepared, previous=profile)
        big_k, x = _passes_by_loops(prepared, prepared.cap if extra is None else np.minimum(prepared.cap, extra))
        assert np.array_equal(profile.passes[1], big_k) and np.array_equal(profile.passes[2], x)
        # lower the caps by a random factor on random stretches, as the search does where a law breaks a limit
        factor = np.ones(len(x))
        for lo in rng.integers(0, len(x), int(rng.integers(1, 12))):
            factor[lo:lo + int(rng.integers(1, 200))] = rng.uniform(0.3, 1.0)
        lowered = np.where(factor < 1.0, profile.x * factor, np.inf)
        extra = lowered if extra is None else np.minimum(extra, lowered)


@pytest.fixture(scope="module")
def law():
    path, point_u = _geodesic_path()
    profile = time_optimal_profile(path_rates(path, np.linspace(0, point_u[-1], 301)), Bounds(W, A))
    return TimeLaw.from_profile(profile, 0.08).scaled(1.3)


def test_time_law_is_c2_at_every_breakpoint_and_rest_to_rest(law):
    bp = law.breakpoints()
    eps = 1e-9 * law.duration
    left, right = law.derivatives(bp - eps, 3), law.derivatives(bp + eps, 3)
    t = np.linspace(0, law.duration, 20001)
    dense = law.derivatives(t, 3)
    peak = [np.abs(d).max() for d in dense]
    jump_jerk = np.abs(left[3] - right[3]).max()
    assert jump_jerk > 0  # the jerk does jump at breakpoints: the comparison below is not idle
    for k in range(3):  # each continuous: a jump below 2ε times the peak of the next derivative (+ rounding)
        assert np.abs(left[k] - right[k]).max() <= 2.2 * eps * peak[k + 1] + 1e-12 * peak[k]
    start, end = law.derivatives(np.array([0.0, law.duration]), 2)[1:]
    assert np.abs(start).max() == 0 and np.abs(end).max() == 0
    assert law.derivatives(np.array([law.duration]), 0)[0][0] == law.length
    assert np.all(np.diff(dense[0]) >= 0)
    # the jerk bound of the averaging: (max ü* − min ü*) / τ, time-scaled
    assert peak[3] <= (law.acc.max() - law.acc.min()) / law.window / law.scale**3 * (1 + 1e-12)


def _exact_window_means(law, t):
    """u, u̇, ü at time t as the means of u*, u̇*, ü* over [s − τ, s], in exact rational arithmetic on the
    law's own float data (independent of its evaluation)."""
    breaks, u, v, acc = ([Fraction(x) for x in arr] for arr in (law.breaks, law.u, law.speed, law.acc))
    s, tau = Fraction(float(t)) / Fraction(law.scale), Fraction(law.window)

    def integral(x, k):  # ∫_0^x of u*, u̇*, ü* (k = 0, 1, 2), u* resting at 0 before 0 and at u*(T*) after
        total = Fraction(0)
        for j, a in enumerate(acc):
            d = min(breaks[j + 1], x) - breaks[j]
            if d <= 0:
                break
            total += [u[j] * d + v[j] * d * d / 2 + a * d**3 / 6, v[j] * d + a * d * d / 2, a * d][k]
        return total + (u[-1] * (x - breaks[-1]) if k == 0 and x > breaks[-1] else 0)

    return [float((integral(s, k) - integral(s - tau, k)) / tau / Fraction(law.scale) ** k) for k in range(3)]


def test_time_law_keeps_the_precision_of_the_bang_bang_law_for_any_window():
    """Against the exact means of u*, u̇* and ü* over the window (rational arithmetic), for windows from 1 s
    down to below the clock's resolution (1e-18 s at times ~1 s, where s − τ rounds to s) and laws with
    stretches near rest: u to a few ulps of the largest u*, u̇ and ü likewise in their own sizes, plus, where
    the window covers whole intervals of the law, the rounding of u* at their ends divided by τ. (The
    difference of two running areas divided by τ, as the law was once evaluated, is off by ε·∫u*/τ: 4e-5
    of u at τ = 1e-6 s.)"""
    rng = np.random.default_rng(11)
    eps = np.finfo(float).eps
    for case in range(40):
        n = int(rng.integers(2, 25))
        u = np.concatenate([[0.0], np.cumsum(rng.uniform(0.01, 1.0, n))]) * rng.uniform(1.0, 100.0)
        x = rng.uniform(0.0, 4.0, n + 1)
        x[rng.integers(0, n + 1, 2)] = 1e-8
        x[[0, -1]] = 0.0
        tau = 1e-18 if case == 0 else 10 ** rng.uniform(-12, 0)
        law = TimeLaw.from_profile(SpeedProfile(u, x, np.diff(x) / (2 * np.diff(u))), tau).scaled(rng.uniform(0.5, 2))
        sizes = [np.abs(law.u).max(), np.abs(law.speed).max() / law.scale, np.abs(law.acc).max() / law.scale**2]
        for t in rng.uniform(0.0, law.duration, 6):
            got = [r[0] for r in law.derivatives(np.array([t]), 2)]
            s = t / law.scale
            # two breakpoints inside the window: a whole interval of the law, counted by its ends
            spans = np.searchsorted(law.breaks, s) - np.searchsorted(law.breaks, s - tau, side="right") >= 2
            for k, (g, want) in enumerate(zip(got, _exact_window_means(law, t), strict=True)):
                whole = sizes[k - 1] / (tau * law.scale) if k and spans else 0.0
                assert abs(g - want) <= 32 * eps * (sizes[k] + whole), (case, k, g, want)


@pytest.mark.parametrize("jerk", [1e9, 1e15, 1e18])
def test_a_jerk_limit_far_beyond_the_control_rate_still_passes_every_waypoint(jerk):
    """A jerk limit of 10¹⁸ rad/s³ makes the law's window 10⁻¹⁷ s, below the clock's resolution: the plan
    still passes every waypoint at its time, ends on the last one, and is no faster than the bound."""
    q = Rotation.from_euler("ZYX", [[0, 0, 0], [60, 20, 0], [120, -10, 30], [170, 0, 0]],
                            degrees=True).as_quat(scalar_first=True)
    traj = plan(q, rate=100, max_angular_velocity=2.0, max_angular_acceleration=8.0, max_angular_jerk=jerk)
    at = traj.spline.quaternions(np.asarray(traj.info["waypoint_times"]) - traj.t[0])
    assert np.abs(np.abs(np.einsum("ij,ij->i", at, q)) - 1).max() <= 1e-12
    assert abs(abs(traj.q[-1] @ q[-1]) - 1) <= 1e-12
    assert traj.duration >= traj.info["timing"]["lower_bound"]


def test_a_long_time_law_sampled_in_time_order_never_steps_back():
    """u(t) is the difference of two areas ∫u* that grow with the motion, so its rounding grows with it and,
    where u̇ is small, exceeds the step of u between two samples: over a long law (2000 units of path,
    slowing nearly to rest again and again) samples in time order still never step back in u, and each
    stays within that rounding (a few ε · largest area / τ) of the same time evaluated alone."""
    rng = np.random.default_rng(7)
    u = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 0.15, 20000))])
    u *= 2000.0 / u[-1]
    x = (1e-6 + np.sin(np.linspace(0.0, 60 * np.pi, len(u))) ** 2) * rng.uniform(0.5, 2.0, len(u))
    x[[0, -1]] = 0.0
    law = TimeLaw.from_profile(SpeedProfile(u, x, np.diff(x) / (2 * np.diff(u))), 0.05)
    t = np.arange(0.0, law.duration, 1 / 200)
    sampled = law.derivatives(t, 0)[0]
    assert np.all(np.diff(sampled) >= 0)
    picks = rng.integers(0, len(t), 300)
    alone = np.array([law.derivatives(t[k:k + 1], 0)[0][0] for k in picks])
    assert np.abs(sampled[picks] - alone).max() <= 8 * np.finfo(float).eps * law.area[-1] / law.window


def test_time_law_derivatives_against_differences(law):
    """Each derivative against the central difference of the one below: the difference is the mean of the
    derivative over [t − h, t + h], off by at most h · max|next derivative|."""
    h = 1e-4
    t = np.linspace(h, law.duration - h, 5001)
    exact = law.derivatives(t, 3)
    below, above = law.derivatives(t - h, 2), law.derivatives(t + h, 2)
    for k in range(3):
        bound = h * np.abs(exact[k + 2]).max() if k < 2 else np.inf
        if k == 2:  # ü is piecewise linear: exact away from the breakpoints
            near = np.min(np.abs(t[:, None] - law.breakpoints()[None, :]), axis=1) <= h
            err = np.abs((above[k] - below[k]) / (2 * h) - exact[k + 1])[~near]
            assert err.max() <= 1e-6 * np.abs(exact[3]).max()
            continue
        assert np.abs((above[k] - below[k]) / (2 * h) - exact[k + 1]).max() <= bound + 1e-9
    u = exact[0]
    assert np.all(np.abs(law.derivatives(law.inverse(u), 0)[0] - u) <= 1e-12 * law.length)


def test_composition_matches_differences_of_the_orientation():
    """Faà di Bruno (q̇, q̈, q⃛ of γ(u(t))) against central differences of the exact lower derivative."""
    path, point_u = _geodesic_path(1.2, 4)
    curved = geometric_path(Rotation.from_rotvec([[0, 0, 0], [0.5, 0.2, 0], [0.6, 0.9, 0.3], [0, 1.2, 0.4]])
                            .as_quat(scalar_first=True))
    for p, pu in ((path, point_u), curved):
        profile = time_optimal_profile(path_rates(p, np.linspace(0, pu[-1], 401)), Bounds(W, A))
        spline = RetimedSpline(p, TimeLaw.from_profile(profile, 0.1), pu)
        h = 1e-5
        t = np.linspace(0.01, spline.duration - 0.01, 997)
        d = spline.derivatives(t, 3)
        for k in range(3):
            fd = (spline.derivatives(t + h, k)[k] - spline.derivatives(t - h, k)[k]) / (2 * h)
            scale = np.abs(d[k + 1]).max()
            # away from the law's breakpoints (within h) the error is O(h²); 1e-5 relative covers both
            near = np.min(np.abs(t[:, None] - spline.breakpoints()[None, :]), axis=1) <= 2 * h
            assert np.abs(fd - d[k + 1])[~near].max() <= 1e-5 * scale
        np.testing.assert_allclose(spline.knots[[0, -1]], [0.0, spline.duration])
        np.testing.assert_allclose(spline.derivatives(spline.knots, 0)[0], p.derivatives(pu, 0)[0], atol=1e-12)


# --------------------------------------------------------------------------- jerk-limited plans
def _geodesic_quats(steps, total):
    rv = np.outer(np.linspace(0, total, steps + 1), [0.3, -0.4, np.sqrt(0.75)])
    return Rotation.from_rotvec(rv).as_quat(scalar_first=True)


def _assert_sampled_limits(traj, w, a, j=None):
    assert np.linalg.norm(traj.omega, axis=1).max() <= w * (1 + SLACK)
    assert np.linalg.norm(traj.alpha, axis=1).max() <= a * (1 + SLACK)
    if j is not None:
        jerk = traj.spline.spline.derivatives(traj.t, 3)
        peak = np.linalg.norm(quat.angular_jerk(*jerk), axis=1).max()
        assert peak <= j * (1 + SLACK)
        assert traj.info["peak_angular_jerk"] == pytest.approx(peak, rel=1e-9)
    for k in (0, -1):
        assert np.abs(traj.omega[k]).max() <= 1e-12 and np.abs(traj.alpha[k]).max() <= 1e-12


@pytest.mark.parametrize("steps, total", [(1, np.pi / 2), (10, np.radians(200))])
@pytest.mark.parametrize("jerk", [50.0, 5.0])
def test_geodesic_matches_the_double_s_optimum(steps, total, jerk):
    """Rest to rest along one geodesic: the averaged trapezoid is the double-S, so the duration is the
    optimum's (one step: the closed form; ten: the averaged law, exact up to the grid and the sample check)."""
    traj = plan(_geodesic_quats(steps, total), None, rate=500, max_angular_velocity=W, max_angular_acceleration=A,
                max_angular_jerk=jerk)
    _assert_sampled_limits(traj, W, A, jerk)
    best = double_s_duration(total, W, A, jerk)
    assert best * (1 - 1e-6) <= traj.info["duration"] <= 1.01 * best
    timing = traj.info["timing"]
    assert timing["double_s_bound"] == pytest.approx(best, rel=1e-12)
    assert timing["ratio_to_double_s"] == pytest.approx(traj.info["duration"] / best, rel=1e-12)


@pytest.mark.parametrize("seed", [3, 4])
def test_jerk_limited_random_walk_holds_every_limit(seed):
    q, _ = random_walk_quats(10, seed=seed, lo_deg=5, hi_deg=60)
    traj = plan(q, None, rate=250, max_angular_velocity=W, max_angular_acceleration=A, max_angular_jerk=40.0)
    _assert_sampled_limits(traj, W, A, 40.0)
    assert traj.info["duration"] >= traj.info["timing"]["double_s_bound"]


@pytest.mark.parametrize("seed", range(4))
def test_limits_hold_to_the_last_bit_where_the_plan_stops_at_every_waypoint(seed):
    """A zig-zag about one axis reverses at every waypoint, so the plan stops at each: a chain of double-S
    steps, each at its limits for whole phases. Every sample keeps every limit with no slack at all: a rate
    one ulp over its limit has a ratio whose root rounds to exactly 1, and slowing one step moves the samples
    of every later one onto its limits again, so every step near its limits takes the margin at once."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(8, 24))
    rate = float(rng.choice([50.0, 100.0, 250.0]))
    axis = rng.normal(size=3)
    angles = np.cumsum(np.where(np.arange(n) % 2, 1.0, -1.0) * np.radians(rng.uniform(10.0, 60.0, n)))
    q = Rotation.from_rotvec(angles[:, None] * axis / np.linalg.norm(axis)).as_quat(scalar_first=True)
    traj = plan(q, None, rate=rate, max_angular_velocity=W, max_angular_acceleration=A)
    assert traj.info["timing"]["stops"] == list(range(1, n - 1))
    jerk = traj.info["timing"]["implied_limits"]["max_angular_jerk"]
    for name, v, limit in (("ω", traj.omega, W), ("α", traj.alpha, A), ("jerk", traj.jerk, jerk)):
        peak = np.sqrt(np.einsum("ij,ij->i", v, v)).max()
        assert peak <= limit, (name, peak, limit)


def test_untimed_motion_is_c2_at_every_knot_and_breakpoint():
    """One-sided limits of ω and α at the waypoints and at every joint of the time law's cubic pieces."""
    q, _ = random_walk_quats(8, seed=6, lo_deg=10, hi_deg=50)
    spline = plan_spline(q, None, max_angular_velocity=W, max_angular_acceleration=A, max_angular_jerk=60.0).spline
    # the waypoints, the points added on the path, every knot of the path itself, the law's breakpoints
    path_knot_times = spline.law.inverse(spline.path.knots - spline.point_u[0])
    points = np.union1d(np.union1d(spline.knots[1:-1], path_knot_times), spline.breakpoints())
    points = points[(points > 0) & (points < spline.duration)]
    eps = 1e-8 * spline.duration
    sides = [spline.derivatives(points + s * eps, 3) for s in (-1, 1)]
    left, right = ([quat.angular_velocity(d[0], d[1]), quat.angular_acceleration(d[0], d[2]), quat.angular_jerk(*d)]
                   for d in sides)
    peak_a = np.linalg.norm(left[1], axis=1).max()
    peak_j = max(np.linalg.norm(left[2], axis=1).max(), np.linalg.norm(right[2], axis=1).max())
    assert np.linalg.norm(left[0] - right[0], axis=1).max() <= 2.5 * eps * peak_a + 1e-12
    assert np.linalg.norm(left[1] - right[1], axis=1).max() <= 2.5 * eps * peak_j + 1e-9 * peak_a


def test_shipped_wrist_joint_limits_hold_on_every_sample():
    """With the shipped wrist the joints' speed, acceleration and jerk limits hold on the samples (joint jerk
    from the exact angular jerk), the peaks are reported per joint, and the motion is no slower than needed:
    some limit is reached."""
    from trajgen.robot.kinematics import joint_rates
    from trajgen.robot.wrist import load_wrist

    wrist = load_wrist()
    q = Rotation.from_rotvec([[0, 0, 0], [0.6, 0, 0], [0.6, 0.5, 0.2], [0, 0.7, -0.4], [-0.3, 0.1, 0.8]])
    traj = plan(q, None, rate=250, max_angular_velocity=3.0, max_angular_acceleration=30.0, wrist=wrist)
    d = traj.spline.spline.derivatives(traj.t, 3)
    jv, ja, jj = joint_rates(wrist, traj.joints, traj.omega, traj.alpha, quat.angular_jerk(*d))
    ratios = [np.abs(x).max(axis=0) / lim for x, lim in
              ((jv, wrist.max_joint_velocity), (ja, wrist.max_joint_acceleration), (jj, wrist.max_joint_jerk))]
    assert max(r.max() for r in ratios) <= 1 + SLACK
    # no slower than needed: some limit is reached, the tool's too (its jerk limit implied by the rate)
    jerk = np.linalg.norm(quat.angular_jerk(*d), axis=1).max()
    implied = traj.info["timing"]["implied_limits"]["max_angular_jerk"]
    assert implied == pytest.approx(0.09 * 30.0 * 250)
    tool = [np.linalg.norm(traj.omega, axis=1).max() / 3.0, np.linalg.norm(traj.alpha, axis=1).max() / 30.0,
            jerk / implied]
    assert max(tool) <= 1 + SLACK
    assert max(max(r.max() for r in ratios), max(tool)) >= 0.99
    np.testing.assert_allclose(traj.info["peak_joint_velocity"], np.abs(jv).max(axis=0), rtol=1e-9)
    np.testing.assert_allclose(traj.info["peak_joint_jerk"], np.abs(jj).max(axis=0), rtol=1e-9)
    _assert_sampled_limits(traj, 3.0, 30.0)


def test_jerk_limited_plan_with_dwells_holds_still_and_keeps_the_limits():
    q = Rotation.from_rotvec([[0, 0, 0], [0.8, 0, 0], [0.8, 0.9, 0], [0, 0.9, 0.4]]).as_quat(scalar_first=True)
    traj = plan(q, None, rate=400, max_angular_velocity=W, max_angular_acceleration=A, max_angular_jerk=60.0,
                dwell={0: 0.2, 1: 0.5, 3: 0.3})
    _assert_sampled_limits(traj, W, A, 60.0)
    times = np.asarray(traj.info["waypoint_times"])
    assert len(times) == len(q) + 3 and np.all(np.diff(times) > 0)
    np.testing.assert_allclose(np.diff(times)[[0, 2, -1]], [0.2, 0.5, 0.3], rtol=1e-12)
    for i, d in ((0, 0.2), (1, 0.5), (3, 0.3)):
        assert any(b - a >= d - 2 / 400 for a, b, _, _ in hold_runs(traj, q[i]))


@pytest.mark.parametrize("seed", [2, 4, 6])
def test_a_long_path_over_a_limit_between_check_times_is_lowered_there_not_slowed_whole(seed, monkeypatch):
    """Where the control-rate samples of a long path go over a limit between the search's check times (a
    jerk peak inside a long law interval), the piece is searched again with those points checked: never
    slower than slowing the whole piece, which is what happens without the second search, and every limit
    still held on every sample. On these walks (100 waypoints, a jerk limit) the second search gains 2–5 %
    (measured: 0–5.4 % over 8 walks)."""
    from trajgen.planning import planner

    q, _ = random_walk_quats(100, seed=seed, lo_deg=5, hi_deg=60)
    limits = dict(max_angular_velocity=2.0, max_angular_acceleration=8.0, max_angular_jerk=40.0)
    searched = plan(q, rate=500, **limits)
    monkeypatch.setattr(planner, "_searched_again", lambda *args: (lambda i, u: None))
    slowed = plan(q, rate=500, **limits)
    assert searched.info["timing"]["duration"] < slowed.info["timing"]["duration"]
    for traj in (searched, slowed):
        for rate, limit in ((traj.omega, 2.0), (traj.alpha, 8.0), (traj.jerk, 40.0)):
            assert np.linalg.norm(rate, axis=1).max() <= limit
