r"""Smoothing a timed recording within a tolerance: the least-jerk fit of the waypoints, on S³.

Recordings (teleoperation, IMUs) carry noise that an interpolant turns into angular acceleration and jerk:
an interpolant must pass every sample, so noise of size ε at spacing h becomes jerk of order ε / h³. Here
the waypoints y_i (sign-aligned unit quaternions at times t_i) are fitted, not interpolated, by the quintic
smoothing spline in ambient R⁴,

.. math::  \min_p\ \sum_i w_i \lVert p(t_i) − y_i\rVert^2 + λ \int_{t_0}^{t_N} \lVert p'''(t)\rVert^2 dt,

a B-spline of degree 5 with a knot at every waypoint time (the exact minimiser over all C² curves of the
jerk functional, as the cubic smoothing spline is for ∫p″²; Reinsch 1967, Wahba 1990), resting at both ends
(p′ = p″ = 0 there: the first and last three coefficients are tied, as a timed plan rests at its ends).
The path is q(t) = p(t)/‖p(t)‖, with exact derivatives through s = (p·p)^{−1/2}
(:class:`SmoothedPath`). The penalty is Gram-exact: p‴ is a quadratic spline with coefficients D₃c, and its
Gram matrix is integrated by 3-point Gauss–Legendre per knot interval (exact for degree 4).

Why ambient R⁴ is right here: neighbouring samples and the fit lie within degrees of each other, where the
sphere is flat to second order (normalising moves a residual ε by O(ε³)), and the tangential part of p‴/‖p‖
is the jerk of the rotation to leading order. Sign alignment first keeps neighbours on one sheet.

**λ by generalised cross-validation** (Craven & Wahba 1979): λ minimises N·RSS(λ) / (N − tr H(λ))², H the
hat matrix of the fit, tr H by Hutchinson's estimator on 16 fixed random sign vectors (one sparse LU per λ
serves the fit and every probe), by golden-section search on log λ. GCV estimates the prediction error
against the true path without knowing the noise, so the fit keeps what the data carry and drops what they
do not; the noise level is estimated too, for the report only, from the normalised third divided
differences (on pure noise each is σ times a unit-norm weight vector), robustly by the median.

**The tolerance** (rotation angle per waypoint) is a hard bound: where a waypoint is farther than it from
the path, its weight grows by 4 (r_i / tol_i)² and the fit is solved again, until none is (weights → ∞
interpolate, so this ends). The report (``info["smoothing"]``) gives the tolerance
``smoothing``, the ``residuals`` (rotation angles 2 d_{S³}(q(t_i), y_i)), ``rms_residual``,
``peak_residual``, λ (``penalty_weight``), the noise estimate ``rms_noise`` (rotation angle) and the
``tolerance_rounds``.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import BSpline
from scipy.sparse.linalg import spsolve

from trajgen.errors import InputError
from trajgen.geometry import sphere

DEGREE = 5
#: rounds of raising the weights of waypoints beyond the tolerance
TOLERANCE_ROUNDS = 60


def _knot_vector(t):
    return np.concatenate([[t[0]] * DEGREE, t, [t[-1]] * DEGREE])


def _derivative_operator(knots, k, order):
    """Sparse D with D c = the B-spline coefficients (degree k − order, knots trimmed) of the order-th derivative:
    c′_j = k (c_{j+1} − c_j) / (t_{j+k+1} − t_{j+1}), applied ``order`` times."""
    op = sp.identity(len(knots) - k - 1, format="csr")
    for m in range(order):
        deg = k - m
        kn = knots[m:len(knots) - m]
        n = len(kn) - deg - 1
        span = kn[deg + 1:deg + n] - kn[1:n]
        scale = np.where(span > 0, deg / np.where(span > 0, span, 1.0), 0.0)
        d = sp.diags([-scale, scale], [0, 1], shape=(n - 1, n), format="csr")
        op = d @ op
    return op


def _jerk_gram(t, knots):
    """∫ p‴ᵀ p‴ dt as a quadratic form in the coefficients c: D₃ᵀ G₂ D₃ (Gauss–Legendre, exact)."""
    nodes, weights = np.polynomial.legendre.leggauss(3)
    a, b = t[:-1], t[1:]
    x = (0.5 * (b - a)[:, None] * nodes[None] + 0.5 * (a + b)[:, None]).ravel()
    wq = (0.5 * (b - a)[:, None] * weights[None]).ravel()
    inner = knots[3:-3]  # the knots of the degree-2 spline p‴
    basis = BSpline.design_matrix(x, inner, DEGREE - 3)
    gram = basis.T @ sp.diags(wq) @ basis
    d3 = _derivative_operator(knots, DEGREE, 3)
    return (d3.T @ gram @ d3).tocsc()


def _rest_map(n):
    """(n, n − 4) map from free coefficients to all: the first three equal, the last three equal."""
    rows = np.arange(n)
    cols = np.clip(rows - 2, 0, n - 5)
    return sp.csr_matrix((np.ones(n), (rows, cols)), shape=(n, n - 4))


@dataclasses.dataclass
class SmoothedPath:
    """q(t) = p(t)/‖p(t)‖ for the ambient quintic B-spline p; ``knots`` are the waypoint times."""

    ambient: BSpline
    knots: np.ndarray
    info: dict = dataclasses.field(default_factory=dict)

    @functools.cached_property
    def _derivative_splines(self):
        return [self.ambient] + [self.ambient.derivative(k) for k in (1, 2, 3)]

    def derivatives(self, t, order=2):
        """[q, q̇, q̈, q⃛][: order + 1] at times t (clipped to the knots), exact (Leibniz on p · s)."""
        t = np.clip(np.asarray(t, float), self.knots[0], self.knots[-1])
        flat = t.reshape(-1)
        p = [s(flat) for s in self._derivative_splines[:max(order, 0) + 1]]
        g = [sphere.dot(p[0], p[0])]
        if order >= 1:
            g.append(2.0 * sphere.dot(p[0], p[1]))
        if order >= 2:
            g.append(2.0 * (sphere.dot(p[1], p[1]) + sphere.dot(p[0], p[2])))
        if order >= 3:
            g.append(2.0 * (3.0 * sphere.dot(p[1], p[2]) + sphere.dot(p[0], p[3])))
        r = 1.0 / g[0]
        s0 = np.sqrt(r)
        s = [s0]  # derivatives of s = g^(−1/2)
        if order >= 1:
            s.append(-0.5 * s0 * r * g[1])
        if order >= 2:
            s.append(0.75 * s0 * r * r * g[1] ** 2 - 0.5 * s0 * r * g[2])
        if order >= 3:
            s.append(-1.875 * s0 * r**3 * g[1] ** 3 + 2.25 * s0 * r * r * g[1] * g[2] - 0.5 * s0 * r * g[3])
        binom = ((1,), (1, 1), (1, 2, 1), (1, 3, 3, 1))
        out = []
        for k in range(order + 1):
            out.append(sum(c * p[j] * s[k - j][:, None] for j, c in enumerate(binom[k])))
        return [o.reshape(t.shape + (4,)) for o in out]

    def evaluate(self, t, order=0):
        return self.derivatives(t, order)[order]

    __call__ = evaluate


@dataclasses.dataclass(frozen=True)
class Smoothed:
    """The smoothed path, the residuals at the waypoints (rotation angles, rad) and the report for ``info``."""

    path: SmoothedPath
    residuals: np.ndarray
    info: dict


def noise_level(y, t) -> float:
    """σ̂²: the noise variance in ambient R⁴ (summed over the components), from the unit-norm third divided
    differences of the samples (median absolute value / 0.6745 per component, squared and summed)."""
    win_t = np.lib.stride_tricks.sliding_window_view(t, 4)
    diff = win_t[:, :, None] - win_t[:, None, :]
    np.einsum("ikk->ik", diff)[:] = 1.0
    d = 1.0 / diff.prod(axis=2)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    win = np.lib.stride_tricks.sliding_window_view(y, 4, axis=0)  # (N−3, 4 components, 4 in the window)
    e = np.einsum("icw,iw->ic", win, d)
    return float(((np.median(np.abs(e), axis=0) / 0.6745) ** 2).sum())


class _Fit:
    """The linear algebra of one data set: design, penalty and rest map, solved for weights and λ."""

    def __init__(self, y, t):
        self.y, self.t = y, t
        self.knots = _knot_vector(t)
        self.design = BSpline.design_matrix(t, self.knots, DEGREE).tocsr()
        self.rest = _rest_map(self.design.shape[1])
        self.a = (self.design @ self.rest).tocsc()
        self.penalty = (self.rest.T @ _jerk_gram(t, self.knots) @ self.rest).tocsc()

    def coefficients(self, w, lam):
        lhs = (self.a.T @ sp.diags(w) @ self.a + lam * self.penalty).tocsc()
        return self.rest @ spsolve(lhs, self.a.T @ (w[:, None] * self.y))

    def gcv(self, lam, probes):
        """Generalised cross-validation N·RSS / (N − tr H)² at λ (unit weights), tr H by Hutchinson's estimator
        on the fixed Rademacher ``probes`` (N, k), with one factorisation for the fit and all probes."""
        from scipy.sparse.linalg import splu

        ata = (self.a.T @ self.a).tocsc()
        lu = splu((ata + lam * self.penalty).tocsc())
        c = lu.solve(np.asarray(self.a.T @ self.y))
        rss = float(np.sum((self.a @ c - self.y) ** 2))
        hz = self.a @ lu.solve(np.asarray(self.a.T @ probes))
        trace = float(np.mean(np.sum(probes * hz, axis=0)))
        n = len(self.y)
        return n * rss / max(n - trace, 1.0) ** 2

    def values(self, c):
        return self.design @ c


def smooth(q, t, tolerance) -> Smoothed:
    """The least-jerk fit of aligned unit quaternions ``q`` (N, 4) at strictly increasing times ``t``, within
    ``tolerance`` (rotation angle, rad; a number or one per waypoint) of each (see the module docstring)."""
    y = np.asarray(q, float)
    t = np.asarray(t, float)
    n = len(y)
    tolerance = np.broadcast_to(np.asarray(tolerance, float), (n,)).copy()
    if np.any(~np.isfinite(tolerance)) or np.any(tolerance < 0):
        raise InputError("smoothing must be a non-negative tolerance in rad (smoothing_deg in degrees), "
                         "one number or one per waypoint")
    if n < DEGREE + 2:
        raise InputError(f"smoothing fits recordings: it needs at least {DEGREE + 2} timed waypoints, got {n}")
    fit = _Fit(y, t - t[0])  # differences of the times only: any time base
    sigma2 = noise_level(y, t - t[0])
    w = np.ones(n)
    lam = float(np.exp(_gcv_log_lambda(fit)) * (float(t[-1] - t[0]) / (n - 1)) ** 5)
    c = fit.coefficients(w, lam)
    r = _residuals(fit.values(c), y)
    rounds = 0
    while np.any(r > tolerance) and rounds < TOLERANCE_ROUNDS:
        over = r > tolerance
        w[over] *= 4.0 * (r[over] / np.maximum(tolerance[over], 1e-12)) ** 2
        c = fit.coefficients(w, lam)
        r = _residuals(fit.values(c), y)
        rounds += 1
    if np.any(r > tolerance):
        i = int(np.argmax(r - tolerance))
        raise InputError(f"smoothing: waypoint {i} stays {np.degrees(r[i]):.3g} deg from the fit, beyond the "
                         f"tolerance {np.degrees(tolerance[i]):.3g} deg: raise the tolerance")
    path = SmoothedPath(BSpline(fit.knots + t[0], c, DEGREE), t.copy())
    info = {"smoothing": tolerance.tolist() if np.ptp(tolerance) else float(tolerance[0]),
            "rms_residual": float(np.sqrt(np.mean(r**2))), "peak_residual": float(r.max()),
            "residuals": r.tolist(), "penalty_weight": lam, "rms_noise": float(2.0 * np.sqrt(sigma2)),
            "tolerance_rounds": rounds}
    path.info.update(method="smoothed", smoothing=info)
    return Smoothed(path, r, info)


def _gcv_log_lambda(fit, probes=16, steps=28):
    """log(λ / h⁵) minimising :meth:`_Fit.gcv`, by golden-section search on [−20, 40]."""
    n = len(fit.y)
    h = float(fit.t[-1]) / (n - 1)
    z = np.random.default_rng(0).choice([-1.0, 1.0], size=(n, probes))
    score = functools.lru_cache(maxsize=None)(lambda x: fit.gcv(np.exp(x) * h**5, z))
    lo, hi = -20.0, 40.0
    g = (np.sqrt(5.0) - 1.0) / 2.0
    a, b = hi - g * (hi - lo), lo + g * (hi - lo)
    for _ in range(steps):
        if score(a) <= score(b):
            hi, b = b, a
            a = hi - g * (hi - lo)
        else:
            lo, a = a, b
            b = lo + g * (hi - lo)
    return 0.5 * (lo + hi)


def _residuals(p, y):
    return 2.0 * sphere.distance(p / np.linalg.norm(p, axis=1, keepdims=True), y)
