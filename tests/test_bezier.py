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
from hypothesis import given, settings
from hypothesis import strategies as st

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
    """A control leg within 6e-4 of π (reached by the paper's constraint (15)) must still give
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


# --------------------------------------------------------------------------- the third derivative
def fd_of_second(x, t, h=H):
    """β⃛ as a 5-point difference of the exact β̈ (as returned with order 3), kept inside [0, 1] (beyond it
    a leg near π can wrap): central, error h⁴|β⁽⁷⁾|/30, or one-sided within 2h of an end, error
    h⁴|β⁽⁷⁾|/5; rounding ~3ε|β̈|/h either way."""
    t = np.atleast_1d(np.asarray(t, float))
    steps = np.clip(np.rint(np.minimum(t, 1 - t) / h), 0, 2)  # 2: central; 0, 1: shifted stencil
    side = np.where(t < 0.5, 1.0, -1.0)
    offset = side * (2 - steps)  # the stencil covers t + (offset + k) h, k = −2…2
    f = [de_casteljau(x, t + (offset + k) * h, 3)[2] for k in (-2, -1, 0, 1, 2)]
    # weights of the derivative at the point offset·h from the stencil's centre, for offsets 0, ±1, ±2
    weights = {0: [1, -8, 0, 8, -1], 1: [-1, 6, -18, 10, 3], 2: [3, -16, 36, -48, 25]}
    out = np.zeros_like(f[0])
    for i, o in enumerate(offset):
        w = np.array(weights[abs(int(o))], float)
        if o > 0:  # the point lies left of the centre: mirror the stencil
            w = -w[::-1]
        out[i] = sum(wk * fk[i] for wk, fk in zip(w, f, strict=True)) / (12 * h)
    return out


def fd3_reference(x, t, h=3e-3):
    """β⃛ of the plain recursion :func:`ref_curve` by the 7-point O(h⁴) stencil, independent of the kernel:
    error 7h⁴|β⁽⁷⁾|/120 + ~40ε/(8h³) ≈ 5e-12·|β⁽⁷⁾| + 2e-8."""
    c = {-3: 1, -2: -8, -1: 13, 1: -13, 2: 8, 3: -1}
    return sum(w * ref_curve(x, t + k * h) for k, w in c.items()) / (8 * h**3)


def constraint3(b, v, a, j):
    """Third derivative of |β|² = 1, halved: ⟨β, β⃛⟩ + 3⟨β̇, β̈⟩ = 0."""
    return np.sum(b * j, -1) + 3 * np.sum(v * a, -1)


@pytest.mark.parametrize("n,m", CASES)
def test_third_derivative_against_difference_of_exact_second(n, m):
    # |β⁽⁷⁾| ≲ (nθ)⁷ ≤ 6⁷ with legs ≤ 1: truncation ≲ 1e-8, far below 1e-7 of |β⃛| ≳ 1
    x = random_controls(7 * n + m, n, m)
    t = np.linspace(0.0, 1.0, 9)
    b, v, a, j = de_casteljau(x, t, 3)
    close(j, fd_of_second(x, t), 1e-7)
    assert np.max(np.abs(constraint3(b, v, a, j))) <= 1e-12 * max(1.0, np.abs(j).max())


@pytest.mark.parametrize("n,m", CASES)
def test_orders_up_to_two_agree_with_closed_form_path(n, m):
    x = random_controls(11 * n + m, n, m)
    t = np.linspace(0.0, 1.0, 17)
    for got, want in zip(de_casteljau(x, t, 3)[:3], de_casteljau(x, t, 2), strict=True):
        close(got, want, 1e-13)


@pytest.mark.parametrize("n,seed", [(2, 0), (2, 1), (3, 2), (3, 3)])
def test_third_derivative_against_plain_recursion_on_s2(n, seed):
    x = random_controls(40 + seed, n, 2)
    t = np.linspace(0.0, 1.0, 7)
    j = de_casteljau(x, t, 3)[3]
    ref = np.array([fd3_reference(x, tk) for tk in t])
    close(j, ref, 1e-6)


def great_circle_curve(phi, t, e1, e2):
    """A spherical Bézier curve on the great circle through e1, e2 with control angles φ_i (legs < π):
    geodesic interpolation there is linear in the angle, so β(t) = cos φ(t) e1 + sin φ(t) e2 with φ the
    Euclidean Bézier polynomial of the angles; returns β, β̇, β̈, β⃛ by the chain rule."""
    from math import comb

    from numpy.polynomial import Polynomial

    n = len(phi) - 1
    poly = sum(comb(n, i) * Polynomial([0, 1]) ** i * Polynomial([1, -1]) ** (n - i) * p for i, p in enumerate(phi))
    f, f1, f2, f3 = (poly.deriv(k)(t)[:, None] for k in range(4))
    pos = np.cos(f) * e1 + np.sin(f) * e2
    tan = -np.sin(f) * e1 + np.cos(f) * e2
    return pos, f1 * tan, f2 * tan - f1**2 * pos, (f3 - f1**3) * tan - 3 * f1 * f2 * pos


NEAR_PI = np.pi - 1e-3
EPS = np.finfo(float).eps


def near_pi_tolerance(delta):
    """Relative error allowed with a leg δ = π − θ short of antipodal. The weights have a pole 1/sin θ, and
    each derivative through θ adds a power of 1/δ, so rounding of the inputs is amplified up to ~1/δ⁴ in
    β⃛ where a level's distance changes at a rate O(1) next to π (measured: up to 3ε/δ⁴, δ from 1e-2 to
    1e-5; about as much as the closed-form path loses in β̈)."""
    return 1e-12 + 20 * EPS / delta**4


@pytest.mark.parametrize("phi", [
    [0.0, 0.7, 1.5, 2.0],                            # generic
    [0.0, 1.0, 0.0],                                 # the two level-1 points cross at t = 1/2
    [0.0, 0.0, 0.0, 1.0, 1.5, 1.5],                  # rest at the start (x₀ = x₁ = x₂), coincident at the end
    [0.3, 0.3, 0.3],                                 # all coincident: a constant curve
    [0.0, NEAR_PI, 2 * NEAR_PI],                     # legs within 1e-3 of π
    [0.0, NEAR_PI, 0.5, -0.4],                       # a leg near π, then back
], ids=["generic", "crossing", "rest", "constant", "near-pi", "near-pi-back"])
@pytest.mark.parametrize("m", [2, 3])
def test_third_derivative_on_a_great_circle(phi, m):
    rng = np.random.default_rng(len(phi) + m)
    e1, e2 = np.linalg.qr(rng.normal(size=(m + 1, 2)))[0].T
    x = np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2
    t = np.linspace(0.0, 1.0, 21)
    got = de_casteljau(x, t, 3)
    want = great_circle_curve(phi, t, e1, e2)
    delta = np.pi - max(abs(np.diff(phi)))
    tol = near_pi_tolerance(delta) if delta < 0.1 else 1e-13
    for k in range(4):
        close(got[k], want[k], tol)


def controls_with_legs(seed, m, legs):
    """Control points joined by legs of the given lengths (0: coincident) in random directions."""
    rng = np.random.default_rng(seed)
    x = [rng.normal(size=m + 1)]
    x[0] /= np.linalg.norm(x[0])
    for leg in legs:
        v = sphere.project_tangent(x[-1], rng.normal(size=m + 1))
        x.append(sphere.exp_map(x[-1], leg * v / np.linalg.norm(v)))
    return np.array(x)


leg_lengths = st.one_of(st.just(0.0), st.floats(1e-10, 1e-4), st.floats(0.05, 2.5))
near_pi_legs = st.floats(np.pi - 1e-3, np.pi - 8e-4)
times = st.lists(st.floats(0.0, 1.0), min_size=1, max_size=4)


@settings(max_examples=120, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 4), st.lists(leg_lengths, min_size=2, max_size=6), times)
def test_property_third_derivative(seed, m, legs, ts):
    """Coincident, nearly coincident and ordinary legs: the exact limits hold to rounding."""
    x = controls_with_legs(seed, m, legs)
    t = np.array(ts)
    b, v, a, j = de_casteljau(x, t, 3)
    scale = max(1.0, np.abs(j).max())
    # the point agrees with the closed-form path (whose derivatives lose ~ε/θ where intermediate points
    # nearly meet, the recursion in θ² does not: they are compared on generic legs above)
    assert np.max(np.abs(b - de_casteljau(x, t, 0)[0])) <= 1e-14
    assert np.max(np.abs(constraint3(b, v, a, j))) <= 1e-12 * scale
    # reversing the control points reverses time: β⃛(t; x reversed) = −β⃛(1 − t; x)
    assert np.max(np.abs(de_casteljau(x[::-1], 1.0 - t, 3)[3] + j)) <= 1e-12 * scale
    # the exact β̈ differenced: with legs ≤ 2.5 and n ≤ 6 the truncation error (∝ h⁴: 16× less per halving)
    # reached 3.1e-6 of |β⃛| at h = H/2 and 2.1e-7 at H/4 over 4000 examples (one-sided at t = 0, legs 2.5
    # and 2 then coincident points), so ≤ 1.4e-8 at H/8; rounding 3ε|β̈|/h ≲ 1e-10 |β⃛|
    assert np.max(np.abs(fd_of_second(x, t, H / 8) - j)) <= 2e-7 * scale


@settings(max_examples=120, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 4), st.lists(leg_lengths, min_size=1, max_size=5),
       near_pi_legs, st.integers(0, 5), times)
def test_property_third_derivative_near_antipodal(seed, m, legs, near_pi, where, ts):
    """A leg within 1e-3 of π among the others: finite, and the identities hold to the conditioning
    (:func:`near_pi_tolerance`)."""
    legs = legs[:where] + [near_pi] + legs[where:]
    x = controls_with_legs(seed, m, legs)
    t = np.array(ts)
    b, v, a, j = de_casteljau(x, t, 3)
    assert np.all(np.isfinite(j))
    scale = max(1.0, np.abs(j).max())
    tol = near_pi_tolerance(np.pi - near_pi)
    assert np.max(np.abs(b - de_casteljau(x, t, 0)[0])) <= tol
    assert np.max(np.abs(constraint3(b, v, a, j))) <= tol * scale
    assert np.max(np.abs(de_casteljau(x[::-1], 1.0 - t, 3)[3] + j)) <= tol * scale


@pytest.mark.parametrize("delta", [1e-6, 1e-9])
def test_third_derivative_finite_next_to_antipodal_and_coincident(delta):
    """Legs δ short of π and coincident points in one curve: large (the pole) but finite, never NaN."""
    x = controls_with_legs(5, 3, [0.0, np.pi - delta, 0.0, 1e-200, 0.3])
    j = de_casteljau(x, np.linspace(0.0, 1.0, 101), 3)[3]
    assert np.all(np.isfinite(j))


def test_piecewise_third_derivative_in_time():
    """BezierSpline: the k-th derivative in u is the segment's t-derivative over h^k, order 3 included."""
    from trajgen.curves.piecewise import BezierSpline
    from trajgen.errors import InputError

    ctrl = np.stack([random_controls(s, 5, 3) for s in range(3)])
    ctrl[1, 0], ctrl[2, 0] = ctrl[0, -1], ctrl[1, -1]
    spline = BezierSpline(ctrl, [0.0, 0.4, 1.5, 1.7])
    u = np.array([0.1, 0.3, 0.9, 1.45, 1.6])
    got = spline.derivatives(u, 3)
    seg, t, h = spline.locate(u)
    want = de_casteljau(ctrl[seg], t, 3)
    for k in range(4):
        np.testing.assert_allclose(got[k], want[k] / h[:, None] ** k, rtol=1e-13, atol=1e-13)
    np.testing.assert_array_equal(spline(u, 3), got[3])
    np.testing.assert_array_equal(spline.evaluate(u, order=3), got[3])
    with pytest.raises(InputError, match="order"):
        spline(u, 4)
