r"""Geometry of the unit sphere :math:`S^m \subset \mathbb{R}^{m+1}`.

Points are unit vectors along the last axis; every function broadcasts over leading axes. Distances and
maps are written with :math:`\operatorname{sinc} x = \sin x / x` so that they are exact as θ → 0 (no 0/0),
and the distance uses ``2 atan2(|p − q|, |p + q|)``, which keeps full relative precision for close points
(``arccos`` loses half the digits there). Pairs at distance π have no unique geodesic; functions that need
one raise :class:`~trajgen.errors.InfeasibleSplineError` for them.

References
----------
Luo & Wang, *Geometrically Continuous Interpolation in Spheres*, eq. (1) (geodesic) and eq. (7) (reflection).
"""

from __future__ import annotations

import numpy as np

from trajgen.errors import InfeasibleSplineError

#: distance to π under which a pair counts as antipodal (no unique minimizing geodesic).
ANTIPODAL_TOL = 1e-9


def dot(a, b):
    """Inner product over the last axis."""
    return np.einsum("...i,...i->...", a, b)


def dot_rows(a, b):
    """Inner product over the leading axis, of component-major (m+1, …) arrays (:func:`dot` is over the last)."""
    return np.einsum("i...,i...->...", a, b)


def norm(a):
    return np.sqrt(dot(a, a))


def sinc(x):
    """sin(x)/x, exact at and near 0."""
    return np.sinc(np.asarray(x) / np.pi)


def sinc_prime(x, sin=None, cos=None):
    """d/dx sinc x = (x cos x − sin x)/x², by its series below |x| = 0.1 where the closed form cancels; ``sin``
    and ``cos`` are sin x and cos x when the caller has them already."""
    x = np.asarray(x, float)
    small = np.abs(x) < 0.1
    xs = np.where(small, 1.0, x)
    x2 = x * x
    series = x * (-1 / 3 + x2 * (1 / 30 + x2 * (-1 / 840 + x2 / 45360)))
    if sin is None:
        sin, cos = np.sin(xs), np.cos(xs)
    return np.where(small, series, (xs * cos - sin) / xs**2)


def distance(p, q):
    """Geodesic distance d(p, q) = arccos<p, q>, computed as 2·atan2(|p − q|, |p + q|).

    Examples
    --------
    Full relative precision for close points, where ``arccos`` would return 0 or lose half the digits:

    >>> import numpy as np
    >>> float(distance(np.array([1.0, 0, 0]), np.array([0, 1.0, 0])))
    1.5707963267948966
    >>> p = np.array([1.0, 1e-9, 0]) / np.hypot(1.0, 1e-9)
    >>> float(distance(np.array([1.0, 0, 0]), p))
    1e-09
    """
    return 2.0 * np.arctan2(norm(p - q), norm(p + q))


def check_not_antipodal(p, q, what="points"):
    theta = distance(p, q)
    bad = np.pi - theta < ANTIPODAL_TOL
    if np.any(bad):
        idx = np.argwhere(np.atleast_1d(bad))[0]
        raise InfeasibleSplineError(
            f"{what} {tuple(int(i) for i in idx)} are antipodal (distance π): no unique geodesic joins them; "
            "insert an intermediate point")
    return theta


def geodesic(t, p, q):
    r"""ς(t, p, q) of eq. (1): :math:`\frac{\sin((1-t)θ)}{\sin θ} p + \frac{\sin(tθ)}{\sin θ} q`.

    Written as ``(1−t)·sinc((1−t)θ)/sinc θ · p + t·sinc(tθ)/sinc θ · q``, exact as θ → 0. ``t`` broadcasts
    against the leading axes of ``p`` and ``q``.
    """
    p, q = np.asarray(p, float), np.asarray(q, float)
    theta = check_not_antipodal(p, q)
    t = np.asarray(t, float)
    s = sinc(theta)
    a = (1 - t) * sinc((1 - t) * theta) / s
    b = t * sinc(t * theta) / s
    return a[..., None] * p + b[..., None] * q


def geodesic_velocity(t, p, q):
    r"""β̇₁(t, p, q) = θ(−cos((1−t)θ) p + cos(tθ) q)/sin θ, the t-derivative of eq. (1)."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    theta = check_not_antipodal(p, q)
    t = np.asarray(t, float)
    s = sinc(theta)
    return (-np.cos((1 - t) * theta) / s)[..., None] * p + (np.cos(t * theta) / s)[..., None] * q


def geodesic_acceleration(t, p, q):
    """The second t-derivative of eq. (1): −θ² ς(t, p, q) (a great circle has no tangential acceleration)."""
    theta = distance(np.asarray(p, float), np.asarray(q, float))
    return -(theta**2)[..., None] * geodesic(t, p, q)


def exp_map(p, v):
    """exp_p(v) = cos|v| p + sinc|v| v, for v tangent at p."""
    p, v = np.asarray(p, float), np.asarray(v, float)
    nv = norm(v)
    return np.cos(nv)[..., None] * p + sinc(nv)[..., None] * v


def log_map(p, q):
    """log_p(q) = (q − <p,q> p)/sinc θ = β̇₁(0, p, q), the initial velocity of ς(·, p, q); |log_p q| = θ."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    theta = check_not_antipodal(p, q)
    return (q - dot(p, q)[..., None] * p) / sinc(theta)[..., None]


def reflect(p, q):
    """I_p(q) = 2<q, p> p − q of eq. (7): the reflection of q about the line spanned by p."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    return 2.0 * dot(q, p)[..., None] * p - q


def project_tangent(p, v):
    """The component of v tangent to the sphere at p."""
    return v - dot(p, v)[..., None] * p


def parallel_transport(p, q, v):
    r"""Transport v ∈ T_p S^m along the geodesic from p to q.

    Only the component of v along the direction of travel u = log_p(q)/θ turns (u ↦ cos θ u − sin θ p);
    the rest is unchanged. In closed form,
    :math:`P v = v − \frac{\langle v, q\rangle}{1 + \langle p, q\rangle}(p + q)`.
    """
    p, q, v = (np.asarray(x, float) for x in (p, q, v))
    check_not_antipodal(p, q)
    return v - (dot(v, q) / (1.0 + dot(p, q)))[..., None] * (p + q)
