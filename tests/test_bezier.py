"""Spherical Bézier curves: Theorems 1, 2, 4 and Lemma 2 against independent finite differences.

The reference curve is a plain de Casteljau recursion on eq. (1) written here (no jets), differentiated by
5-point central differences with h = 1e-3 (eq. (1) extends analytically past [0, 1], so the stencil works at
the ends). Errors: first derivative h⁴|β⁽⁵⁾|/30 + ~ε/h ≈ 1e-12·|β⁽⁵⁾| + 1e-13, second h⁴|β⁽⁶⁾|/90 + ~ε/h²
≈ 1e-14·|β⁽⁶⁾| + 1e-10. With control legs ≤ 1 rad and n ≤ 6 the derivatives are ≲ (nθ)^k, so tolerances
1e-8 (first) and 1e-6 (second), relative to the derivative's size, leave a wide margin.
"""

import itertools

import numpy as np
import pytest

from trajgen.curves.bezier import (
    SphericalBezier,
    controls_from_derivatives,
    covariant_acceleration,
    de_casteljau,
    endpoint_curvatures,
    endpoint_tangents,
    endpoint_velocity,
    lam,
    mu,
    r_end,
    r_start,
    speed_derivative_at_ends,
)
from trajgen.geometry import sphere

from walks import sphere_walk

H = 1e-3
TOL1, TOL2 = 1e-8, 1e-6
CASES = [(n, m) for n in range(2, 7) for m in range(2, 6)]


def random_controls(seed, n, m, lo=0.2, hi=1.0):
    """n + 1 control points on S^m joined by legs of random direction and length in [lo, hi]."""
    return sphere_walk(np.random.default_rng(seed), m, n, lo, hi)


def ref_curve(x, t):
    """Plain de Casteljau on eq. (1): sin((1−t)θ)/sin θ · a + sin(tθ)/sin θ · b, any real t."""
    pts = [np.asarray(p, float) for p in x]
    while len(pts) > 1:
        nxt = []
        for a, b in itertools.pairwise(pts):
            th = 2 * np.arctan2(np.linalg.norm(a - b), np.linalg.norm(a + b))
            nxt.append((np.sin((1 - t) * th) * a + np.sin(t * th) * b) / np.sin(th))
        pts = nxt
    return pts[0]


def fd(x, t, h=H):
    f = [ref_curve(x, t + k * h) for k in (-2, -1, 0, 1, 2)]
    d1 = (f[0] - 8 * f[1] + 8 * f[3] - f[4]) / (12 * h)
    d2 = (-f[0] + 16 * f[1] - 30 * f[2] + 16 * f[3] - f[4]) / (12 * h * h)
    return f[2], d1, d2


def close(a, b, tol):
    scale = max(1.0, np.linalg.norm(b))
    assert np.linalg.norm(np.asarray(a) - np.asarray(b)) <= tol * scale, (np.linalg.norm(a - b), scale)


def frame(d1, d2):
    sp = np.linalg.norm(d1)
    t = d1 / sp
    return t, (d2 - np.dot(d2, t) * t) / sp**2


@pytest.mark.parametrize("n,m", CASES)
def test_theorems_against_fd(n, m):
    x = random_controls(100 * n + m, n, m)
    _, v0, a0 = fd(x, 0.0)
    _, v1, a1 = fd(x, 1.0)
    # Theorem 1 (i)-(iv)
    np.testing.assert_allclose(de_casteljau(x, 0.0)[0], x[0], atol=1e-15)
    np.testing.assert_allclose(de_casteljau(x, 1.0)[0], x[-1], atol=1e-15)
    ev0, ev1 = endpoint_velocity(x)
    close(ev0, v0, TOL1)
    close(ev1, v1, TOL1)
    # Theorem 2
    t0, t1 = endpoint_tangents(x)
    close(t0, v0 / np.linalg.norm(v0), TOL1)
    close(t1, v1 / np.linalg.norm(v1), TOL1)
    # Theorem 4 (curvature vectors in R^{m+1}, including the −x normal part)
    k0, k1 = endpoint_curvatures(x)
    close(k0, frame(v0, a0)[1], TOL2)
    close(k1, frame(v1, a1)[1], TOL2)
    # Lemma 2: ṡ = nθ, s̈ = ⟨β̇, β̈⟩/|β̇|
    th = sphere.distance(x[:-1], x[1:])
    assert abs(np.linalg.norm(v0) - n * th[0]) <= TOL1 * n
    assert abs(np.linalg.norm(v1) - n * th[-1]) <= TOL1 * n
    s0, s1 = speed_derivative_at_ends(x)
    close(s0, np.dot(v0, a0) / np.linalg.norm(v0), TOL2)
    close(s1, np.dot(v1, a1) / np.linalg.norm(v1), TOL2)


@pytest.mark.parametrize("n,m", CASES)
def test_de_casteljau_derivatives_along_curve(n, m):
    x = random_controls(7 * n + m, n, m)
    t = np.linspace(0.0, 1.0, 9)
    b, v, a = de_casteljau(x, t, 2)
    assert np.max(np.abs(np.linalg.norm(b, axis=-1) - 1)) <= 1e-12
    for k, tk in enumerate(t):
        rb, rv, ra = fd(x, tk)
        close(b[k], rb, 1e-13)
        close(v[k], rv, TOL1)
        close(a[k], ra, TOL2)
    # the spherical constraint differentiated twice: ⟨β, β̇⟩ = 0, ⟨β, β̈⟩ = −|β̇|²
    np.testing.assert_allclose(np.sum(b * v, -1), 0, atol=1e-12 * np.abs(v).max())
    np.testing.assert_allclose(np.sum(b * a, -1), -np.sum(v * v, -1), rtol=1e-10, atol=1e-12)


def test_unit_norm_dense_and_broadcast():
    x = np.stack([random_controls(s, 4, 3) for s in range(5)])  # (5, 5, 4)
    t = np.random.default_rng(0).uniform(size=(200, 5))
    b = de_casteljau(x, t)[0]
    assert b.shape == (200, 5, 4)
    assert np.max(np.abs(np.linalg.norm(b, axis=-1) - 1)) <= 1e-12


def test_near_antipodal_leg_stays_on_sphere():
    """Regression: a control leg within 6e-4 of π (reached by the paper's constraint (15)) must still give
    a unit-norm curve that matches eq. (1) (θ must not come from asin(|a − b|/2), which loses half the digits
    near π, amplified by 1/sin θ in the weights)."""
    x = random_controls(3, 3, 2, 0.3, 0.5)
    x[2] = sphere.exp_map(x[1], (np.pi - 6e-4) * sphere.log_map(x[1], x[2]) / sphere.distance(x[1], x[2]))
    t = np.linspace(0, 1, 501)
    b = de_casteljau(x, t)[0]
    assert np.max(np.abs(np.linalg.norm(b, axis=-1) - 1)) <= 1e-12
    ref = np.array([ref_curve(x, tk) for tk in t])
    assert np.max(np.abs(b - ref)) <= 1e-11


def test_r_and_lambda_mu_identities():
    for n in (3, 4, 5):
        x = random_controls(n, n, 3)
        th = sphere.distance(x[:-1], x[1:])
        rn = r_end(x)
        # eq. (5): r_n ⊥ x_{n−1}, x_n and |r_n|² = θ_{n−2}² − μ²/sin²θ_{n−1}
        assert abs(np.dot(rn, x[-2])) <= 1e-14 and abs(np.dot(rn, x[-1])) <= 1e-14
        np.testing.assert_allclose(np.dot(rn, rn), th[-2] ** 2 - mu(x) ** 2 / np.sin(th[-1]) ** 2, rtol=1e-12)
        r0 = r_start(x)
        assert abs(np.dot(r0, x[0])) <= 1e-14 and abs(np.dot(r0, x[1])) <= 1e-14
        np.testing.assert_allclose(np.dot(r0, r0), th[1] ** 2 - lam(x) ** 2 / np.sin(th[0]) ** 2, rtol=1e-12)


@pytest.mark.parametrize("n,m", [(n, m) for n in (2, 3, 5) for m in (2, 3, 5)])
def test_controls_from_derivatives_round_trip(n, m):
    x = random_controls(31 * n + m, n, m)
    b, v, a = de_casteljau(x, np.array([0.0, 1.0]), 2)
    cov = covariant_acceleration(b, v, a)
    x1, x2 = controls_from_derivatives(x[0], v[0], cov[0], n)
    np.testing.assert_allclose(x1, x[1], atol=1e-12)
    np.testing.assert_allclose(x2, x[2], atol=1e-12)
    # the end via the reversed segment: velocity −v, same acceleration
    y1, y2 = controls_from_derivatives(x[-1], -v[1], cov[1], n)
    np.testing.assert_allclose(y1, x[-2], atol=1e-12)
    np.testing.assert_allclose(y2, x[-3], atol=1e-12)


def test_controls_from_derivatives_rest():
    x0 = np.array([0.0, 0.0, 1.0])
    acc = np.array([0.3, -0.2, 0.0])
    x1, x2 = controls_from_derivatives(x0, np.zeros(3), acc, 3)
    np.testing.assert_array_equal(x1, x0)
    ctrl = np.array([x0, x1, x2, sphere.exp_map(x2, np.array([0.2, 0.1, 0.0]) - 0.0)])
    ctrl[3] /= np.linalg.norm(ctrl[3])
    b, v, a = de_casteljau(ctrl, 0.0, 2)
    assert np.all(np.isfinite(v)) and np.all(np.isfinite(a))
    np.testing.assert_allclose(v, 0, atol=1e-15)
    np.testing.assert_allclose(covariant_acceleration(b, v, a), acc, atol=1e-12)


def test_spherical_bezier_class():
    x = random_controls(0, 3, 2)
    c = SphericalBezier(x)
    assert c.degree == 3
    np.testing.assert_allclose(c.evaluate(0.5), ref_curve(x, 0.5), atol=1e-14)
    np.testing.assert_allclose(c.endpoint_tangents()[0], endpoint_tangents(x)[0])
