"""The continuous orientation spline behind plan(): the same numbers as the samples, scipy's interface."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import trajgen
from trajgen.geometry import quaternion as quat

WAYPOINTS = Rotation.from_euler("ZYX", [[0, 0, 0], [60, 20, 0], [120, -10, 30], [170, 0, 0]], degrees=True)
TIMES = [0.0, 1.0, 2.2, 3.5]


def test_plan_keeps_its_spline_and_the_samples_are_its_values():
    traj = trajgen.plan(WAYPOINTS, TIMES, rate=200)
    s = traj.spline
    assert isinstance(s, trajgen.OrientationSpline)
    np.testing.assert_array_equal(s.quaternions(traj.t), traj.q)
    np.testing.assert_array_equal(s(traj.t, 1), traj.omega)
    np.testing.assert_array_equal(s(traj.t, 2), traj.alpha)
    assert s.duration == pytest.approx(3.5)


def test_rotation_interface_and_frames():
    s = trajgen.plan_spline(WAYPOINTS, TIMES)
    t = np.linspace(0, 3.5, 701)
    rot = s(t)
    assert isinstance(rot, Rotation)
    # passes the waypoints at their times (as rotations, whatever the quaternion sign)
    err = (rot[[0, 200, 440, 700]] * WAYPOINTS.inv()).magnitude()
    assert err.max() <= 1e-12
    # world frame: R(t + h) ≈ exp(h ω) R(t), checked by central differences of the rotation
    h = 1e-5
    tm = t[1:-1]
    d = (s(tm + h) * s(tm - h).inv()).as_rotvec() / (2 * h)
    np.testing.assert_allclose(d, s(tm, 1), atol=1e-6)
    # α = dω/dt away from the knots (the jerk may jump at a knot: a C² curve, not C³)
    inner = np.all(np.abs(tm[:, None] - np.asarray(TIMES)[None]) > 2 * h, axis=1)
    dw = (s(tm + h, 1) - s(tm - h, 1)) / (2 * h)
    np.testing.assert_allclose(dw[inner], s(tm[inner], 2), atol=1e-5)


def test_holds_outside_the_knots_and_rejects_bad_order():
    s = trajgen.plan_spline(WAYPOINTS, [0.5, 1.5, 2.7, 4.0])
    before, after = s.derivatives(np.array([0.0, 0.25]), 2), s.derivatives(np.array([4.5]), 2)
    for res in (before, after):
        assert np.all(res[1] == 0) and np.all(res[2] == 0)
    assert quat.rotation_angle(before[0][0], WAYPOINTS[0].as_quat(scalar_first=True)) <= 1e-12
    with pytest.raises(trajgen.InputError):
        s(1.0, 4)


def test_untimed_spline_without_a_rate_keeps_the_limits_on_its_grid():
    s = trajgen.plan_spline(WAYPOINTS, max_angular_velocity=1.5, max_angular_acceleration=5.0)
    t = np.linspace(0, s.duration, 20_001)
    assert np.linalg.norm(s(t, 1), axis=1).max() <= 1.5 * (1 + 1e-3)
    assert np.linalg.norm(s(t, 2), axis=1).max() <= 5.0 * (1 + 1e-3)
    assert s.info["timing"]["ratio_to_lower_bound"] >= 1.0


def test_spherical_spline_takes_a_rotation():
    sp = trajgen.spherical_spline(WAYPOINTS, TIMES)
    q = quat.align_signs(WAYPOINTS.as_quat(scalar_first=True))
    np.testing.assert_allclose(sp.points, q, atol=1e-15)


def test_order_three_is_the_time_derivative_of_alpha():
    s = trajgen.plan_spline(WAYPOINTS, TIMES)
    t = np.linspace(0.05, 3.45, 341)
    t = t[np.all(np.abs(t[:, None] - s.knots[None]) > 1e-3, axis=1)]  # the jerk jumps at knots
    h = 1e-4
    # central difference of the exact α: error h²/6 |α‴| plus rounding ε|α|/h
    fd = (s(t + h, 2, exact=True) - s(t - h, 2, exact=True)) / (2 * h)
    np.testing.assert_allclose(s(t, 3), fd, atol=1e-5)
    np.testing.assert_allclose(s(t, 3), s(t, 3, exact=True), atol=1e-7 * np.abs(fd).max())


def test_fast_and_exact_evaluation_agree():
    s = trajgen.plan_spline(WAYPOINTS, TIMES)
    t = np.linspace(0, 3.5, 1001)
    assert quat.rotation_angle(s.quaternions(t), s.quaternions(t, exact=True)).max() <= 1e-11
    for order in (1, 2):
        fast, exact = s(t, order), s(t, order, exact=True)
        assert np.abs(fast - exact).max() <= 1e-9 * np.abs(exact).max()


def test_samples_carry_the_jerk_and_chunks_equal_one_shot():
    s = trajgen.plan_spline(WAYPOINTS, TIMES)
    whole = s.sample(200)
    np.testing.assert_allclose(whole.jerk, s(whole.t, 3), rtol=0, atol=1e-12 * np.abs(whole.jerk).max())
    pieces = list(s.iter_samples(200, chunk=97))
    assert [len(p) for p in pieces[:-1]] == [97] * (len(pieces) - 1) and sum(map(len, pieces)) == len(whole)
    again = list(s.sample(200, chunk=97))
    assert all(np.array_equal(a.as_array(), b.as_array()) for a, b in zip(pieces, again, strict=True))
    np.testing.assert_array_equal(np.concatenate([p.t for p in pieces]), whole.t)
    for name in ("q", "omega", "alpha", "jerk"):
        joined = np.concatenate([getattr(p, name) for p in pieces])
        ref = getattr(whole, name)
        np.testing.assert_allclose(joined, ref, rtol=0, atol=1e-14 * max(np.abs(ref).max(), 1.0))


def test_chunked_joint_columns_continue_across_pieces():
    from trajgen.robot.kinematics import annotate

    wrist = trajgen.load_wrist()
    s = trajgen.plan_spline(WAYPOINTS, TIMES)
    whole = annotate(s.sample(100), wrist)
    pieces = list(s.iter_samples(100, chunk=64, wrist=wrist))
    for name in ("joints", "joint_velocity", "joint_acceleration"):
        joined = np.concatenate([getattr(p, name) for p in pieces])
        np.testing.assert_allclose(joined, getattr(whole, name), rtol=0, atol=1e-10)


@pytest.mark.parametrize("chunk", [0, -5, 2.5, True, None])
def test_bad_chunk_and_rate(chunk):
    s = trajgen.plan_spline(WAYPOINTS, TIMES)
    with pytest.raises(trajgen.InputError, match="chunk"):
        list(s.iter_samples(100, chunk=chunk))
    with pytest.raises(trajgen.InputError, match="rate"):
        list(s.iter_samples(0))


# ------------------------------------------------------------------------------------------ frames
class _ScipyCurve:
    """A scipy ``RotationSpline`` as a curve on S³ for :class:`trajgen.OrientationSpline`: q from its rotations,
    q̇ = ½ q ⊗ ω_b and q̈ = ½ (q̇ ⊗ ω_b + q ⊗ ω̇_b) from its body-frame order 1 and 2 (scipy's own definition
    of what it returns, checked here by differences of its rotations)."""

    def __init__(self, spline):
        self.scipy, self.knots = spline, np.asarray(spline.times, float)

    def derivatives(self, u, order):
        q = self.scipy(u).as_quat(scalar_first=True)
        pure = [np.concatenate([np.zeros((len(u), 1)), self.scipy(u, k)], axis=1) for k in (1, 2)]
        qd = 0.5 * quat.multiply(q, pure[0])
        qdd = 0.5 * (quat.multiply(qd, pure[0]) + quat.multiply(q, pure[1]))
        return [q, qd, qdd][:order + 1]


def test_body_frame_is_what_scipys_rotation_spline_returns():
    from scipy.spatial.transform import RotationSpline

    rs = RotationSpline(TIMES, WAYPOINTS)
    t = np.linspace(0.01, 3.49, 349)
    # what scipy returns, independently of trajgen: order 1 is R(t)ᵀ Ṙ(t) (body), order 2 its time derivative
    h = 1e-6
    np.testing.assert_allclose(rs(t, 1), (rs(t).inv() * rs(t + h)).as_rotvec() / h, atol=1e-4)
    np.testing.assert_allclose(rs(t, 2), (rs(t + h, 1) - rs(t - h, 1)) / (2 * h), atol=1e-6)
    s = trajgen.OrientationSpline(_ScipyCurve(rs))
    for order in (1, 2):
        np.testing.assert_allclose(s(t, order, frame="body"), rs(t, order), atol=1e-12)
        # the world-frame default is R times scipy's value, not scipy's value
        np.testing.assert_allclose(s(t, order), rs(t).apply(rs(t, order)), atol=1e-12)
    assert np.abs(s(t, 1) - rs(t, 1)).max() > 0.5
    with pytest.raises(trajgen.InputError, match="frame must be"):
        s(t, 1, frame="tool")


def test_body_rates_of_the_samples_and_the_body_jerk():
    traj = trajgen.plan(WAYPOINTS, TIMES, rate=200)
    s, t = traj.spline, traj.t
    wb, ab, jb = traj.body_rates()
    R = traj.rotations()
    np.testing.assert_allclose(wb, R.inv().apply(traj.omega), atol=1e-13)
    np.testing.assert_allclose(ab, R.inv().apply(traj.alpha), atol=1e-12)
    for k, rate in enumerate((wb, ab, jb)):
        np.testing.assert_allclose(s(t, k + 1, frame="body"), rate, atol=1e-12)
    # order 3 in the body frame is the time derivative of order 2 there (away from the knots, where it jumps)
    inner = t[np.all(np.abs(t[:, None] - s.knots[None]) > 1e-3, axis=1)]
    h = 1e-4
    fd = (s(inner + h, 2, exact=True, frame="body") - s(inner - h, 2, exact=True, frame="body")) / (2 * h)
    np.testing.assert_allclose(s(inner, 3, exact=True, frame="body"), fd, atol=1e-5)
    tool_only = trajgen.Trajectory(t=t, q=traj.q, omega=traj.omega, alpha=traj.alpha)
    assert tool_only.body_rates()[2] is None
