"""``trajgen.planning.planner.plan``: timed waypoints → samples q, ω, α (world frame, q̇ = ½ ω ⊗ q).

Finite-difference tolerances (test side only). With h = 1/rate and central differences:

* q is C² with piecewise-smooth q‴ (quintic segments), so (q(t+h) − q(t−h))/2h − q̇ is bounded by
  h²/6 · max|q‴| everywhere, knots included (Taylor with integral remainder needs only q‴ bounded); ω from it
  inherits twice that (ω = 2 vec(q̇ ⊗ q*), |q| = 1).
* ω is C¹ with ω″ jumping at knots: away from knots the error of the central difference for α is
  h²/6 · max|ω‴|; on a stencil that straddles a knot it is at most h/2 · max|ω″|.

max|q‴|, |ω″|, |ω‴| are estimated from divided differences of the samples themselves (averages of the
derivative over a few h, smaller than the segments), and a factor 3 absorbs that estimate.
"""

import itertools

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, RotationSpline
from test_hermite_spline import (
    assert_c2,
    assert_g2,
    assert_legs_within_chords,
    one_sided,
    smooth_rotvec,
)

from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat
from trajgen.planning.planner import plan, sample_times
from trajgen.splines.hermite_spline import spherical_spline

from walks import random_walk_quats

RATE = 200
EPS = np.finfo(float).eps


def grid_times(count, seed, rate=RATE, lo=0.1, hi=0.4):
    """Irregular waypoint times that are exactly sample times k / rate."""
    rng = np.random.default_rng(seed)
    steps = np.round(rng.uniform(lo, hi, count - 1) * rate).astype(int)
    return np.concatenate([[0], np.cumsum(steps)]) / rate


@pytest.fixture(scope="module")
def smooth():
    times = grid_times(40, seed=4)
    rot = Rotation.from_rotvec(smooth_rotvec(times))
    q = rot.as_quat(scalar_first=True)
    q[::3] *= -1  # signs are the planner's business
    traj = plan(q, times, rate=RATE)
    return q, times, traj


def idx_of(traj, times):
    k = np.searchsorted(traj.t, times)
    assert np.array_equal(traj.t[k], times)
    return k


# --------------------------------------------------------------------------- basics
def test_samples_are_k_over_rate_through_the_last_waypoint(smooth):
    _, times, traj = smooth
    np.testing.assert_array_equal(traj.t, np.arange(len(traj)) / RATE)
    assert traj.t[-1] >= times[-1] and traj.t[-2] < times[-1]
    assert np.all(np.isfinite(traj.as_array()))
    assert traj.info["duration"] == times[-1]
    np.testing.assert_array_equal(traj.info["waypoint_times"], times)


def test_interpolates_waypoints_and_unit_norm(smooth):
    q, times, traj = smooth
    k = idx_of(traj, times)
    assert quat.rotation_angle(traj.q[k], q).max() <= 1e-12
    assert np.abs(np.linalg.norm(traj.q, axis=1) - 1).max() <= 1e-12


def test_plan_uses_the_c2_spline(smooth):
    """The samples are those of the hermite5 spline through the aligned waypoints, which is C² and G2."""
    q, times, traj = smooth
    spline = spherical_spline(quat.align_signs(q), times)
    assert_c2(spline)
    assert_g2(spline)
    assert_legs_within_chords(spline)
    p, pd, pdd = spline.derivatives(traj.t, 2)
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    np.testing.assert_allclose(traj.omega, quat.angular_velocity(p, pd), atol=1e-12)
    np.testing.assert_allclose(traj.alpha, quat.angular_acceleration(p, pdd), atol=1e-12)
    # ω and α continuous in time at the knots: one-sided limits (left segment at t = 1, right at t = 0)
    left, right = one_sided(spline)
    w_l, w_r = (quat.angular_velocity(s[0], s[1]) for s in (left, right))
    a_l, a_r = (quat.angular_acceleration(s[0], s[2]) for s in (left, right))
    assert np.abs(w_l - w_r).max() <= 1e-9 * np.abs(traj.omega).max()
    assert np.abs(a_l - a_r).max() <= 1e-9 * np.abs(traj.alpha).max()


def test_default_rest_to_rest(smooth):
    _, _, traj = smooth
    for k in (0, -1):
        assert np.abs(traj.omega[k]).max() <= 1e-12
        assert np.abs(traj.alpha[k]).max() <= 1e-12


# --------------------------------------------------------------------------- ω, α vs q by finite differences
def test_omega_matches_finite_differences_of_q(smooth):
    _, _, traj = smooth
    h = 1 / RATE
    q = traj.q
    qd_fd = (q[2:] - q[:-2]) / (2 * h)
    w_fd = quat.angular_velocity(q[1:-1], qd_fd)
    m3 = np.abs(np.diff(q, 3, axis=0)).max() / h**3
    tol = 3 * 2 * (h**2 / 6) * m3 + 100 * EPS / h
    err = np.abs(w_fd - traj.omega[1:-1]).max()
    assert err <= tol, (err, tol)
    assert tol < 1e-2 * np.abs(traj.omega).max()  # a real check, not a vacuous tolerance


def knot_free(t, knots, width):
    """Mask of windows [t_j, t_{j+width}] (j = 0 … len(t) − width − 1) with no knot strictly inside."""
    lo, hi = t[:-width], t[width:]
    inside = (knots[None, :] > lo[:, None]) & (knots[None, :] < hi[:, None])
    return ~inside.any(axis=1)


def test_alpha_matches_finite_differences_of_omega(smooth):
    _, times, traj = smooth
    h = 1 / RATE
    w = traj.omega
    a_fd = (w[2:] - w[:-2]) / (2 * h)
    err = np.abs(a_fd - traj.alpha[1:-1]).max(axis=1)
    free = knot_free(traj.t, times, 2)
    m2 = np.abs(np.diff(w, 2, axis=0)).max() / h**2
    m3 = np.abs(np.diff(w, 3, axis=0)[knot_free(traj.t, times, 3)]).max() / h**3
    tol_smooth = 3 * (h**2 / 6) * m3 + 100 * EPS / h
    tol_knot = 3 * (h / 2) * m2 + 100 * EPS / h
    assert err[free].max() <= tol_smooth, (err[free].max(), tol_smooth)
    assert err[~free].max() <= tol_knot, (err[~free].max(), tol_knot)
    assert tol_smooth < 1e-2 * np.abs(traj.alpha).max()  # a real check, not a vacuous tolerance


def test_omega_is_world_frame_against_scipy(smooth):
    """R(t+h) R(t−h)⁻¹ = exp(2h ω_world) + O(h³); the body-frame composition R⁻¹(t−h) R(t+h) differs."""
    _, _, traj = smooth
    h = 1 / RATE
    r = traj.rotations()
    world = (r[2:] * r[:-2].inv()).as_rotvec() / (2 * h)
    body = (r[:-2].inv() * r[2:]).as_rotvec() / (2 * h)
    wn = np.linalg.norm(traj.omega, axis=1).max()
    an = np.linalg.norm(traj.alpha, axis=1).max()
    m2 = np.abs(np.diff(traj.omega, 2, axis=0)).max() / h**2
    tol = 3 * h**2 * (m2 / 6 + wn * an + wn**3) + 100 * EPS / h
    err = np.abs(world - traj.omega[1:-1]).max()
    assert err <= tol, (err, tol)
    assert np.abs(body - traj.omega[1:-1]).max() > 100 * tol
    # and the body rate rotated to the world frame is ω
    np.testing.assert_allclose(r[1:-1].apply(body), traj.omega[1:-1], atol=tol)


def test_world_frame_constant_rotation_about_z():
    """q(t) = exp(½ w t ẑ) ⊗ q₀: world ω = [0, 0, w] exactly in direction (body would be q₀⁻¹ ẑ w)."""
    w = 0.8
    q0 = Rotation.from_rotvec([0.4, -0.9, 0.3])
    times = np.arange(11) * 0.25
    rot = Rotation.from_rotvec(np.outer(w * times, [0, 0, 1])) * q0
    traj = plan(rot, times, rate=100, start_velocity=[0, 0, w], end_velocity=[0, 0, w])
    np.testing.assert_allclose(traj.omega[:, :2], 0, atol=1e-12)
    np.testing.assert_allclose(traj.alpha[:, :2], 0, atol=1e-12)
    # magnitude: a quintic through points of a great circle, ~h⁵ accurate in speed
    np.testing.assert_allclose(traj.omega[:, 2], w, rtol=1e-4)
    np.testing.assert_allclose(traj.omega[0], [0, 0, w], atol=1e-12)
    # the convention itself: q̇ = ½ ω ⊗ q, checked against a scipy FD of the exact path
    t, h = 1.1, 1e-5
    def exact(s):
        return (Rotation.from_rotvec([0, 0, w * s]) * q0).as_quat(scalar_first=True)

    qa, qb = exact(t - h), exact(t + h)
    qb = qb if np.dot(qa, qb) > 0 else -qb
    qd_fd = (qb - qa) / (2 * h)
    qt = exact(t)
    qt = qt if np.dot(qt, qa) > 0 else -qt
    np.testing.assert_allclose(qd_fd, 0.5 * quat.multiply([0, 0, 0, w], qt), atol=1e-9)
    assert np.abs(qd_fd - 0.5 * quat.multiply(qt, [0, 0, 0, w])).max() > 1e-2


# --------------------------------------------------------------------------- boundary conditions
def test_boundary_rates_can_be_set():
    times = grid_times(12, seed=6, rate=100)
    q = Rotation.from_rotvec(smooth_rotvec(times)).as_quat(scalar_first=True)
    w0, a0 = np.array([0.3, -0.1, 0.2]), np.array([0.0, 0.5, -0.4])
    w1, a1 = np.array([-0.2, 0.4, 0.1]), np.array([0.3, 0.0, 0.2])
    traj = plan(q, times, rate=100, start_velocity=w0, start_acceleration=a0,
                end_velocity=w1, end_acceleration=a1)
    np.testing.assert_allclose(traj.omega[0], w0, atol=1e-12)
    np.testing.assert_allclose(traj.alpha[0], a0, atol=1e-12)
    k = idx_of(traj, times[-1:])[0]
    np.testing.assert_allclose(traj.omega[k], w1, atol=1e-12)
    np.testing.assert_allclose(traj.alpha[k], a1, atol=1e-12)
    only_v = plan(q, times, rate=100, start_velocity=w0)
    np.testing.assert_allclose(only_v.omega[0], w0, atol=1e-12)
    assert np.abs(only_v.alpha[0]).max() <= 1e-12
    assert np.abs(only_v.omega[-1]).max() <= 1e-12


@pytest.mark.parametrize("kw", [{"start_velocity": [1, 2]}, {"end_acceleration": [0, np.nan, 0]}])
def test_bad_boundary_rates_rejected(kw):
    q = Rotation.from_rotvec([[0, 0, 0], [0.5, 0, 0]]).as_quat(scalar_first=True)
    with pytest.raises(InputError, match="boundary"):
        plan(q, [0, 1], rate=10, **kw)


# --------------------------------------------------------------------------- quality vs scipy RotationSpline
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_quality_against_rotation_spline(seed):
    times = grid_times(40, seed=seed, rate=100)
    true = Rotation.from_rotvec(smooth_rotvec(times))
    q = quat.align_signs(true.as_quat(scalar_first=True))
    spline = spherical_spline(q, times)
    reference = RotationSpline(times, true)
    # interior: away from the first and last two segments, where our ends are at rest by default
    t = np.linspace(times[2], times[-3], 6000)
    truth = Rotation.from_rotvec(smooth_rotvec(t))
    p, _, pdd = spline.derivatives(t, 2)
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    ours = Rotation.from_quat(p, scalar_first=True)
    dev_ours = (truth * ours.inv()).magnitude().max()
    dev_ref = (truth * reference(t).inv()).magnitude().max()
    assert dev_ours <= dev_ref
    rms_ours = np.sqrt(np.mean(np.sum(quat.angular_acceleration(p, pdd) ** 2, axis=1)))
    # scipy's rates are body-frame; |α_world| = |R α_body|
    rms_ref = np.sqrt(np.mean(np.sum(reference(t, 2) ** 2, axis=1)))
    assert abs(rms_ours - rms_ref) <= 0.05 * rms_ref


# --------------------------------------------------------------------------- hard cases through plan
def test_random_walk_10k_planned():
    q, _ang = random_walk_quats(10_000, seed=21)
    times = np.arange(len(q)) / 10.0
    traj = plan(q, times, rate=10)
    assert len(traj) == len(q)
    assert np.all(np.isfinite(traj.as_array()))
    assert quat.rotation_angle(traj.q, q).max() <= 1e-12
    assert np.abs(np.linalg.norm(traj.q, axis=1) - 1).max() <= 1e-12
    assert traj.info["spline_info"]["method"] == "hermite5"


def test_175_degree_steps_rotate_175_not_185():
    n, step = 12, np.deg2rad(175)
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    q = Rotation.from_rotvec(np.arange(n)[:, None] * step * axis).as_quat(scalar_first=True)
    q *= np.where(np.arange(n) % 2 == 1, -1.0, 1.0)[:, None]
    rate = 100
    times = np.arange(n) * 1.0
    traj = plan(q, times, rate=rate)
    k = idx_of(traj, times)
    # each step as taken by the samples: the relative rotation between consecutive waypoint samples
    rel = Rotation.from_quat(traj.q[k[1:]], scalar_first=True) * Rotation.from_quat(traj.q[k[:-1]],
                                                                                     scalar_first=True).inv()
    np.testing.assert_allclose(rel.magnitude(), step, atol=1e-9)
    # the angle swept is 175° per step (integral of ω along the axis), not 185° (= −175° the long way)
    swept = [np.trapezoid(traj.omega[a:b + 1] @ axis, traj.t[a:b + 1]) for a, b in itertools.pairwise(k)]
    np.testing.assert_allclose(swept, step, rtol=1e-4)


def test_dwell_with_times_holds_still():
    rv = [[0, 0, 0], [0.6, 0.1, 0], [0.6, 0.1, 0], [0.6, 0.8, -0.3], [0, 0.2, 0.4]]
    q = Rotation.from_rotvec(rv).as_quat(scalar_first=True)
    q[2] *= -1
    times = [0.0, 1.0, 2.0, 3.0, 4.5]
    traj = plan(q, times, rate=100)
    hold = (traj.t >= 1.0) & (traj.t <= 2.0)
    assert hold.sum() == 101
    assert np.abs(traj.omega[hold]).max() <= 1e-12
    assert np.abs(traj.alpha[hold]).max() <= 1e-12
    assert quat.rotation_angle(traj.q[hold], q[1]).max() <= 1e-12
    assert np.linalg.norm(traj.omega[traj.t < 1.0], axis=1).max() > 0.1
    assert np.linalg.norm(traj.omega[traj.t > 2.0], axis=1).max() > 0.1
    assert np.all(np.isfinite(traj.as_array()))


def test_repeat_without_times_rejected_by_plan():
    q = Rotation.from_rotvec([[0, 0, 0], [0.5, 0, 0], [0.5, 0, 0], [0.5, 0.7, 0]]).as_quat(scalar_first=True)
    with pytest.raises(InputError):
        plan(q, None, rate=100, max_angular_velocity=1.0, max_angular_acceleration=1.0)


def test_repeat_with_times_but_dwell_given_rejected():
    q = Rotation.from_rotvec([[0, 0, 0], [0.5, 0, 0]]).as_quat(scalar_first=True)
    with pytest.raises(InputError, match="dwell"):
        plan(q, [0, 1], rate=10, dwell={0: 1.0})


# --------------------------------------------------------------------------- input forms and errors
def test_input_forms_give_the_same_trajectory():
    times = grid_times(8, seed=8, rate=50)
    rot = Rotation.from_rotvec(smooth_rotvec(times))
    wxyz = rot.as_quat(scalar_first=True)
    ref = plan(wxyz, times, rate=50)
    variants = [
        plan(rot.as_quat(), times, rate=50, scalar_first=False),
        plan(rot.as_matrix(), times, rate=50),
        plan(rot, times, rate=50),
        plan(-wxyz, times, rate=50),
        plan(wxyz * 3.0, times, rate=50, normalize=True),
    ]
    for v in variants:
        # same rotations (q up to sign), same rates
        assert quat.rotation_angle(v.q, ref.q).max() <= 1e-12
        np.testing.assert_allclose(v.omega, ref.omega, atol=1e-9)
        np.testing.assert_allclose(v.alpha, ref.alpha, atol=1e-9)


@pytest.mark.parametrize("rate", [0, -5, np.inf, np.nan, None])
def test_bad_rate(rate):
    q = Rotation.from_rotvec([[0, 0, 0], [0.5, 0, 0]]).as_quat(scalar_first=True)
    with pytest.raises(InputError, match="rate"):
        plan(q, [0, 1], rate=rate)


def test_other_plan_errors():
    q = Rotation.from_rotvec([[0, 0, 0], [0.5, 0, 0]]).as_quat(scalar_first=True)
    with pytest.raises(InputError, match="two waypoints"):
        plan(q[:1], [0], rate=10)
    with pytest.raises(InputError, match="method"):
        plan(q, [0, 1], rate=10, method="cubic")
    with pytest.raises(InputError, match="max_angular_velocity"):
        plan(q, None, rate=10)
    with pytest.raises(InputError, match="norm"):
        plan(q * 1.1, [0, 1], rate=10)
    with pytest.raises(InputError, match="increase"):
        plan(q, [1, 0], rate=10)
    # times are on the caller's clock: a negative origin is a time base like any other
    traj = plan(q, [-1, 0], rate=10)
    assert traj.t[0] == -1.0 and traj.t[-1] == 0.0 and len(traj) == 11


def test_paper_method_still_runs():
    times = grid_times(6, seed=1, rate=50)
    q = Rotation.from_rotvec(smooth_rotvec(times)).as_quat(scalar_first=True)
    traj = plan(q, times, rate=50, method="paper")
    assert np.all(np.isfinite(traj.as_array()))
    assert quat.rotation_angle(traj.q[idx_of(traj, times)], q).max() <= 1e-9


def test_sample_times():
    np.testing.assert_array_equal(sample_times(1.0, 10), np.arange(11) / 10)
    t = sample_times(1.05, 10)
    assert t[-1] == 1.1 and t[-2] == 1.0


def test_paper_method_with_a_dwell():
    """The paper's recursion per piece between dwells: passes the waypoints, holds still in the dwell."""
    q = Rotation.from_rotvec([[0, 0, 0], [0.5, 0, 0], [0.5, 0, 0], [0.5, 0.6, 0], [0.2, 0.6, 0.4]])
    times = [0.0, 1.0, 1.5, 2.5, 3.5]
    traj = plan(q, times, rate=200, method="paper")
    assert np.all(np.isfinite(traj.as_array()))
    knots = np.round(np.asarray(times) * 200).astype(int)
    err = quat.rotation_angle(traj.q[knots], q.as_quat(scalar_first=True))
    assert err.max() <= 1e-12
    # (the recursion starts each piece from the geodesic start, not from rest: ω jumps at 1.5 s — the
    # paper's curve is G² but not C¹ in time, which is why it is not the default)
    hold = (traj.t >= 1.0) & (traj.t < 1.5)
    assert np.abs(traj.omega[hold]).max() <= 1e-12 and np.abs(traj.alpha[hold]).max() <= 1e-12
    spline = traj.spline.spline
    assert np.isnan(spline.tau1[:2]).all() and np.isfinite(spline.tau1[2:]).all()


# --------------------------------------------------------------------------- limits given with times
def test_limits_with_times_are_checked_and_reported():
    """Times fix the motion, so limits given with them are checked on the samples: every exceeded one is
    reported with its peak (the sampled maximum) and limit, and none when they hold."""
    q = Rotation.from_rotvec([[0, 0, 0], [0, 0, 1.5]]).as_quat(scalar_first=True)
    traj = plan(q, [0.0, 2.0], rate=RATE, max_angular_velocity=0.01, max_angular_acceleration=100.0)
    over = traj.info["limit_violations"]
    assert set(over) == {"max_angular_velocity"}
    peak = np.linalg.norm(traj.omega, axis=1).max()
    assert over["max_angular_velocity"] == {"peak": pytest.approx(peak, rel=1e-12), "limit": 0.01}
    assert peak > 0.5  # the motion is the timed one, not slowed down
    assert traj.info["peak_angular_velocity"] == pytest.approx(peak, rel=1e-12)
    fine = plan(q, [0.0, 2.0], rate=RATE, max_angular_velocity=2.0, max_angular_acceleration=100.0,
                max_angular_jerk=1e4)
    assert "limit_violations" not in fine.info
    np.testing.assert_array_equal(fine.q, traj.q)
    jerky = plan(q, [0.0, 2.0], rate=RATE, max_angular_jerk=0.1)
    assert set(jerky.info["limit_violations"]) == {"max_angular_jerk"}
    with pytest.raises(InputError, match="max_angular_jerk"):
        plan(q, [0.0, 2.0], rate=RATE, max_angular_jerk=-1.0)


def test_limits_with_times_are_checked_inside_segments_that_hold_no_sample():
    """A segment between two samples (shorter than a sample interval, no sample inside it) moves where the
    samples do not show it: its rates are still checked. By the mean value theorem the peak |ω| on a segment
    is at least its rotation angle over its duration, an independent floor for the reported peak; ``plan`` and
    ``plan_spline`` report the same. Random short segments (0.05–1 periods, at a random phase between two
    samples) inside longer motions, at random rates."""
    import trajgen

    rng = np.random.default_rng(4)
    for _ in range(40):
        rate = float(rng.uniform(50, 2000))
        q, _ = random_walk_quats(int(rng.integers(2, 6)), int(rng.integers(1 << 30)), 5.0, 40.0)
        gaps = rng.uniform(0.5, 2.0, len(q) - 1)
        short = int(rng.integers(len(gaps)))
        gaps[short] = rng.uniform(0.05, 1.0) / rate
        if short:  # the segment starts at a random phase after a sample, and ends before the next one
            before = gaps[:short].sum()
            gaps[short - 1] += (np.floor(before * rate) + rng.uniform(0, 1 - gaps[short] * rate)) / rate - before
        times = np.concatenate([[0.0], np.cumsum(gaps)])
        assert np.floor(times[short] * rate) + 1 >= times[short + 1] * rate  # no sample inside it
        floor = quat.rotation_angle(q[short], q[short + 1]) / gaps[short]
        traj = plan(q, times, rate=rate, max_angular_velocity=0.5 * floor)
        over = traj.info["limit_violations"]["max_angular_velocity"]
        assert over["peak"] >= floor * (1 - 1e-9)
        assert traj.info["peak_angular_velocity"] == over["peak"]
        spline = trajgen.plan_spline(q, times, rate=rate, max_angular_velocity=0.5 * floor)
        assert spline.info["limit_violations"]["max_angular_velocity"]["peak"] == pytest.approx(over["peak"], rel=1e-9)


def test_plan_and_plan_spline_report_the_same_peaks_and_violations_with_a_wrist():
    """``plan`` reads the peaks off its own samples (annotated joints included); ``plan_spline`` evaluates the
    spline and the inverse kinematics at the same times separately. Both must report the same numbers, and
    ``plan``'s must be the maxima of its columns."""
    import trajgen

    wrist = trajgen.load_wrist()
    q, _ = random_walk_quats(12, 5, 5.0, 30.0)
    times = np.linspace(0.0, 3.0, 12)
    limits = dict(max_angular_velocity=0.5, max_angular_acceleration=100.0, max_angular_jerk=1e5)
    traj = plan(q, times, rate=RATE, wrist=wrist, **limits)
    spline = trajgen.plan_spline(q, times, rate=RATE, wrist=wrist, **limits)
    columns = {"angular_velocity": np.linalg.norm(traj.omega, axis=1).max(),
               "angular_acceleration": np.linalg.norm(traj.alpha, axis=1).max(),
               "angular_jerk": np.linalg.norm(traj.jerk, axis=1).max(),
               "joint_velocity": np.abs(traj.joint_velocity).max(0), "joint_acceleration": np.abs(traj.joint_acceleration).max(0),
               "joint_jerk": np.abs(traj.joint_jerk).max(0)}
    for name, peak in columns.items():
        np.testing.assert_allclose(traj.info[f"peak_{name}"], peak, rtol=1e-12)
        np.testing.assert_allclose(spline.info[f"peak_{name}"], peak, rtol=1e-9)
    assert set(traj.info["limit_violations"]) == set(spline.info["limit_violations"]) >= {"max_angular_velocity"}
    assert traj.info["least_singularity_distance_deg"] > 0
