"""The paper's G¹/G²/C² constructions: Table 1, Examples 1–2, random acceptance data, constraints, failures."""


import numpy as np
import pytest

# the paper's published data, transcribed once (trajgen/paper_examples.py prints them beside ours)
from trajgen.app.paper_examples import START1, START2, TABLE1, TABLE1_TAU1, TABLE1_TAU2
from trajgen.app.paper_examples import Z as Z1
from trajgen.curves.bezier import (
    controls_from_derivatives,
    de_casteljau,
    endpoint_curvatures,
    endpoint_tangents,
    r_end,
)
from trajgen.errors import InfeasibleSplineError, InputError
from trajgen.geometry import sphere
from trajgen.splines.paper_spline import (
    TAU_PEAK,
    TSIN_PEAK,
    c2_spline,
    g1_spline,
    g2_spline,
    leg_limit,
    solve_tau1,
    solve_tau2,
    tau1_feasible_intervals,
)

from walks import sphere_walk


# --------------------------------------------------------------------------- helpers
def walk(rng, m, k, lo=0.3, hi=1.2):
    """k geodesic steps of random direction and length in [lo, hi] on S^m."""
    return sphere_walk(rng, m, k, lo, hi)


def frame(d1, d2):
    """Unit tangent and (ambient) curvature vector from the first two derivatives of any parametrisation."""
    sp = np.linalg.norm(d1)
    t = d1 / sp
    return t, (d2 - np.dot(d2, t) * t) / sp**2


def joint_frames(spline, j):
    """(T, κ) just before and just after knot j, from the curve's own derivatives."""
    left = de_casteljau(spline.control_points[j - 1], 1.0, 2)
    u = spline.knots[j]
    right = [spline.evaluate(u, 0), spline.evaluate(u, 1), spline.evaluate(u, 2)]
    np.testing.assert_allclose(left[0], right[0], atol=1e-12)
    h0 = spline.knots[j] - spline.knots[j - 1]
    return frame(left[1] / h0, left[2] / h0**2), frame(right[1], right[2])


def assert_g2(spline, tan_tol=1e-6, curv_tol=1e-4):
    for j in range(1, spline.segments):
        (t0, k0), (t1, k1) = joint_frames(spline, j)
        assert np.linalg.norm(t0 - t1) <= tan_tol, f"tangent jump at joint {j}"
        scale = max(np.linalg.norm(k0), np.linalg.norm(k1))
        assert np.linalg.norm(k0 - k1) <= curv_tol * scale, f"curvature jump at joint {j}"


def assert_on_sphere_and_interpolates(spline, points):
    u = np.linspace(0, spline.segments, 2001)
    b = spline.evaluate(u)
    assert np.all(np.isfinite(b))
    assert np.max(np.abs(np.linalg.norm(b, axis=-1) - 1)) <= 1e-12
    np.testing.assert_allclose(spline.evaluate(np.arange(spline.segments + 1.0)), points, atol=1e-9, rtol=0)


# --------------------------------------------------------------------------- Example 1 / Table 1
def test_table1_every_entry():
    sp = g2_spline(Z1, start=START1, normalize=True)
    assert sp.control_points.shape == (4, 4, 3)
    # inputs are rounded to 4 (table) / 7 digits: every entry within ±3e-4
    np.testing.assert_allclose(sp.control_points, TABLE1, atol=3e-4, rtol=0)
    np.testing.assert_allclose(sp.tau1, TABLE1_TAU1, atol=3e-4, rtol=0)
    np.testing.assert_allclose(sp.tau2, TABLE1_TAU2, atol=3e-4, rtol=0)
    # Section 5, Example 1: Table 1 is the unconstrained optimum of (14), (15), neither constraint active
    assert not sp.info["active_14"].any() and not sp.info["active_15"].any()
    x = sp.control_points
    th = sphere.distance(x[:-1, 0], x[:-1, 1]), sphere.distance(x[:-1, 2], x[:-1, 3])
    np.testing.assert_allclose(sp.tau1, (th[0] + th[1]) / 2, rtol=1e-14)
    assert_g2(sp)


def test_example1_g2_matches_theorem4_at_joints():
    sp = g2_spline(Z1, start=START1, normalize=True)
    for j in range(1, 4):
        (t0, k0), _ = joint_frames(sp, j)
        te = endpoint_tangents(sp.control_points[j - 1])[1]
        ke = endpoint_curvatures(sp.control_points[j - 1])[1]
        np.testing.assert_allclose(t0, te, atol=1e-12)
        np.testing.assert_allclose(k0, ke, atol=1e-10 * np.linalg.norm(ke))
        np.testing.assert_allclose(endpoint_curvatures(sp.control_points[j])[0], ke, atol=1e-10 * np.linalg.norm(ke))


def test_c2_on_example1_is_c2():
    sp = c2_spline(Z1, start=START1, normalize=True)
    assert_on_sphere_and_interpolates(sp, Z1 / np.linalg.norm(Z1, axis=1, keepdims=True))
    for j in range(1, sp.segments):
        left = de_casteljau(sp.control_points[j - 1], 1.0, 2)
        right = sp.derivatives(float(j), 2)
        for k in (1, 2):
            scale = np.linalg.norm(right[k])
            assert np.linalg.norm(left[k] - right[k]) <= 1e-9 * scale, (j, k)
    # τ₁ = θ_{n−1}: x₁ of the next segment is the reflection of x_{n−1} through the joint
    x = sp.control_points
    np.testing.assert_allclose(x[1:, 1], sphere.reflect(x[:-1, 3], x[:-1, 2]), atol=1e-14)


def test_c2_fails_on_example2_names_joint_and_sigma():
    with pytest.raises(InfeasibleSplineError, match=r"joint 1 .*\|σ\| = [0-9.]+ > sqrt\(π² − ε\)"):
        c2_spline(Z1, start=START2, normalize=True)


def test_g2_works_on_example2():
    sp = g2_spline(Z1, start=START2, normalize=True)
    zn = Z1 / np.linalg.norm(Z1, axis=1, keepdims=True)
    assert np.all(np.isfinite(sp.control_points)) and np.all(np.isfinite(sp.tau1))
    assert_on_sphere_and_interpolates(sp, zn)
    assert_g2(sp)
    np.testing.assert_allclose(sp.control_points[0, 1:3], START2 / np.linalg.norm(START2, axis=1, keepdims=True))


# --------------------------------------------------------------------------- acceptance: random data
@pytest.mark.parametrize("m", [2, 3, 5])
@pytest.mark.parametrize("seed", range(6))
def test_random_g2_default_start(m, seed):
    z = walk(np.random.default_rng(1000 * m + seed), m, 4)
    sp = g2_spline(z)
    assert sp.control_points.shape == (4, 4, m + 1)
    assert sp.tau1.shape == sp.tau2.shape == (3,)
    assert sp.info["start"] == "geodesic"
    assert_on_sphere_and_interpolates(sp, z)
    assert_g2(sp)
    assert np.all(sp.max_control_leg() <= leg_limit(1e-3) + 1e-9)


def test_default_start_is_geodesic():
    z = walk(np.random.default_rng(5), 3, 2)
    sp = g2_spline(z)
    x = sp.control_points[0]
    np.testing.assert_allclose(x[1], sphere.geodesic(1 / 3, z[0], z[1]), atol=1e-15)
    np.testing.assert_allclose(x[2], sphere.geodesic(2 / 3, z[0], z[1]), atol=1e-15)
    b, v, a = sp.derivatives(0.0, 2)
    np.testing.assert_allclose(np.linalg.norm(v), sphere.distance(z[0], z[1]), rtol=1e-13)
    assert np.linalg.norm(a - np.dot(a, b) * b) <= 1e-12  # zero covariant acceleration


@pytest.mark.parametrize("degree", [4, 5])
def test_g2_higher_degree(degree):
    z = walk(np.random.default_rng(degree), 3, 4)
    sp = g2_spline(z, degree=degree)
    assert sp.control_points.shape == (4, degree + 1, 4)
    assert_on_sphere_and_interpolates(sp, z)
    assert_g2(sp)


@pytest.mark.parametrize("degree", [2, 3, 5])
def test_g1_is_g1(degree):
    z = walk(np.random.default_rng(10 + degree), 2, 4)
    sp = g1_spline(z, degree=degree)
    assert sp.control_points.shape == (4, degree + 1, 3)
    assert_on_sphere_and_interpolates(sp, z)
    for j in range(1, 4):
        (t0, _), (t1, _) = joint_frames(sp, j)
        assert np.linalg.norm(t0 - t1) <= 1e-12
    np.testing.assert_allclose(sp.control_points[1:, 0], sp.control_points[:-1, -1])
    # x₁ at distance τ₁ from the joint (eq. 3)
    np.testing.assert_allclose(sphere.distance(sp.control_points[1:, 0], sp.control_points[1:, 1]), sp.tau1)


def test_g1_explicit_tau1_and_mirror():
    z = walk(np.random.default_rng(3), 3, 3)
    sp = g1_spline(z, tau1=[0.2, 0.3])
    np.testing.assert_allclose(sp.tau1, [0.2, 0.3])
    x = sp.control_points
    # symmetric segments: d(x₂, x₃) = d(x₀, x₁)
    np.testing.assert_allclose(sphere.distance(x[1:, 2], x[1:, 3]), sphere.distance(x[1:, 0], x[1:, 1]), rtol=1e-12)
    with pytest.raises(InputError, match="joint 2"):
        g1_spline(z, tau1=[0.2, 4.0])


def test_two_points_single_segment():
    z = walk(np.random.default_rng(0), 2, 1)
    sp = g2_spline(z)
    assert sp.control_points.shape == (1, 4, 3) and sp.tau1.shape == (0,)
    assert_on_sphere_and_interpolates(sp, z)


# --------------------------------------------------------------------------- constraints (14), (15)
def constrained_case(sv, sa):
    """Three points and a start whose first segment bends hard (large middle leg, turning end)."""
    z0 = np.array([1.0, 0, 0])
    z1 = sphere.exp_map(z0, np.array([0, 0.8, 0]))
    z2 = sphere.exp_map(z1, sphere.project_tangent(z1, np.array([0, 0.3, 0.6])))
    x1, x2 = controls_from_derivatives(z0, np.array([0, sv, 0]), np.array([0, 0, sa]), 3)
    return np.array([z0, z1, z2]), np.array([x1, x2])


def check_constraints(sp, eps=1e-3):
    for j in range(1, sp.segments):
        prev = sp.control_points[j - 1]
        t1, t2 = sp.tau1[j - 1], sp.tau2[j - 1]
        thl = sphere.distance(prev[2], prev[3])
        a = t1 * np.sin(t1) * np.linalg.norm(r_end(prev)) / (thl * np.sin(thl))
        assert eps <= t1 <= np.pi - eps
        assert a <= np.pi - eps + 1e-12                       # (14)
        assert a**2 + (t2 * t1) ** 2 <= np.pi**2 - eps + 1e-12  # (15)
        # |σ| (13) equals the new middle leg θ₁
        th1 = sphere.distance(sp.control_points[j, 1], sp.control_points[j, 2])
        np.testing.assert_allclose(th1, np.sqrt(a**2 + (t2 * t1) ** 2), rtol=1e-9)


def test_constraint_14_active():
    z, start = constrained_case(0.8, 19.0)
    sp = g2_spline(z, start=start)
    assert sp.info["active_14"][0] and sp.info["active_15"][0]
    assert sp.tau1[0] < sp.info["tau1_unconstrained"][0]
    check_constraints(sp)
    # the bound is tight at the constrained optimum (nearest feasible point of a convex quadratic)
    prev = sp.control_points[0]
    thl = sphere.distance(prev[2], prev[3])
    t1 = sp.tau1[0]
    a = t1 * np.sin(t1) * np.linalg.norm(r_end(prev)) / (thl * np.sin(thl))
    np.testing.assert_allclose(a, np.pi - 1e-3, rtol=1e-12)
    assert_on_sphere_and_interpolates(sp, z)
    assert_g2(sp)


def test_constraint_15_active_alone():
    z, start = constrained_case(0.8, 18.0)
    sp = g2_spline(z, start=start)
    assert not sp.info["active_14"][0] and sp.info["active_15"][0]
    assert -1 < sp.tau2[0] < 0
    np.testing.assert_allclose(sp.tau1[0], sp.info["tau1_unconstrained"][0])
    check_constraints(sp)
    # (15) tight: |σ|² = π² − ε
    np.testing.assert_allclose(sp.info["sigma_norm"][0] ** 2, np.pi**2 - 1e-3, rtol=1e-12)
    assert_on_sphere_and_interpolates(sp, z)
    assert_g2(sp)


def test_tau1_feasible_set_two_intervals():
    eps = 1e-3
    c = 2.0  # bound (π − ε)/2 ≈ 1.57 < TSIN_PEAK: two intervals
    ivs = tau1_feasible_intervals(c, eps)
    assert len(ivs) == 2
    (lo1, a1), (a2, hi2) = ivs
    assert lo1 == eps and hi2 == np.pi - eps and a1 < TAU_PEAK < a2
    np.testing.assert_allclose([a1 * np.sin(a1) * c, a2 * np.sin(a2) * c], np.pi - eps, rtol=1e-14)
    # τ* inside the gap: nearest end point; τ* in a feasible part: itself
    rn_norm = c * 1.0 * np.sin(1.0)  # θ_{n−1} = 1
    for target, expect in [(2.0, a1 if 2.0 - a1 < a2 - 2.0 else a2), (0.5, 0.5), (3.0, 3.0)]:
        tau, tstar, active = solve_tau1(2 * target - 1.0, 1.0, rn_norm, eps)
        assert tstar == pytest.approx(target)
        np.testing.assert_allclose(tau, expect, rtol=1e-14)
        assert active == (expect != target)
    assert tau1_feasible_intervals(0.1, eps) == [(eps, np.pi - eps)]
    assert TSIN_PEAK == pytest.approx(1.8197, abs=1e-4)
    # huge c: the feasible set is empty except maybe near π; here both parts empty
    assert tau1_feasible_intervals(1e7, eps) == []
    assert solve_tau1(1.0, 1.0, 1e7 * np.sin(1.0), eps)[0] is None


def test_solve_tau2_clipping():
    assert solve_tau2(1.0, 1.0, 1e-3) == (-1.0, pytest.approx(np.sqrt(np.pi**2 - 1e-3 - 1)))
    t2, bound = solve_tau2(2.0, 3.0, 1e-3)
    assert bound < 1 and t2 == -bound
    assert solve_tau2(1.0, 4.0, 1e-3) == (0.0, 0.0)  # no room: τ₂ = 0


# --------------------------------------------------------------------------- instability and failures
def small_circle(count, radius=0.3, step=0.35):
    ang = step * np.arange(count)
    return np.stack([np.full(count, np.cos(radius)), np.sin(radius) * np.cos(ang), np.sin(radius) * np.sin(ang)], 1)


@pytest.mark.parametrize("radius,step", [(0.3, 0.35), (0.6, 0.6), (1.0, 0.35)])
def test_instability_small_circle(radius, step):
    """30 points of a small circle: the legs grow far beyond the chords, and constraints (14), (15) hold them
    at the limit, so the curve stays finite and G² — never NaN. (A construction that cannot be held raises,
    naming the segment: test_leg_limit_raises_naming_segment.)"""
    z = small_circle(30, radius, step)
    chord = sphere.distance(z[0], z[1])
    sp = g2_spline(z)
    legs = sp.max_control_leg()
    assert np.all(np.isfinite(sp.control_points))
    assert np.all(legs <= leg_limit(1e-3) + 1e-9)
    assert legs[0] < chord and legs.max() > 5 * chord  # the recursion amplifies the legs
    assert_on_sphere_and_interpolates(sp, z)
    assert_g2(sp)


def test_leg_limit_raises_naming_segment():
    # the first segment's own last leg nearly antipodal: rejected before any stitching
    z = walk(np.random.default_rng(4), 2, 2)
    far = sphere.exp_map(z[1], -(np.pi - 1e-4) * sphere.log_map(z[1], z[0]) / sphere.distance(z[0], z[1]))
    with pytest.raises(InfeasibleSplineError, match=r"segment 0 .*control leg 2"):
        g2_spline(z, start=[sphere.geodesic(0.3, z[0], z[1]), far])


@pytest.mark.parametrize("seed", range(5))
def test_instability_long_walk_never_nan(seed):
    """40-point random walks on S³: the recursion drives the legs up to the limit sqrt(π² − ε), where the
    constraints hold them; the curve stays finite and on the sphere."""
    z = walk(np.random.default_rng(seed), 3, 40)
    sp = g2_spline(z)
    legs = sp.max_control_leg()
    assert np.all(np.isfinite(sp.control_points))
    assert np.all(legs <= leg_limit(1e-3) + 1e-9) and legs.max() >= leg_limit(1e-3) - 1e-6
    assert_on_sphere_and_interpolates(sp, z)


def test_validation_errors_name_index():
    z = walk(np.random.default_rng(1), 2, 3)
    bad = z.copy()
    bad[2] = np.nan
    with pytest.raises(InputError, match=r"points\[2\]"):
        g2_spline(bad)
    with pytest.raises(InputError, match=r"points\[1\].*norm"):
        g2_spline(z * [[1], [2], [1], [1]])
    g2_spline(z * [[1], [2], [1], [1]], normalize=True)
    with pytest.raises(InputError, match="start"):
        g2_spline(z, start=np.ones((3, 3)) / np.sqrt(3))
    with pytest.raises(InputError, match=r"\[1\] duplicates"):
        g2_spline(z, start=[z[0], sphere.geodesic(0.5, z[0], z[1])])  # x₁ = z₀: no tangent
    with pytest.raises(InputError, match="degree"):
        g2_spline(z, degree=2)
    with pytest.raises(InputError, match="eps"):
        g2_spline(z, eps=2.0)
    with pytest.raises(InputError):
        c2_spline(z[:1])
