r"""Spherical Bézier curves by the generalized de Casteljau algorithm (Popiel & Noakes; Luo & Wang §2).

A curve of degree n with control points x_0 … x_n on S^m is

.. math::  β_0(t, x_j) = x_j,\qquad β_k(t, x_j…x_{j+k}) = ς(t, β_{k-1}(t, x_j…), β_{k-1}(t, x_{j+1}…)),

with ς the geodesic of eq. (1). Derivatives are exact: the recursion is differentiated level by level
(:mod:`trajgen.curves.casteljau`), applying the chain rule to ς through its parameter *and* its two moving end points.

Endpoint quantities (Theorems 1, 2 and 4, Lemma 2) have closed forms here, and
:func:`controls_from_derivatives` inverts them: a velocity and a covariant acceleration at x_0 give x_1, x_2.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from trajgen.curves import casteljau
from trajgen.errors import InputError
from trajgen.geometry import sphere


def de_casteljau(control_points, t, order=0):
    """β_n(t; x) and its t-derivatives up to ``order`` (0 to 3) by the differentiated recursion.

    ``control_points`` is (..., n+1, d) and ``t`` broadcasts against the leading axes. Returns a list of
    ``order + 1`` arrays of shape (..., d). The kernel is :mod:`trajgen.curves.casteljau`.
    """
    x = np.asarray(control_points, float)
    t = np.asarray(t, float)
    lead = np.broadcast_shapes(x.shape[:-2], t.shape)
    x = np.broadcast_to(x, lead + x.shape[-2:]).reshape((-1,) + x.shape[-2:])
    t = np.broadcast_to(t, lead).reshape(-1)
    return [r.reshape(lead + (x.shape[-1],)) for r in casteljau.evaluate(x, t, order)]


# --------------------------------------------------------------------------- endpoint quantities
def endpoint_velocity(control_points):
    """Theorem 1(iii), (iv): β̇_n(0) = n β̇₁(0, x₀, x₁) and β̇_n(1) = n β̇₁(1, x_{n−1}, x_n)."""
    x = np.asarray(control_points, float)
    n = x.shape[-2] - 1
    return (n * sphere.geodesic_velocity(0.0, x[..., 0, :], x[..., 1, :]),
            n * sphere.geodesic_velocity(1.0, x[..., -2, :], x[..., -1, :]))


def endpoint_tangents(control_points):
    """Theorem 2: unit tangents β̇₁(0, x₀, x₁)/θ₀ and β̇₁(1, x_{n−1}, x_n)/θ_{n−1}."""
    x = np.asarray(control_points, float)
    v0 = sphere.geodesic_velocity(0.0, x[..., 0, :], x[..., 1, :])
    v1 = sphere.geodesic_velocity(1.0, x[..., -2, :], x[..., -1, :])
    return (v0 / sphere.distance(x[..., 0, :], x[..., 1, :])[..., None],
            v1 / sphere.distance(x[..., -2, :], x[..., -1, :])[..., None])


def lam(control_points):
    """λ(x) = ⟨x₀, β̇₁(0, x₁, x₂)⟩ (§3.2; the printed formula lacks the derivative, restored here)."""
    x = np.asarray(control_points, float)
    return sphere.dot(x[..., 0, :], sphere.geodesic_velocity(0.0, x[..., 1, :], x[..., 2, :]))


def mu(control_points):
    """μ(x) = ⟨x_n, β̇₁(1, x_{n−2}, x_{n−1})⟩ (§3.2)."""
    x = np.asarray(control_points, float)
    return sphere.dot(x[..., -1, :], sphere.geodesic_velocity(1.0, x[..., -3, :], x[..., -2, :]))


def r_start(control_points):
    """r₀(x) = β̇₁(0, x₁, x₂) + λ/(θ₀ sin θ₀) β̇₁(1, x₀, x₁) (§3.2)."""
    x = np.asarray(control_points, float)
    th = sphere.distance(x[..., 0, :], x[..., 1, :])
    return (sphere.geodesic_velocity(0.0, x[..., 1, :], x[..., 2, :])
            + (lam(x) / (th * np.sin(th)))[..., None] * sphere.geodesic_velocity(1.0, x[..., 0, :], x[..., 1, :]))


def r_end(control_points):
    """r_n(x) = −β̇₁(1, x_{n−2}, x_{n−1}) + μ/(θ_{n−1} sin θ_{n−1}) β̇₁(0, x_{n−1}, x_n) (§3.2)."""
    x = np.asarray(control_points, float)
    th = sphere.distance(x[..., -2, :], x[..., -1, :])
    return (-sphere.geodesic_velocity(1.0, x[..., -3, :], x[..., -2, :])
            + (mu(x) / (th * np.sin(th)))[..., None] * sphere.geodesic_velocity(0.0, x[..., -2, :], x[..., -1, :]))


def endpoint_curvatures(control_points):
    """Theorem 4: curvature vectors (n−1)/(n θ₀ sin θ₀) r₀ − x₀ and (n−1)/(n θ_{n−1} sin θ_{n−1}) r_n − x_n.

    These are second derivatives with respect to arc length in the ambient space R^{m+1} (so they include
    the sphere's own normal curvature −x).
    """
    x = np.asarray(control_points, float)
    n = x.shape[-2] - 1
    th0 = sphere.distance(x[..., 0, :], x[..., 1, :])
    th1 = sphere.distance(x[..., -2, :], x[..., -1, :])
    k0 = ((n - 1) / (n * th0 * np.sin(th0)))[..., None] * r_start(x) - x[..., 0, :]
    k1 = ((n - 1) / (n * th1 * np.sin(th1)))[..., None] * r_end(x) - x[..., -1, :]
    return k0, k1


def speed_derivative_at_ends(control_points):
    """Lemma 2(iii), (iv): s̈(0) = −n(n−1)(θ₀ + λ/sin θ₀), s̈(1) = n(n−1)(θ_{n−1} − μ/sin θ_{n−1})."""
    x = np.asarray(control_points, float)
    n = x.shape[-2] - 1
    th0 = sphere.distance(x[..., 0, :], x[..., 1, :])
    th1 = sphere.distance(x[..., -2, :], x[..., -1, :])
    return (-n * (n - 1) * (th0 + lam(x) / np.sin(th0)),
            n * (n - 1) * (th1 - mu(x) / np.sin(th1)))


def covariant_acceleration(point, velocity, acceleration):
    """D/dt β̇ = tangential part of β̈ = β̈ + |β̇|² β (on the unit sphere ⟨β̈, β⟩ = −|β̇|²)."""
    return acceleration - sphere.dot(point, acceleration)[..., None] * point


# --------------------------------------------------------------------------- inverse: derivatives -> controls
def controls_from_derivatives(x0, velocity, covariant_acc, degree, *, legs=False):
    r"""The inner control points x₁, x₂ that give β_n a velocity and covariant acceleration at x₀.

    From Theorems 1 and 4 and Lemma 2, with θ = d(x₀, x₁), T, T₁ the unit tangents of the
    leg x₀x₁ at its ends and w = log_{x₁}(x₂), λ = ⟨x₀, w⟩:

    .. math::  β̇_n(0) = nθT, \qquad
               \tfrac{D}{dt}β̇_n(0) = n(n−1)\,[\,(θ/s)\,w + (λθ/s²)\,T₁ − (θ + λ/s)\,T\,].

    So x₁ = exp_{x₀}(v/n); the covariant acceleration is affine in w, which is recovered in closed form
    (λ from the x₀-component, then w). Broadcasts over leading axes. With v = 0 the leg is degenerate:
    x₁ = x₀ and w = a/(n(n−1)) (the limit of the formulas), so a rest point is handled exactly.
    For the end of a segment call it on the reversed segment: velocity −v, the same acceleration.

    The inverse exists while both legs are shorter than π (|v|/n < π and |w| < π): beyond that the exponential
    map wraps around and the returned points no longer reproduce the data. With ``legs=True`` the leg lengths
    |v|/n and |w| are returned too, so callers can check that.
    """
    n = int(degree)
    if n < 2:
        raise InputError(f"controls_from_derivatives needs degree ≥ 2, got {n}")
    x0, v, a = np.broadcast_arrays(*(np.asarray(z, float) for z in (x0, velocity, covariant_acc)))
    shape = x0.shape
    x1, x2, theta, wn = inner_controls(*(z.reshape(-1, shape[-1]).T for z in (x0, v, a)), n)
    x1, x2 = x1.T.reshape(shape), x2.T.reshape(shape)
    if legs:
        return x1, x2, theta.reshape(shape[:-1]), wn.reshape(shape[:-1])
    return x1, x2


def inner_controls(x0, v, a, degree):
    """:func:`controls_from_derivatives` on component-major arrays: points, velocities and covariant
    accelerations as (m+1, N), returning x₁, x₂ (m+1, N) and the legs |v|/n, |w| (N,).

    The sine and cosine of each leg serve its exponential map and the sinc terms alike (sin θ/θ has no
    cancellation; θ = 0 is its limit 1).
    """
    n = degree
    step = v / n
    theta = np.sqrt(sphere.dot_rows(step, step))
    sin_th, cos_th, sinc_th = _sin_cos_sinc(theta)
    x1 = cos_th * x0 + sinc_th * step
    safe = theta > 0
    ths = np.where(safe, theta, 1.0)
    T = np.where(safe, step / ths, 0.0)
    rhs = a / (n * (n - 1)) + theta * T
    # (θ/s) w + K λ = rhs with K = θT₁/s² − T/s, where T₁ = cos θ T − sin θ x₀ is the leg's unit tangent
    # at x₁, so K = ((θ cos θ − sin θ)/sin²θ) T − (θ/sin θ) x₀; the first coefficient is −θ/3 + O(θ³),
    # evaluated by the series for small θ.
    inv_sinc = 1.0 / sinc_th
    k_t = sphere.sinc_prime(theta, sin_th, cos_th) / sinc_th**2  # (θ cos θ − sin θ)/sin²θ
    K = k_t * T - inv_sinc * x0
    # x₀-component: (θ/s) λ + ⟨K, x₀⟩ λ = ⟨rhs, x₀⟩, with ⟨K, x₀⟩ = −θ/s, so the λ terms cancel
    # and λ comes from tangency of w at x₁ instead: ⟨w, x₁⟩ = 0.
    # w = (s/θ)(rhs − K λ); ⟨w, x₁⟩ = 0 ⇒ λ = ⟨rhs, x₁⟩ / ⟨K, x₁⟩.
    lam_ = sphere.dot_rows(rhs, x1) / sphere.dot_rows(K, x1)
    w = sinc_th * (rhs - K * lam_)
    w -= sphere.dot_rows(x1, w) * x1  # tangent at x₁
    wn = np.sqrt(sphere.dot_rows(w, w))
    _, cos_w, sinc_w = _sin_cos_sinc(wn)
    x2 = cos_w * x1 + sinc_w * w
    return x1, x2, theta, wn


def _sin_cos_sinc(x):
    """sin x, cos x and sin x / x (1 at x = 0) for x ≥ 0."""
    sin, cos = np.sin(x), np.cos(x)
    return sin, cos, np.divide(sin, x, out=np.ones_like(x), where=x > 0)


# --------------------------------------------------------------------------- one curve
@dataclasses.dataclass(frozen=True)
class SphericalBezier:
    """A single spherical Bézier curve of degree n ≥ 1 with control points (n+1, m+1).

    ``evaluate(t, order)`` gives β_n(t) (order = 0) or its exact t-derivative of order 1, 2 or 3.
    """

    control_points: np.ndarray

    def __post_init__(self):
        x = np.asarray(self.control_points, float)
        if x.ndim != 2 or x.shape[0] < 2:
            raise InputError(f"control points must be (n+1, m+1) with n ≥ 1, got shape {x.shape}")
        object.__setattr__(self, "control_points", x)

    @property
    def degree(self) -> int:
        return self.control_points.shape[0] - 1

    def evaluate(self, t, order=0):
        return de_casteljau(self.control_points, np.asarray(t, float), order=order)[order]

    def derivatives(self, t, order=2):
        """[β, β̇, β̈, β⃛] (up to ``order``) at t."""
        return de_casteljau(self.control_points, np.asarray(t, float), order=order)

    def covariant_acceleration(self, t):
        b, _, bdd = self.derivatives(t, 2)
        return covariant_acceleration(b, None, bdd)

    def endpoint_tangents(self):
        return endpoint_tangents(self.control_points)

    def endpoint_curvatures(self):
        return endpoint_curvatures(self.control_points)
