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
the two agree to rounding on orders 0 to 2. At an end point alone, :func:`~trajgen.curves.jet_casteljau.start_jet` gives the same jet from
Taylor coefficients, without the series in t.
"""

from __future__ import annotations

import math

import numpy as np

from trajgen.geometry.sphere import dot_rows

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
    ip = dot_rows
    return [ip(x[0], y[0]),
            ip(x[1], y[0]) + ip(x[0], y[1]),
            ip(x[2], y[0]) + 2 * ip(x[1], y[1]) + ip(x[0], y[2]),
            ip(x[3], y[0]) + 3 * (ip(x[2], y[1]) + ip(x[1], y[2])) + ip(x[0], y[3])]


def squared_norm(x):
    """The jet of |x|², as :func:`dot` (x, x) with the symmetric terms taken once (the same to rounding)."""
    ip = dot_rows
    return [ip(x[0], x[0]), 2 * ip(x[1], x[0]), 2 * ip(x[2], x[0]) + 2 * ip(x[1], x[1]),
            2 * ip(x[3], x[0]) + 6 * ip(x[2], x[1])]


# --------------------------------------------------------------------------- the two analytic functions
def _series(coef, z, ratios):
    """Σ coef[k, j] z^j for each row k of ``coef`` (Horner), the terms below 1e-17 of the leading one left out (they
    decay monotonically below the thresholds; close points need only a few). ``ratios`` are the table's
    :func:`_term_ratios`."""
    zmax = float(z.max(initial=0.0))
    terms, power = 2, 1.0
    for j, ratio in enumerate(ratios):
        if ratio * power > 1e-17:
            terms = max(terms, j + 1)
        power *= zmax
    out = []
    for c in coef:  # in place after the first step: no new array per term
        o = c[terms - 1] * z
        o += c[terms - 2]
        for j in range(terms - 3, -1, -1):
            o *= z
            o += c[j]
        out.append(o)
    return out


def _term_ratios(coef):
    """Per power j, the largest |coef[k, j]| relative to its row's leading coefficient (the first nonzero
    of the two lowest): where that times z^j falls below 1e-17 the term is left out."""
    lead = np.abs(coef[:, :1]) + (coef[:, :1] == 0) * np.abs(coef[:, 1:2])
    return (np.abs(coef) / lead).max(axis=0).tolist()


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
#: _term_ratios of the tables (of _SINC by how many of its leading rows are summed)
_SINC_RATIOS = {rows: _term_ratios(_SINC[:rows]) for rows in range(1, 5)}
_ANGLE_SQ_RATIOS = _term_ratios(_ANGLE_SQ)
_ANGLE_SQ_VALUE_RATIOS = _term_ratios(_ANGLE_SQ[:1])


def sinc_derivatives(v, count=4):
    """S(v) = sin √v / √v and S′, S″, S‴ (d/dv), v ≥ 0, the first ``count`` of them: series below 1/2, else
    the closed forms S′ = (x cos x − sin x)/(2x³), S″ = ((3 − x²) sin x − 3x cos x)/(4x⁵),
    S‴ = −((15 − 6x²) sin x − (15 − x²) x cos x)/(8x⁷), x = √v (they lose ≲ 1e-12 relative at x = 1/√2)."""
    small = v < _SERIES_V
    if small.all():
        return _series(_SINC[:count], v, _SINC_RATIOS[count])
    out = _series(_SINC[:count], np.where(small, v, 0.0), _SINC_RATIOS[count])
    big = ~small
    x = np.sqrt(v[big])
    sx, cx, x2 = np.sin(x), np.cos(x), x * x
    closed = [lambda: sx / x,
              lambda: (x * cx - sx) / (2 * x2 * x),
              lambda: ((3 - x2) * sx - 3 * x * cx) / (4 * x2 * x2 * x),
              lambda: -((15 - 6 * x2) * sx - (15 - x2) * x * cx) / (8 * x2 * x2 * x2 * x)]
    for o, c in zip(out, closed[:count], strict=True):
        o[big] = c()
    return out


def angle_sq_derivatives(dsq, theta, sin_th, cos_th):
    """g(D) = θ² and g′, g″, g‴ (d/dD) at D = |a − b|², given θ and its sine and cosine (module docstring)."""
    small = dsq < _SERIES_D
    out = _series(_ANGLE_SQ, np.where(small, dsq, 0.0), _ANGLE_SQ_RATIOS)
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
    ch = 0.5 * np.sqrt(dot_rows(a + b, a + b))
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
    theta = _angle(a, b, dot_rows(a - b, a - b))[0]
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


# --------------------------------------------------------------------------- the jet at an end point
def start_jet(ctrl):
    r"""β_n and its first three t-derivatives at t = 0, for curves ``ctrl`` (S, n+1, dim): four (S, dim).

    At t = 0 every level of the recursion sits at its first point, β_L(0; x_j…) = x_j, so only Taylor
    coefficients are needed and no function of t is summed. Each level is the exponential map of the log
    vector,

    .. math::  ς(t, a, b) = \cos(tθ)\, a + t\,S(t^2θ^2)\, w,\qquad w = \log_a b = \frac{b − C(u)\, a}{S(u)},
               \qquad u = θ^2,\ C(u) = \cos\sqrt u,

    so with a = Σ a_k t^k, w = Σ w_k t^k, u = Σ u_k t^k (Taylor coefficients of the moving points)

    .. math::  ς_0 = a_0,\ ς_1 = a_1 + w_0,\ ς_2 = a_2 − \tfrac{u_0}{2} a_0 + w_1,\
               ς_3 = a_3 − \tfrac{u_0}{2} a_1 − \tfrac{u_1}{2} a_0 + w_2 − \tfrac{u_0}{6} w_0.

    u comes from the chord D = |a − b|² through g (module docstring; beyond θ = π/2 from 4 − |a + b|²), whose
    derivatives are those of 1/S at u: g′ = θ/sin θ = 1/S(u), g″ = (1/S)′(u) g′; and
    w from C and 1/S composed with u to second order (C′ = −S/2, C″ = −S′/2). Since a_0 = x_j and b_0 = x_{j+1}
    at every level, θ, u_0, w_0 and the function values are those of the control legs, computed once. The
    lower degrees then have closed forms: ς_1 adds w_0 per level, so β_L(·; x_j…) has degree-1 coefficient
    L w_{0j}; ς_2 is affine in the degree-1 coefficients with constant coefficients, so its degree-2
    coefficient is −L u_{0j} x_j / 2 + L(L − 1)/2 · W_j, W_j the w_1 of unit degree-1 coefficients
    (a_1, b_1) = (w_{0j}, w_{0,j+1}). The degree-3 coefficient of the first point gains, from level λ to
    λ + 1, an increment built from degree-2 coefficients (quadratic in λ) and products of degree-1 ones
    (linear in λ): a quadratic in λ, so it is summed in closed form too (Σλ = n(n−1)/2, Σλ² =
    (n−1)n(2n−1)/6 over λ < n). Four control points enter. Every function is entire in u or
    analytic in D below π and evaluated by its series near 0, so coincident control points (a rest end) give
    the exact limit. This is the order-3 recursion restricted to t = 0 (they agree to rounding).
    """
    x = np.asarray(ctrl, float)
    return [o.T for o in _blocks(np.transpose(x, (2, 1, 0)), x.shape[1] - 1, range(4))]


def end_third_derivatives(ctrl):
    """β⃛ at t = 0 and at t = 1 of curves ``ctrl`` (S, n+1, dim): (S, 2, dim), as :func:`~trajgen.curves.jet_casteljau.start_jet` gives
    them. The end is the start of the reversed curve, whose odd derivatives change sign; only the four
    control points next to each end enter, so only those are gathered."""
    x = np.asarray(ctrl, float)
    n, count = x.shape[1] - 1, len(x)
    near = min(n, 3) + 1
    # (dim, near, 2S): the first points of every curve, then the last points reversed
    both = np.empty((x.shape[2], near, 2 * count))
    both[:, :, :count] = np.transpose(x[:, :near], (2, 1, 0))
    both[:, :, count:] = np.transpose(x[:, ::-1][:, :near], (2, 1, 0))
    jerk = start_third_derivative(both, n)
    out = np.empty((count, 2, x.shape[2]))
    out[:, 0] = jerk[:, :count].T
    np.negative(jerk[:, count:].T, out=out[:, 1])
    return out


def start_third_derivative(x, n):
    """β⃛(0) of curves of degree n from their first min(n, 3) + 1 control points (the others do not enter),
    given component-major as ``x`` (dim, min(n, 3) + 1, S): (dim, S)."""
    return _blocks(x, n, (3,))[0]


#: curves per block in start_jet
_JET_BLOCK = 2048


def _blocks(x, n, orders):
    """The jets of ``orders`` at t = 0 for curves of degree n, ``x`` (dim, ≥ min(n, 3) + 1, S) component-major,
    in blocks that stay in cache: a list of (dim, S)."""
    out = [np.empty((x.shape[0], x.shape[2])) for _ in orders]
    for lo in range(0, x.shape[2], _JET_BLOCK):
        block = slice(lo, lo + _JET_BLOCK)
        jet = _start_jet_block(np.ascontiguousarray(x[:, :, block]), n, lower=min(orders) < 3)
        for o, k in zip(out, orders, strict=True):
            o[:, block] = jet[k]
    return out


def _start_jet_block(x, n, lower=True):
    """:func:`~trajgen.curves.jet_casteljau.start_jet` on a block ``x`` (dim, ≥ min(n, 3) + 1, S) of curves of degree n: [β, β̇, β̈, β⃛] at
    t = 0, each (dim, S); with ``lower=False`` only β⃛ (the others None)."""
    legs = _Legs(x[:, : min(n, 3)], x[:, 1 : min(n, 3) + 1])
    u0, a0, w0, m0 = legs.u0[0], legs.a0[:, 0], legs.w0[:, 0], legs.m0[:, 0]
    if n == 1:  # fixed ends
        return [x[:, 0], w0, -u0 * a0, -u0 * w0]
    # the degree-2 recursion with unit degree-1 coefficients (a₁, b₁) = (w₀ⱼ, w₀ⱼ₊₁), for j = 0 and 1
    pair = min(n - 1, 2)
    a1, b1 = legs.w0[:, :pair], legs.w0[:, 1 : pair + 1]
    e1 = a1 - b1
    d1 = legs.chord(slice(0, pair), lambda: 2 * dot_rows(legs.e0[:, :pair], e1), lambda: -2 * dot_rows(legs.c0[:, :pair], a1 + b1))
    u1 = legs.r[0][:pair] * d1  # g′ = 1/S
    cos1, inv1 = -0.5 * legs.s[0][:pair] * u1, legs.r[1][:pair] * u1
    m1 = b1 - legs.cos0[:pair] * a1 - cos1 * legs.a0[:, :pair]
    unit2 = legs.r[0][:pair] * m1 + inv1 * legs.m0[:, :pair]
    # level λ's degree-2 coefficients of the first two points x₀, x₁ are λ·lin + λ²·quad with
    # lin = −(u₀x + unit2)/2 and quad = unit2/2 (n = 2: the second point's unit2 does not enter, zero)
    p0, p1 = unit2[:, 0], (unit2[:, 1] if pair == 2 else np.zeros_like(a0))
    x1 = legs.a0[:, 1]
    dd1, dd2 = _second_chord(legs, p0, p1, x1, e1[:, 0], a1[:, 0] + b1[:, 0])  # u₂ = λ v1 + λ² v2 via g
    s0, s1 = legs.s[0][0], legs.s[1][0]
    r0, r1, r2 = legs.r[0][0], legs.r[1][0], legs.r[2]
    g1, g2 = r0, r0 * r1  # g′ = 1/S, g″ = −S′/S³
    uu = u1[0] * u1[0]
    v1, v2 = g1 * dd1, g1 * dd2 + 0.5 * g2 * d1[0] * d1[0]  # u₂ = λ v1 + λ² v2
    k1, k2 = -0.5 * s0 * v1, -0.5 * (s0 * v2 + 0.5 * s1 * uu)  # C's degree 2
    i1, i2 = r1 * v1, r1 * v2 + 0.5 * r2 * uu  # 1/S's degree 2
    # The step to level λ + 1 adds −u₀w₀/6 + λ (w2_lin − (u₀a₁ + u₁a₀)/2) + λ² w2_quad, with w2_lin and
    # w2_quad w's degree-2 coefficients from lin and quad; summed over λ < n (Σλ = B, Σλ² = C) and
    # collected by the vectors they multiply: unit2 enters through lin₁ − cos θ₀ lin₀ and quad₁ − cos θ₀ quad₀,
    # both in Q = unit2₁ − cos θ₀ unit2₀ (the first term).
    big_b, big_c, cos0 = 0.5 * n * (n - 1), (n - 1) * n * (2 * n - 1) / 6, legs.cos0[0]
    third = (r0 * (0.5 * (big_c - big_b))) * (p1 - cos0 * p0)
    for coef, vec in (((-0.5 * big_b) * r0 * legs.u0[1], x1),
                      (r0 * ((0.5 * big_b) * cos0 * u0 - big_b * k1 - big_c * k2) - (0.5 * big_b) * u1[0], a0),
                      ((-n / 6 - 0.5 * big_b) * u0 - big_c * r0 * cos1[0], w0),
                      (big_b * i1 + big_c * i2, m0),
                      (big_c * inv1[0], m1[:, 0])):
        third += coef * vec
    third *= 6.0
    if not lower:
        return [None, None, None, third]
    second = -0.5 * n * u0 * a0 + big_b * p0
    return [x[:, 0], n * w0, 2.0 * second, third]


def _second_chord(legs, p0, p1, x1, e1, c1):
    """The degree-2 Taylor coefficient of the first leg's chord D at level λ, λ·dd1 + λ²·dd2, from the
    degree-2 coefficients λ·lin + λ²·quad of its end points (lin = −(u₀x + p)/2, quad = p/2 with p = ``p0``,
    ``p1``) and the unit degree-1 chord ``e1`` (``c1`` for the other chord beyond π/2, :meth:`_Legs.chord`)."""
    e0, c0, x0, u0 = legs.e0[:, 0], legs.c0[:, 0], legs.a0[:, 0], legs.u0

    def near():
        ed = dot_rows(e0, p0 - p1)
        return -(u0[0] * dot_rows(e0, x0) - u0[1] * dot_rows(e0, x1) + ed), ed + dot_rows(e1, e1)

    def far():
        cs = dot_rows(c0, p0 + p1)
        return u0[0] * dot_rows(c0, x0) + u0[1] * dot_rows(c0, x1) + cs, -(cs + dot_rows(c1, c1))

    if legs.any_far and legs.far[0].any():
        (n1, n2), (f1, f2) = near(), far()
        return np.where(legs.far[0], f1, n1), np.where(legs.far[0], f2, n2)
    return near()


class _Legs:
    """The control legs' constants (θ, u₀, w₀ and C, 1/S with their derivatives) for :func:`~trajgen.curves.jet_casteljau.start_jet`.

    The derivatives of g(D) = θ² need no series of their own: g′ = θ/sin θ = 1/S(u) and g″ = (1/S)′ g′.
    1/S is needed on every leg, its first u-derivative on the first two, the second on the first only.
    """

    def __init__(self, a0, b0):
        self.a0, self.e0, self.c0 = a0, a0 - b0, a0 + b0
        dsq, csq = dot_rows(self.e0, self.e0), dot_rows(self.c0, self.c0)
        cos_th = 0.25 * (csq - dsq)  # ⟨a, b⟩
        if dsq.max(initial=0.0) < _SERIES_D:  # short legs (the usual case): u = g(D) by its series
            self.u0 = _series(_ANGLE_SQ[:1], dsq, _ANGLE_SQ_VALUE_RATIOS)[0]
            self.far, self.any_far = np.zeros(dsq.shape, dtype=bool), False
        else:  # θ = 2 atan2(|a − b|, |a + b|) as in _angle, full precision at both ends
            theta = 2 * np.arctan(np.sqrt(dsq / np.maximum(csq, np.finfo(float).tiny)))
            self.far = theta > 0.5 * np.pi
            self.any_far = bool(self.far.any())
            self.u0 = theta * theta
        self.s = sinc_derivatives(self.u0, 3)
        s0, s1, s2 = self.s
        r0 = 1.0 / s0
        r1 = -s1[:2] * r0[:2] ** 2
        self.r = (r0, r1, (2 * s1[0] * s1[0] * r0[0] - s2[0]) * r0[0] ** 2)  # 1/S and its u-derivatives
        self.cos0 = cos_th
        self.m0 = b0 - cos_th * a0
        self.w0 = self.r[0] * self.m0

    def chord(self, j, e, c):
        """A Taylor coefficient of D for legs j from the chords' (callables: from a − b, beyond π/2 a + b)."""
        if self.any_far and self.far[j].any():
            return np.where(self.far[j], c(), e())
        return e()
