r"""The de Casteljau recursion in truncated Taylor arithmetic: β and its t-derivatives through the third.

A *jet* is the list [f, f′, f″, f‴] of a quantity along t; sums, products, quotients and compositions of
jets follow Leibniz' and Faà di Bruno's rules. Each level of the recursion is ς(t, a, b) = A a + B b with

.. math::  A = W(1 − t, u),\quad B = W(t, u),\qquad W(s, u) = \frac{\sin s θ}{\sin θ} = s\,\frac{S(s^2 u)}{S(u)},
           \qquad u = θ^2,\quad S(v) = \frac{\sin\sqrt v}{\sqrt v}.

Written in u = θ² rather than θ, everything is smooth where the end points meet: S is entire, and θ² is an
analytic function of the squared chord D = |a − b|² for D < 4 (θ < π),

.. math::  θ^2 = g(D) = 4 \arcsin^2(\sqrt D / 2) = 2\sum_{k≥1} \frac{D^k}{k^2\binom{2k}{k}},\qquad
           g′ = \frac{θ}{\sin θ},\quad g″ = \frac{\sin θ − θ\cos θ}{2\sin^3θ},\quad
           g‴ = \frac{θ\sin^2θ − 3\cos θ(\sin θ − θ\cos θ)}{4\sin^5θ}.

So θ′, which jumps where two moving points cross, never appears: the jets of D (inner products of the
point jets) go through g, and S(u), S(s²u) through the jets of u. The closed forms lose relative precision
like ε/θ^{2k} for small arguments, so below a threshold both g and S are summed as power series (S^{(k)}
from S(v) = Σ (−v)^j/(2j+1)!): coincident points (a rest end, a dwell, crossing intermediate points) give
the exact limit and never NaN. θ = π (antipodal neighbours) is outside the domain: the geodesic is not
unique there and W has a pole 1/sin θ. Next to it, at δ = π − θ, each derivative through θ adds a power
of 1/δ to terms that cancel, so rounding is amplified up to ~ε/δ⁴ in β⃛ (measured ≤ 3ε/δ⁴, i.e. 6e-4
of |β⃛| at δ = 1e-3, where one end of a level moves fast and the other is at rest; typically 1e-6). The
chord jets are taken from |a + b| there, whose rounding shrinks with δ (the switch is at θ = π/2).

This is the order-3 path of :mod:`trajgen.curves.casteljau`, whose closed forms for orders ≤ 2 are faster;
the two agree to rounding on orders 0 to 2.
"""

from __future__ import annotations

import math

import numpy as np

#: below these arguments the series are used (relative truncation error < 1e-17 with the terms kept)
_SERIES_V = 0.5
_SERIES_D = 0.0625
_TERMS = 11


# --------------------------------------------------------------------------- jet arithmetic
def _zero(x):
    return isinstance(x, float) and x == 0.0


def _terms(*pairs):
    """Σ c·x·y over the pairs (c, x, y), skipping those with a literal zero (a constant's derivatives)."""
    out = 0.0
    for c, x, y in pairs:
        if not (_zero(x) or _zero(y)):
            term = x * y
            out = out + (term if c == 1 else c * term)
    return out


def mul(x, y):
    """Leibniz: the jet of x·y (entries may be scalars, arrays broadcast; literal zeros are skipped)."""
    return [x[0] * y[0],
            _terms((1, x[1], y[0]), (1, x[0], y[1])),
            _terms((1, x[2], y[0]), (2, x[1], y[1]), (1, x[0], y[2])),
            _terms((1, x[3], y[0]), (3, x[2], y[1]), (3, x[1], y[2]), (1, x[0], y[3]))]


def div(x, y):
    """The jet of x / y, from x = q·y solved order by order."""
    inv = 1.0 / y[0]
    q0 = x[0] * inv
    q1 = (x[1] - q0 * y[1]) * inv
    q2 = (x[2] - 2 * q1 * y[1] - q0 * y[2]) * inv
    q3 = (x[3] - 3 * (q2 * y[1] + q1 * y[2]) - q0 * y[3]) * inv
    return [q0, q1, q2, q3]


def compose(f, a):
    """Faà di Bruno: the jet of F(a(t)) from F, F′, F″, F‴ evaluated at a(t)."""
    a1sq = a[1] * a[1]
    return [f[0], f[1] * a[1], f[2] * a1sq + f[1] * a[2],
            (f[3] * a1sq + 3 * f[2] * a[2]) * a[1] + f[1] * a[3]]


def dot(x, y):
    """The jet of ⟨x, y⟩ over the leading (component) axis."""
    def ip(p, q):
        return np.einsum("i...,i...->...", p, q)

    return [ip(x[0], y[0]),
            ip(x[1], y[0]) + ip(x[0], y[1]),
            ip(x[2], y[0]) + 2 * ip(x[1], y[1]) + ip(x[0], y[2]),
            ip(x[3], y[0]) + 3 * (ip(x[2], y[1]) + ip(x[1], y[2])) + ip(x[0], y[3])]


# --------------------------------------------------------------------------- the two analytic functions
def _series(coef, z):
    """Σ coef[k, j] z^j for k = 0..3 (Horner)."""
    out = [np.full_like(z, c[-1]) for c in coef]
    for j in range(coef.shape[1] - 2, -1, -1):
        for k in range(4):
            out[k] = out[k] * z + coef[k, j]
    return out


def _derivative_coefficients(a):
    """Coefficients of the first three derivatives of Σ a_j z^j."""
    n = len(a)
    coef = np.zeros((4, n))
    for k in range(4):
        for j in range(n - k):
            coef[k, j] = a[j + k] * math.factorial(j + k) / math.factorial(j)
    return coef


_SINC = _derivative_coefficients([(-1) ** j / math.factorial(2 * j + 1) for j in range(_TERMS + 3)])
_ANGLE_SQ = _derivative_coefficients([0.0] + [2 / (k * k * math.comb(2 * k, k)) for k in range(1, _TERMS + 3)])


def sinc_derivatives(v):
    """S(v) = sin √v / √v and S′, S″, S‴ (d/dv), v ≥ 0: series below 1/2, else the closed forms
    S′ = (x cos x − sin x)/(2x³), S″ = ((3 − x²) sin x − 3x cos x)/(4x⁵),
    S‴ = −((15 − 6x²) sin x − (15 − x²) x cos x)/(8x⁷), x = √v (they lose ≲ 1e-12 relative at x = 1/√2)."""
    small = v < _SERIES_V
    if small.all():
        return _series(_SINC, v)
    out = _series(_SINC, np.where(small, v, 0.0))
    big = ~small
    x = np.sqrt(v[big])
    sx, cx, x2 = np.sin(x), np.cos(x), x * x
    closed = [sx / x,
              (x * cx - sx) / (2 * x2 * x),
              ((3 - x2) * sx - 3 * x * cx) / (4 * x2 * x2 * x),
              -((15 - 6 * x2) * sx - (15 - x2) * x * cx) / (8 * x2 * x2 * x2 * x)]
    for o, c in zip(out, closed, strict=True):
        o[big] = c
    return out


def angle_sq_derivatives(dsq, theta, sin_th, cos_th):
    """g(D) = θ² and g′, g″, g‴ (d/dD) at D = |a − b|², given θ and its sine and cosine (module docstring)."""
    small = dsq < _SERIES_D
    out = _series(_ANGLE_SQ, np.where(small, dsq, 0.0))
    out[0] = theta * theta
    if small.all():
        return out
    s = np.where(small, 1.0, sin_th)
    bracket = sin_th - theta * cos_th
    closed = [theta / s,
              bracket / (2 * s**3),
              (theta * sin_th**2 - 3 * cos_th * bracket) / (4 * s**5)]
    return out[:1] + [np.where(small, o, c) for o, c in zip(out[1:], closed, strict=True)]


# --------------------------------------------------------------------------- the recursion
def _angle(a, b, dsq):
    """θ = d(a, b) with its sine and cosine from the chords |a − b| = 2 sin(θ/2), |a + b| = 2 cos(θ/2)
    (full precision at both ends of [0, π])."""
    d = np.sqrt(dsq)
    ch = 0.5 * np.sqrt(np.einsum("i...,i...->...", a + b, a + b))
    return 2 * np.arctan2(d, 2 * ch), d * ch, ch * ch - 0.25 * dsq


def _angle_sq_jet(a, b):
    """The jet of u = θ² = d(a, b)² for moving points a, b (jets of (dim, k, N) arrays).

    The chord jet D = |a − b|² carries rounding ~ε|a − b||a − b|′ in D′; beyond θ = π/2 it is taken from
    the other chord instead, D = 4 − |a + b|² (the same for unit points), whose rounding ~ε|a + b||a + b|′
    shrinks with the distance δ = π − θ — it meets the pole of g there (g′ ~ 1/δ, g‴ ~ 1/δ⁵).
    """
    e = [p - q for p, q in zip(a, b, strict=True)]
    dsq = dot(e, e)
    theta, sin_th, cos_th = _angle(a[0], b[0], dsq[0])
    far = theta > 0.5 * np.pi
    if far.any():
        c = [p + q for p, q in zip(a, b, strict=True)]
        csq = dot(c, c)
        dsq = [dsq[0]] + [np.where(far, -ck, dk) for ck, dk in zip(csq[1:], dsq[1:], strict=True)]
    return compose(angle_sq_derivatives(dsq[0], theta, sin_th, cos_th), dsq)


def _weight_jets(t, u):
    """Jets of A = W(1 − t, u) and B = W(t, u), W(s, u) = s S(s²u)/S(u)."""
    denominator = compose(sinc_derivatives(u[0]), u)
    out = []
    for s, ds in ((1 - t, -1.0), (t, 1.0)):
        arg = mul([s * s, 2 * ds * s, 2.0, 0.0], u)  # s², (s²)′, (s²)″ = 2 since ṡ² = 1
        numerator = mul([s, ds, 0.0, 0.0], compose(sinc_derivatives(arg[0]), arg))
        out.append(div(numerator, denominator))
    return out


def evaluate_block(ctrl, t):
    """De Casteljau on a block, ``ctrl`` (dim, n+1, N), ``t`` (N,) → [β, β̇, β̈, β⃛], each (dim, N)."""
    a, b = ctrl[:, :-1], ctrl[:, 1:]
    zero = [0.0, 0.0, 0.0]
    # level 1: the end points are control points, so u is a constant of the segment
    theta = _angle(a, b, np.einsum("i...,i...->...", a - b, a - b))[0]
    u = [theta * theta] + zero
    pts = _combine(_weight_jets(t, u), [a] + zero, [b] + zero)
    for _ in range(ctrl.shape[1] - 2):
        a = [p[:, :-1] for p in pts]
        b = [p[:, 1:] for p in pts]
        pts = _combine(_weight_jets(t, _angle_sq_jet(a, b)), a, b)
    return [p[:, 0] for p in pts]


def _combine(weights, a, b):
    """The jets of A a + B b."""
    wa, wb = weights
    return [p + q for p, q in zip(mul(wa, a), mul(wb, b), strict=True)]
