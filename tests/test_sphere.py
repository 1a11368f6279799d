"""Geometry of S^m: geodesic (eq. 1), Lemma 1, exp/log, reflection (eq. 7), distance — incl. θ → 0 and π."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trajgen.errors import InfeasibleSplineError
from trajgen.geometry import sphere

from walks import sphere_walk


def pair(seed, m, theta):
    """p and q = exp_p(θ u) on S^m, with u a random unit tangent at p."""
    rng = np.random.default_rng(seed)
    p = rng.normal(size=m + 1)
    p /= np.linalg.norm(p)
    u = sphere.project_tangent(p, rng.normal(size=m + 1))
    u /= np.linalg.norm(u)
    return p, np.cos(theta) * p + np.sin(theta) * u, u


pairs = st.builds(pair, st.integers(0, 2**32 - 1), st.integers(2, 5), st.floats(1e-6, 3.0))
ts = st.floats(0.0, 1.0)


@settings(max_examples=150, deadline=None)
@given(pairs, ts)
def test_geodesic_properties_lemma1(pq, t):
    p, q, _ = pq
    th = sphere.distance(p, q)
    g = sphere.geodesic(t, p, q)
    v = sphere.geodesic_velocity(t, p, q)
    assert abs(np.linalg.norm(g) - 1) <= 1e-14
    # p, q are stored to ~1e-16, so velocities (differences of nearby points / sin θ) carry ~1e-16 per
    # absolute error on top of the relative rounding: tolerance 1e-13·θ + ABS
    ABS = 1e-15
    assert abs(np.dot(g, v)) <= 1e-13 * th + ABS                      # (i)
    assert abs(np.linalg.norm(v) - th) <= 1e-13 * th + ABS            # (ii)
    v0, v1 = sphere.geodesic_velocity(0.0, p, q), sphere.geodesic_velocity(1.0, p, q)
    s = th * np.sin(th)
    assert abs(np.dot(v0, q) - s) <= 1e-13 * th + ABS                 # (iii)
    assert abs(np.dot(v1, p) + s) <= 1e-13 * th + ABS
    assert abs(np.dot(v0, v1) - th**2 * np.cos(th)) <= (1e-13 * th + ABS) * th  # (iv)
    # end points, and d(p, ς(t)) = tθ (constant speed on the great circle)
    np.testing.assert_allclose(sphere.geodesic(0.0, p, q), p, atol=1e-15)
    np.testing.assert_allclose(sphere.geodesic(1.0, p, q), q, atol=1e-15)
    assert abs(sphere.distance(p, g) - t * th) <= 1e-13


@settings(max_examples=150, deadline=None)
@given(pairs)
def test_exp_log_inverse(pq):
    p, q, u = pq
    th = sphere.distance(p, q)
    v = sphere.log_map(p, q)
    # q is stored to ~1.1e-16 per component, which log carries over absolutely: ABS beside the relative part
    ABS = 5e-16
    assert abs(np.dot(v, p)) <= 1e-15 + 1e-14 * th
    assert abs(np.linalg.norm(v) - th) <= 1e-13 * th + ABS
    np.testing.assert_allclose(v, th * u, atol=1e-13 * th + ABS)
    np.testing.assert_allclose(sphere.exp_map(p, v), q, atol=1e-14)
    np.testing.assert_allclose(sphere.log_map(p, sphere.exp_map(p, v)), v, atol=1e-13 * th + ABS)
    np.testing.assert_allclose(sphere.geodesic_velocity(0.0, p, q), v, atol=1e-13 * th + ABS)


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 5))
def test_reflection_involution_fixes_p(seed, m):
    rng = np.random.default_rng(seed)
    p, q = rng.normal(size=(2, m + 1))
    p /= np.linalg.norm(p)
    q /= np.linalg.norm(q)
    r = sphere.reflect(p, q)
    np.testing.assert_allclose(sphere.reflect(p, r), q, atol=1e-15)
    np.testing.assert_allclose(sphere.reflect(p, p), p, atol=1e-15)
    assert abs(np.linalg.norm(r) - 1) <= 1e-15
    assert abs(sphere.distance(p, r) - sphere.distance(p, q)) <= 1e-13   # isometry fixing p
    # a tangent vector at p is negated
    w = sphere.project_tangent(p, q)
    np.testing.assert_allclose(sphere.reflect(p, w), -w, atol=1e-15)


@pytest.mark.parametrize("theta", [1e-10, 1e-14, 1e-300])
def test_exact_near_zero(theta):
    p, q, _ = pair(7, 3, theta)
    d = sphere.distance(p, q)
    # q is stored to ~1e-16 absolute, so the distance is only that accurate in absolute terms
    assert abs(d - theta) <= 2e-16
    v = sphere.log_map(p, q)
    assert np.all(np.isfinite(v))
    back = sphere.exp_map(p, v)
    np.testing.assert_allclose(back, q, atol=1e-16)
    g = sphere.geodesic(0.5, p, q)
    assert np.all(np.isfinite(g)) and abs(np.linalg.norm(g) - 1) <= 1e-15
    gv = sphere.geodesic_velocity(0.3, p, q)
    assert np.all(np.isfinite(gv)) and abs(np.linalg.norm(gv) - d) <= 1e-15 * d + 1e-300


def test_log_relative_precision_at_1e_10():
    # a tangent vector of length 1e-10: exp then log returns it to full relative precision
    rng = np.random.default_rng(1)
    p = np.array([0.0, 0, 0, 1])
    v = sphere.project_tangent(p, rng.normal(size=4))
    v *= 1e-10 / np.linalg.norm(v)
    q = sphere.exp_map(p, v)
    np.testing.assert_allclose(sphere.log_map(p, q), v, rtol=1e-6)  # limited only by storing q (~1e-16 abs)
    assert abs(sphere.distance(p, q) / 1e-10 - 1) <= 1e-6


def test_identical_points():
    p = np.array([0.6, 0.8, 0.0])
    assert sphere.distance(p, p) == 0
    np.testing.assert_array_equal(sphere.log_map(p, p), 0)
    np.testing.assert_allclose(sphere.geodesic(0.4, p, p), p, atol=1e-16)
    np.testing.assert_allclose(sphere.exp_map(p, np.zeros(3)), p)


def test_antipodal_raises():
    p = np.array([1.0, 0, 0])
    for f in (lambda: sphere.geodesic(0.5, p, -p), lambda: sphere.log_map(p, -p),
              lambda: sphere.geodesic_velocity(0.5, p, -p)):
        with pytest.raises(InfeasibleSplineError, match="antipodal"):
            f()
    near = np.array([np.cos(np.pi - 1e-7), np.sin(np.pi - 1e-7), 0])
    assert np.all(np.isfinite(sphere.geodesic(0.5, p, near)))


def test_distance_precision_near_pi_and_broadcast():
    for gap in (1e-3, 1e-6):
        p, q, _ = pair(3, 4, np.pi - gap)
        assert abs((np.pi - sphere.distance(p, q)) / gap - 1) <= 1e-9
    pts = np.random.default_rng(0).normal(size=(5, 6, 3))
    pts /= np.linalg.norm(pts, axis=-1, keepdims=True)
    d = sphere.distance(pts[:, :-1], pts[:, 1:])
    assert d.shape == (5, 5)
    np.testing.assert_allclose(d, np.arccos(np.clip(np.sum(pts[:, :-1] * pts[:, 1:], -1), -1, 1)), atol=1e-7)


def test_geodesic_acceleration_and_parallel_transport():
    rng = np.random.default_rng(11)
    for m in (2, 3, 5):
        p, q = sphere_walk(rng, m, 1, 0.2, 2.5)
        t, h = np.linspace(0.1, 0.9, 9), 1e-4
        fd = (sphere.geodesic(t + h, p, q) - 2 * sphere.geodesic(t, p, q) + sphere.geodesic(t - h, p, q)) / h**2
        np.testing.assert_allclose(sphere.geodesic_acceleration(t, p, q), fd, atol=1e-6)
        # transport along the geodesic keeps tangency, lengths and angles, and carries the
        # geodesic's own velocity to its velocity at the far end
        u, v = (sphere.project_tangent(p, rng.normal(size=m + 1)) for _ in range(2))
        pu, pv = sphere.parallel_transport(p, q, u), sphere.parallel_transport(p, q, v)
        assert abs(sphere.dot(pu, q)) <= 1e-14 and abs(sphere.dot(pv, q)) <= 1e-14
        assert sphere.dot(pu, pv) == pytest.approx(sphere.dot(u, v), abs=1e-14)
        np.testing.assert_allclose(sphere.parallel_transport(p, q, sphere.geodesic_velocity(0.0, p, q)),
                                   sphere.geodesic_velocity(1.0, p, q), atol=1e-14)
