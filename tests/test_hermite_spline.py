"""The stable C² spherical spline (``trajgen.splines.hermite_spline.spherical_spline``): C² in time, on the sphere, through the waypoints, smooth on rough data.

Continuity is checked at every joint by evaluating the two adjacent segments independently with
``casteljau.evaluate`` (left at t = 1, right at t = 0) and dividing the k-th t-derivative by h^k. Both sides
are closed-form evaluations of control points that the construction shares between segments
(position, velocity, covariant acceleration), so they agree up to rounding: a relative jump of 1e-9 of the
largest derivative at the knots is ~10⁶ ulps and leaves a wide margin, while any real kink
(a wrong h scaling, a non-shared derivative) is O(1).

Control legs are compared with the chord with the construction's own slack 1e-9 (rounding of distances).
"""

import functools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, RotationSpline

from trajgen.curves import casteljau
from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat
from trajgen.geometry import sphere
from trajgen.splines import hermite_spline
from trajgen.splines.hermite_spline import ambient_spline, normalised_jet, spherical_spline, waypoint_knots

from walks import random_walk_quats, rough_walk

C2_TOL = 1e-9
LEG_TOL = 1e-9
INTERP_TOL = 1e-12


# --------------------------------------------------------------------------- helpers
def one_sided(spline):
    """Left (t = 1 of segment i) and right (t = 0 of segment i+1) jets at the interior knots, time-scaled."""
    c = spline.control_points
    h = np.diff(spline.knots)
    m = len(c) - 1
    left = casteljau.evaluate(c[:-1], np.ones(m), 2)
    right = casteljau.evaluate(c[1:], np.zeros(m), 2)
    left = [left[k] / h[:-1, None] ** k for k in range(3)]
    right = [right[k] / h[1:, None] ** k for k in range(3)]
    return left, right


def assert_c2(spline, tol=C2_TOL):
    """Position, velocity and acceleration continuous at every knot (relative to the largest of each along the curve).

    Besides the relative ``tol``, a knot between short segments is allowed the rounding of its own
    derivatives: the points are stored to ε ≈ 1.1e-16 absolute (unit vectors), and the k-th derivative in
    time is a combination of them scaled by 1/h^k, so its rounding is ≈ C·ε/h^k (C = 64 covers the
    de Casteljau levels and the degree factors). Refinement makes h small exactly where the data are rough.
    """
    if spline.segments < 2:
        return
    left, right = one_sided(spline)
    h = np.diff(spline.knots)
    h_knot = np.minimum(h[:-1], h[1:])
    # scale: the largest derivative along the whole curve (knots alone may all be rest points)
    per = 8 if spline.segments < 1000 else 3
    frac = np.linspace(0.0, 1.0, per, endpoint=False)
    t = (spline.knots[:-1, None] + np.diff(spline.knots)[:, None] * frac).ravel()
    along = spline.derivatives(t, 2)
    for k in range(3):
        scale = max(np.abs(left[k]).max(), np.abs(right[k]).max(), np.abs(along[k]).max())
        if scale == 0:
            continue
        jump = np.abs(left[k] - right[k]).max(axis=1)
        allowed = tol * scale + 64 * np.finfo(float).eps / h_knot**k
        i = int(np.argmax(jump / allowed))
        assert jump[i] <= allowed[i], (f"derivative {k} jumps by {jump[i] / scale:.3g} (relative) at knot {i + 1}, "
                                       f"allowed {allowed[i] / scale:.3g}")


def assert_g2(spline, tol=1e-7):
    """Unit tangent and geodesic curvature vector continuous wherever the curve moves at a knot.

    Follows from C² (G2 is reparametrisation-invariant); checked on its own because G2 is the paper's
    continuity notion. The frame is formed from derivatives that agree to ~1e-15 relative, so the
    curvature (a quotient by the speed²) agrees to ~1e-15/|speed|²; knots slower than 1e-3 of the fastest
    are skipped (there the curvature itself is ill-conditioned, and C² covers them).
    """
    if spline.segments < 2:
        return
    left, right = one_sided(spline)
    speed = np.linalg.norm(left[1], axis=1)
    moving = speed > 1e-3 * max(speed.max(), 1e-300)
    frames = []
    for p, d1, d2 in (left, right):
        sp = np.linalg.norm(d1, axis=1)[moving]
        tangent = d1[moving] / sp[:, None]
        cov = d2[moving] - sphere.dot(p[moving], d2[moving])[:, None] * p[moving]
        normal = (cov - sphere.dot(cov, tangent)[:, None] * tangent) / sp[:, None] ** 2
        frames.append((tangent, normal))
    (t0, k0), (t1, k1) = frames
    assert np.abs(t0 - t1).max() <= tol
    kscale = max(1.0, np.abs(k0).max())
    assert np.abs(k0 - k1).max() <= tol * kscale


def assert_legs_within_chords(spline):
    z = spline.knot_points
    chord = sphere.distance(z[:-1], z[1:])
    legs = spline.max_control_leg()
    bad = legs > chord * (1 + LEG_TOL)
    assert not bad.any(), f"segment {int(np.argmax(bad))}: leg {legs[bad][0]:.6g} > chord {chord[bad][0]:.6g}"


def assert_interpolates(spline, points, times):
    got = spline.evaluate(times)
    assert np.all(np.isfinite(got))
    assert sphere.distance(got, points).max() <= INTERP_TOL


def assert_unit(spline, count=2000):
    t = np.linspace(spline.knots[0], spline.knots[-1], count)
    vals = spline.derivatives(t, 2)
    for v in vals:
        assert np.all(np.isfinite(v))
    assert np.abs(np.linalg.norm(vals[0], axis=1) - 1).max() <= 1e-12


def waypoint_times(spline):
    return spline.knots[waypoint_knots(spline)]


def assert_all(spline, points, times):
    assert np.all(np.isfinite(spline.control_points))
    np.testing.assert_array_equal(waypoint_times(spline), times)
    assert spline.info["inserted_knots"] == len(spline.knots) - len(points)
    assert_interpolates(spline, points, times)
    assert_c2(spline)
    assert_g2(spline)
    assert_legs_within_chords(spline)
    assert_unit(spline)


def smooth_rotvec(t):
    """An analytic rotation path (rotation vector as sums of sines), |rotvec| < 1.6 rad < π."""
    t = np.asarray(t, float)[..., None]
    return np.concatenate([0.9 * np.sin(0.7 * t) + 0.4 * np.sin(1.9 * t + 1.0),
                           0.7 * np.sin(1.1 * t + 0.3) + 0.2 * np.sin(2.3 * t),
                           0.8 * np.sin(0.5 * t + 2.0) + 0.3 * np.sin(1.7 * t + 0.5)], axis=-1)


def irregular_times(count, seed, lo=0.1, hi=0.4):
    rng = np.random.default_rng(seed)
    return np.concatenate([[0.0], np.cumsum(rng.uniform(lo, hi, count - 1))])


# --------------------------------------------------------------------------- the acceptance cases
def test_smooth_path_irregular_times():
    times = irregular_times(40, seed=3)
    q = quat.align_signs(Rotation.from_rotvec(smooth_rotvec(times)).as_quat(scalar_first=True))
    spline = spherical_spline(q, times)
    assert np.array_equal(spline.knots, times)
    assert spline.info["shrunk_knots"] == []  # smooth data never needs the safeguard
    assert_all(spline, q, times)


@pytest.fixture(scope="module")
def walk():
    q, ang = random_walk_quats(10_000, seed=7)
    return q, quat.align_signs(q), ang


def test_random_walk_10k_timed(walk):
    _, q, ang = walk
    # the walk's steps are the short way after sign alignment
    np.testing.assert_allclose(quat.rotation_angle(q[:-1], q[1:]), ang, atol=1e-9)
    assert np.all(np.einsum("ij,ij->i", q[1:], q[:-1]) >= 0)
    times = np.arange(len(q)) * 0.1
    spline = spherical_spline(q, times)
    assert spline.segments == len(spline.knots) - 1
    assert_all(spline, q, times)
    # the derivatives stay bounded along the chain (nothing grows): |ω| of a ≤ 60° step in 0.1 s,
    # an interpolant of it cannot exceed a few times the step rate
    t = np.linspace(0, times[-1], 50_001)
    qq, qd, _qdd = spline.derivatives(t, 2)
    assert np.linalg.norm(quat.angular_velocity(qq, qd), axis=1).max() < 10 * np.deg2rad(60) / 0.1


def test_random_walk_10k_untimed_chord_length(walk):
    _, q, _ = walk
    spline = spherical_spline(q)
    chord_t = np.concatenate([[0.0], np.cumsum(sphere.distance(q[:-1], q[1:]))])
    np.testing.assert_allclose(waypoint_times(spline), chord_t, rtol=0, atol=1e-9)
    assert spline.info["timed"] is False
    assert_all(spline, q, waypoint_times(spline))


def test_175_degree_steps_alternating_signs():
    n = 16
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    step = np.deg2rad(175)
    q = Rotation.from_rotvec(step * np.arange(n)[:, None] * axis).as_quat(scalar_first=True)
    q *= np.where(np.arange(n) % 2 == 1, -1.0, 1.0)[:, None]
    # also flip the sign as scipy hands it back, so the input has no consistent hemisphere
    a = quat.align_signs(q)
    # each step goes the short way: 175° of rotation = 87.5° on S³, never 185° (92.5°)
    np.testing.assert_allclose(sphere.distance(a[:-1], a[1:]), step / 2, atol=1e-12)
    times = np.arange(n) * 1.0
    spline = spherical_spline(a, times)
    assert_all(spline, a, times)
    # the rotation turns +175° about the axis per step: the S³ curve's relative rotation is about ±axis
    t = np.linspace(0, times[-1], 3001)
    qq, qd, _ = spline.derivatives(t, 2)
    w = quat.angular_velocity(qq / np.linalg.norm(qq, axis=1, keepdims=True), qd)
    # integral of ω along the axis = total rotation 175°·(n−1) (rest to rest, single-axis motion)
    assert np.abs(w - np.outer(w @ axis, axis)).max() <= 1e-9 * np.abs(w).max()
    total = np.trapezoid(w @ axis, t)
    assert total == pytest.approx(step * (n - 1), rel=1e-5)


def test_dwell_rests_holds_and_goes_on():
    rv = [[0, 0, 0], [0.5, 0, 0], [0.5, 0, 0], [0.5, 0.7, 0.2], [0.1, 0.7, 0.9]]
    q = quat.align_signs(Rotation.from_rotvec(rv).as_quat(scalar_first=True))
    times = np.array([0.0, 1.0, 2.5, 3.5, 4.0])
    spline = spherical_spline(q, times)
    assert spline.info["dwells"] == [1]
    assert_c2(spline)
    assert_legs_within_chords(spline)
    assert_interpolates(spline, q, times)
    hold = np.linspace(1.0, 2.5, 301)
    p, d1, d2 = spline.derivatives(hold, 2)
    assert np.abs(d1).max() <= 1e-12 and np.abs(d2).max() <= 1e-12
    assert sphere.distance(p, q[1]).max() <= 1e-12
    # it moves before and after
    assert np.linalg.norm(spline.evaluate(0.5, 1)) > 0.1
    assert np.linalg.norm(spline.evaluate(3.0, 1)) > 0.1


def test_repeat_without_time_is_an_error():
    q = Rotation.from_rotvec([[0, 0, 0], [0.5, 0, 0], [0.5, 0, 0], [1, 0, 0]]).as_quat(scalar_first=True)
    with pytest.raises(InputError):
        spherical_spline(q)
    with pytest.raises(ValueError):
        spherical_spline(q)


def test_given_boundary_derivatives_are_met_exactly():
    times = irregular_times(12, seed=5)
    q = quat.align_signs(Rotation.from_rotvec(smooth_rotvec(times)).as_quat(scalar_first=True))
    v0 = sphere.project_tangent(q[0], np.array([0.1, -0.2, 0.3, 0.05]))
    a1 = sphere.project_tangent(q[-1], np.array([0.0, 0.4, -0.1, 0.2]))
    spline = spherical_spline(q, times, velocity=(v0, None), acceleration=(None, a1))
    _, d1s, d2s = spline.derivatives(times[:1], 2)
    _, d1e, d2e = spline.derivatives(times[-1:], 2)
    np.testing.assert_allclose(d1s[0], v0, atol=1e-12)
    cov_s = d2s[0] - np.dot(d2s[0], q[0]) * q[0]
    assert np.abs(cov_s).max() <= 1e-12  # start acceleration defaulted to zero
    assert np.abs(d1e).max() <= 1e-12
    cov_e = d2e[0] - np.dot(d2e[0], q[-1]) * q[-1]
    np.testing.assert_allclose(cov_e, a1, atol=1e-12)
    assert_c2(spline)


def test_default_is_rest_to_rest():
    times = irregular_times(8, seed=9)
    q = quat.align_signs(Rotation.from_rotvec(smooth_rotvec(times)).as_quat(scalar_first=True))
    spline = spherical_spline(q, times)
    for t in (times[0], times[-1]):
        _, d1, d2 = spline.derivatives(np.array([t]), 2)
        assert np.abs(d1).max() <= 1e-12 and np.abs(d2).max() <= 1e-12


def test_two_points_and_few_points():
    rng = np.random.default_rng(2)
    for n in (2, 3, 5, 6):
        z = rng.normal(size=(n, 4))
        z /= np.linalg.norm(z, axis=1, keepdims=True)
        z = quat.align_signs(z)
        times = np.arange(n, dtype=float) * 0.7
        assert_all(spherical_spline(z, times), z, times)


@pytest.mark.parametrize("times, match", [
    ([0.0, 1.0, 1.0], "increase"),
    ([0.0, 2.0, 1.0], "increase"),
    ([-1.0, 0.0, 1.0], "negative"),
    ([0.0, np.nan, 1.0], "finite"),
    ([0.0, 1.0], "shape"),
])
def test_bad_times_rejected(times, match):
    z = np.eye(4)[:3]
    with pytest.raises(InputError, match=match):
        spherical_spline(z, times)


def test_bad_points_rejected():
    with pytest.raises(InputError):
        spherical_spline(np.array([[1.0, 0, 0, 0]]), [0.0])
    with pytest.raises(InputError, match="norm"):
        spherical_spline(np.array([[1.0, 0, 0, 0], [0, 2.0, 0, 0]]), [0.0, 1.0])
    z = spherical_spline(np.array([[1.0, 0, 0, 0], [0, 2.0, 0, 0]]), [0.0, 1.0], normalize=True).points
    np.testing.assert_allclose(z, [[1, 0, 0, 0], [0, 1, 0, 0]], atol=1e-15)
    with pytest.raises(InputError, match="method"):
        spherical_spline(np.eye(4)[:2], method="nope")


def uneven_steps(seed=11, n=60):
    """Tiny and huge steps at random, doubling back: data no smooth interpolant fits with short legs."""
    rng = np.random.default_rng(seed)
    steps = np.where(rng.random(n - 1) < 0.5, 0.01, 1.4)
    z = [np.array([1.0, 0, 0, 0])]
    for s in steps:
        d = sphere.project_tangent(z[-1], rng.normal(size=4))
        z.append(sphere.exp_map(z[-1], s * d / np.linalg.norm(d)))
    return np.array(z), np.arange(n) * 0.05


def test_wildly_uneven_steps_are_refined_and_keep_c2():
    z, times = uneven_steps()
    spline = spherical_spline(z, times)
    assert spline.info["inserted_knots"] > 0, "expected knots on the ambient curve between the waypoints"
    assert spline.info["shrunk_knots"] == []  # refinement alone makes every leg short
    assert_all(spline, z, times)


def test_last_resort_without_refinement_keeps_c2_and_short_legs(monkeypatch):
    """With refinement switched off the documented last resort bends the knot derivatives instead."""
    monkeypatch.setattr(hermite_spline, "MAX_DEPTH", 0)
    z, times = uneven_steps()
    spline = spherical_spline(z, times)
    assert spline.info["inserted_knots"] == 0
    assert spline.info["shrunk_knots"], "expected the last resort to act on this data"
    assert_all(spline, z, times)


# --------------------------------------------------------------------------- end jets in closed form
@st.composite
def bezier_controls(draw):
    """A Bézier curve of degree 1-7 (mostly quintic) on S^m whose legs are geodesic steps of 0 (a rest end)
    to 2.5 rad in random directions."""
    dim = draw(st.sampled_from([3, 4, 6]))
    degree = draw(st.one_of(st.just(5), st.integers(1, 7)))
    legs = draw(st.lists(st.one_of(st.just(0.0), st.floats(0.01, 2.5)), min_size=degree, max_size=degree))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    x = [rng.normal(size=dim)]
    x[0] /= np.linalg.norm(x[0])
    for leg in legs:
        d = sphere.project_tangent(x[-1], rng.normal(size=dim))
        x.append(sphere.exp_map(x[-1], leg * d / np.linalg.norm(d)))
    return np.array(x)


@settings(max_examples=120, deadline=None)
@given(bezier_controls())
def test_end_jets_match_the_differentiated_recursion(ctrl):
    """start_jet (exp-log series at t = 0) and the end jerk used by refine against the order-3 recursion:
    two exact evaluations, so they agree to rounding (amplified at most ~ε/θ by the shortest nonzero leg)."""
    from trajgen.curves.jet_casteljau import start_jet

    ref = casteljau.evaluate(ctrl[None], np.zeros(1), 3)
    got = start_jet(ctrl[None])
    for k in range(4):
        np.testing.assert_allclose(got[k], ref[k], rtol=0, atol=1e-10 * (1 + np.abs(ref[k]).max()))
    h = 0.3
    ends = hermite_spline._end_third_derivatives(ctrl[None], np.array([h]))[0]
    want = np.concatenate(casteljau.evaluate(np.stack([ctrl, ctrl]), np.array([0.0, 1.0]), 3)[3:]) / h**3
    np.testing.assert_allclose(ends, want, rtol=0, atol=1e-10 * (1 + np.abs(want).max()))


# --------------------------------------------------------------------------- hypothesis: S², S³, S⁵
@st.composite
def sphere_data(draw):
    dim = draw(st.sampled_from([3, 4, 6]))
    n = draw(st.integers(2, 14))
    steps = draw(st.lists(st.floats(0.05, 1.5), min_size=n - 1, max_size=n - 1))
    gaps = draw(st.lists(st.floats(0.05, 3.0), min_size=n - 1, max_size=n - 1))
    t0 = draw(st.floats(0.0, 5.0))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    z = [rng.normal(size=dim)]
    z[0] /= np.linalg.norm(z[0])
    for s in steps:
        d = sphere.project_tangent(z[-1], rng.normal(size=dim))
        z.append(sphere.exp_map(z[-1], s * d / np.linalg.norm(d)))
    z = np.array(z)
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    times = t0 + np.concatenate([[0.0], np.cumsum(gaps)])
    return z, times


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sphere_data())
def test_property_random_spheres(data):
    z, times = data
    spline = spherical_spline(z, times)
    assert_interpolates(spline, z, times)
    assert_unit(spline, count=400)
    assert_c2(spline)
    assert_legs_within_chords(spline)


@settings(max_examples=30, deadline=None)
@given(sphere_data())
def test_property_random_spheres_untimed(data):
    z, _ = data
    spline = spherical_spline(z)
    assert_interpolates(spline, z, waypoint_times(spline))
    assert_c2(spline)
    assert_legs_within_chords(spline)


@pytest.mark.parametrize("timed", [True, False])
def test_doubling_back_keeps_every_joint_moving_and_g2(timed):
    """Random walks double back at many knots; refinement follows the ambient curve there instead of
    stopping, so every joint keeps a tangent and G2 holds at all of them (none skipped)."""
    q = quat.align_signs(random_walk_quats(3000, seed=7)[0])
    spline = spherical_spline(q, np.arange(len(q)) * 0.1 if timed else None)
    assert spline.info["inserted_knots"] > 10  # refinement really acted
    left, right = one_sided(spline)
    speed = np.linalg.norm(left[1], axis=1)
    assert speed.min() > 0
    for (p, d1, d2), (_, e1, e2) in [(left, right)]:
        t0, t1 = d1 / speed[:, None], e1 / np.linalg.norm(e1, axis=1)[:, None]
        # one-sided derivatives agree to ~1e-15 of the largest, so tangents to ~1e-15 / speed
        assert np.abs(t0 - t1).max() <= 1e-13 * np.abs(d1).max() / speed.min()

        def normal(d1_, d2_, tangent, p=p):
            cov = d2_ - sphere.dot(p, d2_)[:, None] * p
            return (cov - sphere.dot(cov, tangent)[:, None] * tangent) / (np.linalg.norm(d1_, axis=1)[:, None] ** 2)

        k0, k1 = normal(d1, d2, t0), normal(e1, e2, t1)
        scale = np.maximum(np.linalg.norm(k0, axis=1), 1.0)
        assert (np.linalg.norm(k0 - k1, axis=1) / scale).max() <= 1e-12 * (np.abs(d2).max() + 1) / speed.min() ** 2
    assert_legs_within_chords(spline)


# --------------------------------------------------------------------------- smooth data keeps its fidelity
@pytest.mark.parametrize("seed", [3, 4, 5])
def test_smooth_path_deviation_a_tenth_of_rotation_splines(seed):
    """Waypoints on a known analytic path: the interpolant's largest deviation from it (interior, dense)
    is at most 0.1× that of scipy's RotationSpline on the same waypoints (measured 0.04-0.09×)."""
    times = irregular_times(40, seed=seed)
    true = Rotation.from_rotvec(smooth_rotvec(times))
    spline = spherical_spline(true, times)
    assert spline.info["inserted_knots"] == 0 and spline.info["shrunk_knots"] == []
    t = np.linspace(times[2], times[-3], 20_001)
    truth = Rotation.from_rotvec(smooth_rotvec(t))
    ours = Rotation.from_quat(spline.evaluate(t), scalar_first=True)
    ref = RotationSpline(times, true)(t)
    assert (truth * ours.inv()).magnitude().max() <= 0.1 * (truth * ref.inv()).magnitude().max()


# --------------------------------------------------------------------------- rough waypoints: no spikes
RATE = 2000.0
#: step of the central difference of RotationSpline's exact α (its jerk, which scipy does not give):
#: inside a segment the error is h²/6·|α⃛| ~ 1e-10 of the jerk; across a knot it averages the two one-sided
#: jerks, which cannot raise the peak
RS_STEP = 1e-5


def rates(q, qd, qdd, qddd):
    return quat.angular_velocity(q, qd), quat.angular_acceleration(q, qdd), quat.angular_jerk(q, qd, qdd, qddd)


def smoothness(alpha, jerk):
    """Peak |α|, peak |jerk| and RMS |α|."""
    a, j = np.linalg.norm(alpha, axis=1), np.linalg.norm(jerk, axis=1)
    return np.array([a.max(), j.max(), np.sqrt(np.mean(a * a))])


#: rough walks (seed, waypoints)
ROUGH_SETS = [(0, 60), (13, 150), (7, 400), (16, 60)]
#: peak |α|, peak jerk and RMS |α| against RotationSpline's on the same waypoints
SMOOTHER_THAN_ROTATION_SPLINE = np.array([0.9, 1.5, 1.35])


@functools.cache
def rough_case(seed, count):
    """A rough walk (tests/walks.py) sampled at 2 kHz over its interior (third to third-last waypoint):
    the spline, RotationSpline, and the ambient curve p/|p| that the construction follows."""
    q, times = rough_walk(seed, count)
    rot = Rotation.from_quat(q, scalar_first=True)
    spline = spherical_spline(rot, times)
    t = np.arange(np.ceil(times[2] * RATE), np.floor(times[-3] * RATE)) / RATE
    omega, alpha, jerk = rates(*spline.derivatives(t, 3))
    rs = RotationSpline(times, rot)
    rs_jerk = (rs(t + RS_STEP, 2) - rs(t - RS_STEP, 2)) / (2 * RS_STEP)
    c4 = rates(*normalised_jet(ambient_spline(quat.align_signs(q), times), t))
    return dict(q=q, times=times, spline=spline, omega=omega, alpha=alpha,
                ours=smoothness(alpha, jerk), rs=smoothness(rs(t, 2), rs_jerk), c4=smoothness(c4[1], c4[2]))


@pytest.fixture(params=ROUGH_SETS, ids=lambda p: f"seed{p[0]}-{p[1]}")
def rough(request):
    return rough_case(*request.param)


def test_rough_walk_follows_its_c4_curve(rough):
    """The curve keeps at most the roughness of the ambient curve p/|p| it converges to: refinement stops when
    the third derivative is within 5 % (JERK_TOL) of q⃛ on every segment (measured ≤ 3 % over 20 walks)."""
    ratio = rough["ours"] / rough["c4"]
    assert np.all(ratio <= 1.05), ratio
    assert rough["spline"].info["inserted_knots"] > 0


def test_rough_walks_smoother_than_rotation_spline():
    """Peak |α| ≤ 0.9×, peak jerk ≤ 1.5× and RMS |α| ≤ 1.35× RotationSpline's on the same waypoints, on
    every walk where the ambient curve p/|p| itself is that smooth, which must be most of them (the bench's
    smoothness table counts them over more walks); where it is not, the spline follows p/|p| (the
    previous test). Which walks qualify is computed, never labelled."""
    bound = SMOOTHER_THAN_ROTATION_SPLINE
    cases = [rough_case(*walk) for walk in ROUGH_SETS]
    where_c4_is = [c for c in cases if np.all(c["c4"] / c["rs"] <= bound)]
    assert len(where_c4_is) >= 3
    for c in where_c4_is:
        assert np.all(c["ours"] / c["rs"] <= bound), c["ours"] / c["rs"]


def test_rough_walk_alpha_is_the_derivative_of_omega(rough):
    """α sampled at 2 kHz agrees with the central difference of the sampled ω within 2 % of peak |α|
    (the difference's own error is dt²/6·|d²α/dt²|, a spike would break it)."""
    omega, alpha = rough["omega"], rough["alpha"]
    diff = (omega[2:] - omega[:-2]) * (RATE / 2)
    assert np.abs(diff - alpha[1:-1]).max() <= 0.02 * np.linalg.norm(alpha, axis=1).max()


def test_rough_walk_is_c2_on_the_sphere_through_the_waypoints(rough):
    spline = rough["spline"]
    q = quat.align_signs(rough["q"])
    np.testing.assert_array_equal(waypoint_times(spline), rough["times"])
    assert_interpolates(spline, q, rough["times"])
    assert_c2(spline)
    assert_legs_within_chords(spline)
    assert_unit(spline)


def test_no_knots_where_the_ambient_curve_nears_the_centre(monkeypatch):
    """q = p/|p| is not followed where |p| is small (its derivatives grow like 1/|p|^k): no segment on which
    |p| drops below MIN_RADIUS (at nine equally spaced times) is split. Raised to 0.9 here so that a rough
    walk crosses it."""
    monkeypatch.setattr(hermite_spline, "MIN_RADIUS", 0.9)
    q, times = rough_walk(0, 60)
    z = quat.align_signs(q)
    ambient = ambient_spline(z, times)
    dense = np.linspace(times[0], times[-1], 20_001)
    assert np.linalg.norm(ambient(dense), axis=1).min() < 0.9  # the walk does dip below it
    spline = spherical_spline(z, times)
    inserted = np.setdiff1d(np.arange(len(spline.knots)), waypoint_knots(spline))
    assert len(inserted) > 0
    # an inserted knot is the middle of a segment that stayed outside the radius, so it is outside too
    assert np.linalg.norm(ambient(spline.knots[inserted]), axis=1).min() >= 0.9
    assert_all(spline, z, times)


# --------------------------------------------------------------------------- the refinement's bookkeeping
@pytest.mark.parametrize("data", ["one split", "rough"])
def test_refined_controls_are_the_hermite_segments_of_the_refined_knots(data):
    """The refinement appends knots and reorders at the end (in place when few segments split); its
    control points, legs and chords must be those of the returned knots in time order, computed afresh."""
    if data == "rough":
        q, times = rough_walk(2, 300)
        z = quat.align_signs(q)
    else:  # a smooth walk with one long step: a split or two among many segments
        z, _ = random_walk_quats(400, 8, 1.0, 5.0)
        z = quat.align_signs(z)
        times = np.arange(len(z)) * 0.1
        times[200:] += 5.0
    curve = ambient_spline(z, times)
    v, a, jerk, jerk_in = hermite_spline._knot_jets(curve)
    kz, kt, kv, ka, way, ctrl, legs, chord = hermite_spline._refine(hermite_spline._AmbientJets(curve), z.T, times,
                                                                    v, a, jerk, jerk_in)
    assert 0 < (~way).sum() and np.all(np.diff(kt) > 0)
    np.testing.assert_array_equal(kt[way], times)
    np.testing.assert_array_equal(kz[way], z)
    fresh, fresh_legs = hermite_spline.hermite_controls(kz, kt, kv, ka)
    np.testing.assert_allclose(ctrl, fresh, rtol=0, atol=1e-15)
    np.testing.assert_allclose(legs, fresh_legs, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(chord, sphere.distance(kz[:-1], kz[1:]), rtol=1e-13, atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 40), st.integers(0, 2**32 - 1))
def test_copy_rows_in_place_moves_rows_like_fancy_indexing(count, seed):
    """Rows of a buffer's start moving towards its end (where ≥ rows, both increasing) land as with a
    fancy-indexed copy from a separate array."""
    rng = np.random.default_rng(seed)
    rows = np.sort(rng.choice(count + 5, size=count, replace=False))
    where = rows + np.cumsum(rng.integers(0, 3, size=count))  # increasing, never left of the source
    buffer = rng.normal(size=(int(where[-1]) + 3, 3, 2))
    want = buffer[rows].copy()
    hermite_spline._copy_rows(buffer, where, buffer[: int(rows[-1]) + 1], rows)
    np.testing.assert_array_equal(buffer[where], want)


def test_end_jerks_from_the_near_points_are_those_of_the_assembled_segments():
    """The rounds take β⃛ at both ends from the four points next to each end as the inner controls give them;
    they must be the end jerks of the assembled segments (start_jet on their control points)."""
    q, times = rough_walk(5, 80)
    z = quat.align_signs(q)
    v, a = hermite_spline.knot_derivatives(z, times)
    lo = np.arange(len(z) - 1)
    near, h, _ = hermite_spline._near_points(z.T, times, v.T, a.T, lo, lo + 1)
    got = hermite_spline._end_jerks(near, h)
    want = hermite_spline._end_third_derivatives(hermite_spline._assemble(near), h)
    np.testing.assert_allclose(got[:, : len(lo)].T, want[:, 0], rtol=0, atol=1e-12 * np.abs(want).max())
    np.testing.assert_allclose(got[:, len(lo):].T, want[:, 1], rtol=0, atol=1e-12 * np.abs(want).max())


def test_radius_along_is_the_smallest_of_nine_samples():
    """|p| is evaluated only strictly inside a segment, off its middle, which is given: the minimum over the
    nine equally spaced samples whenever the ends are not lower (they are knots: on the sphere or checked)."""
    q, times = rough_walk(0, 60)
    ambient = ambient_spline(quat.align_signs(q), times)
    lo, hi = times[:-1], times[1:]
    mid = 0.5 * (lo + hi)
    got = hermite_spline._radius_along(ambient, lo, hi, np.linalg.norm(ambient(mid), axis=1))
    samples = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, 9)
    want = np.linalg.norm(ambient(samples.ravel()), axis=1).reshape(samples.shape).min(axis=1)
    ends = np.minimum(np.linalg.norm(ambient(lo), axis=1), np.linalg.norm(ambient(hi), axis=1))
    inner = want < ends
    assert inner.any()
    np.testing.assert_allclose(got[inner], want[inner], rtol=1e-15)
