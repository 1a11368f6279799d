r"""The time-optimal speed profile along a fixed path under velocity and acceleration limits.

A geometric path γ(u) (unit quaternions, any regular parameter u) is traversed with speed u̇ ≥ 0. With
x = u̇² and the path's own rates ω_u = 2 vec(γ′ ⊗ γ*), α_u = 2 vec(γ″ ⊗ γ*) (world frame, per unit u),

.. math::  ω = ω_u \dot u,\qquad α = α_u x + ω_u \ddot u,\qquad \frac{dx}{du} = 2\ddot u,

and joints θ(u) of a wrist likewise (θ̇ = θ_u u̇, θ̈ = θ_uu x + θ_u ü). The limits become, at every u,

* |ω_u| u̇ ≤ ω_max and |θ_{u,k}| u̇ ≤ θ̇_{k,max}: an upper bound on x;
* |α_u x + ω_u ü| ≤ α_max: for given x an interval of ü (a quadratic in ü), non-empty while
  x ≤ α_max |ω_u| / |α_u × ω_u| (the curvature bound);
* |θ_{uu,k} x + θ_{u,k} ü| ≤ θ̈_{k,max}: an interval of ü, linear in x.

This is the TOPP problem (Bobrow, Dubowsky & Gibson 1985; in its discrete "reachability" form as in
toppra, Pham & Pham 2018). On a grid u_0 < … < u_N with ü constant on each interval (x linear in u), the
backward pass computes the largest controllable x_j — the largest x from which the rest of the path can still
brake to rest, x_j + 2Δu_j ü_min(x_j) ≤ K_{j+1}, without a braking forced beyond rest,
x_j + 2Δu_j ü_max(x_j) ≥ 0 — and the forward pass then takes the largest admissible ü at
every step. Every lower bound ü_min(x) is convex in x (linear for the joints, −√(c − d x²) for the tool) and
every upper bound concave, so the controllable set is [0, K_j], K_j the minimum of closed-form roots, one or
two per constraint.

Where the path almost stops in space (a sharp turn: ω_u → 0) neither u̇ nor ü would be bounded by the tool
limits, and a grid could not follow; both are bounded as if |ω_u| were at least :data:`CRAWL` of its median
(the path is then crossed slowly there, which costs little time since it is short in angle). The result is bang-bang:
ü jumps where the profile switches between accelerating, following the velocity limit curve and braking.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

#: |ω_u| below this fraction of its largest value counts as zero (no speed bound, no ü bound from ω)
TINY = 1e-12
#: the smallest |ω_u|, as a fraction of its median, that the speed bound believes (see velocity_limit_curve)
CRAWL = 0.1


@dataclasses.dataclass(frozen=True)
class PathRates:
    """The path's rates per unit u on a grid: tool (N+1, 3) ω_u and α_u; joints (N+1, k) θ_u, θ_uu or None."""

    u: np.ndarray
    omega_u: np.ndarray
    alpha_u: np.ndarray
    joint_u: np.ndarray | None = None
    joint_uu: np.ndarray | None = None


@dataclasses.dataclass(frozen=True)
class Bounds:
    """Limits as data: tool speed and acceleration, per-joint speed and acceleration (None: no joints)."""

    velocity: float
    acceleration: float
    joint_velocity: np.ndarray | None = None
    joint_acceleration: np.ndarray | None = None


@dataclasses.dataclass(frozen=True)
class SpeedProfile:
    """x_j = u̇² at the grid points and the constant ü_j on each interval (bang-bang)."""

    u: np.ndarray
    x: np.ndarray
    acc: np.ndarray

    @property
    def speed(self) -> np.ndarray:
        return np.sqrt(self.x)

    @property
    def interval_times(self) -> np.ndarray:
        """Δt_j = 2Δu_j / (u̇_j + u̇_{j+1}): exact for ü constant on the interval."""
        v = self.speed
        return 2.0 * np.diff(self.u) / (v[:-1] + v[1:])

    @property
    def duration(self) -> float:
        return float(self.interval_times.sum())


def _tool_terms(rates: PathRates, a_max):
    w2 = np.einsum("ij,ij->i", rates.omega_u, rates.omega_u)
    w2 = np.maximum(w2, TINY * max(w2.max(), 1e-300))
    beta = np.einsum("ij,ij->i", rates.alpha_u, rates.omega_u)
    g2 = np.einsum("ij,ij->i", *(np.cross(rates.alpha_u, rates.omega_u),) * 2)
    return w2, beta, g2, w2 * a_max * a_max


def _joint_terms(rates: PathRates, a_max):
    """|c x + d ü| ≤ a as ü ∈ [−e − r x, e − r x] with r = c/d, e = a/|d| (d = 0: only the x bound)."""
    c, d = rates.joint_uu, rates.joint_u
    scale = np.abs(d).max(axis=0, keepdims=True)
    small = np.abs(d) <= TINY * np.maximum(scale, 1e-300)
    safe = np.where(small, 1.0, d)
    r = np.where(small, 0.0, c / safe)
    e = np.where(small, np.inf, a_max / np.abs(safe))
    xcap = np.where(small & (np.abs(c) > 0), a_max / np.where(np.abs(c) > 0, np.abs(c), 1.0), np.inf).min(axis=1)
    return r, e, xcap


def _interval(x, tool, linear):
    """Lower and upper bound of admissible ü at x (vectorised over the grid)."""
    w2, beta, g2, big_r = tool
    root = np.sqrt(np.maximum(big_r - g2 * x * x, 0.0))
    lo, hi = (-beta * x - root) / w2, (-beta * x + root) / w2
    r, e, _ = linear
    lo = np.maximum(lo, (-e - r * x[:, None]).max(axis=1))
    hi = np.minimum(hi, (e - r * x[:, None]).min(axis=1))
    return lo, hi


def _crawl_terms(tool, a_max, n):
    """|ü| · CRAWL · median|ω_u| ≤ α_max as a linear constraint: where the path almost stops in space
    (ω_u → 0 at a sharp turn) α = α_u x + ω_u ü would allow any ü, and the law would jerk."""
    d = CRAWL * np.sqrt(np.median(tool[0]))
    return np.zeros((n, 1)), np.full((n, 1), a_max / d), np.full(n, np.inf)


def _linear_terms(rates: PathRates, bounds: Bounds, tool):
    crawl = _crawl_terms(tool, bounds.acceleration, len(rates.u))
    if rates.joint_u is None:
        return crawl
    joints = _joint_terms(rates, bounds.joint_acceleration)
    return (np.hstack([joints[0], crawl[0]]), np.hstack([joints[1], crawl[1]]), joints[2])


def velocity_limit_curve(rates: PathRates, bounds: Bounds, tool, linear) -> np.ndarray:
    """The largest x at each grid point where some ü satisfies every limit (speed, acceleration)."""
    w2, _, g2, big_r = tool
    # where the path almost stops in space (a sharp turn: ω_u → 0) u̇ would grow without bound and the grid
    # could not follow; the speed bound uses at least :data:`CRAWL` of the typical |ω_u|
    cap = bounds.velocity**2 / np.maximum(w2, CRAWL**2 * np.median(w2))
    with np.errstate(over="ignore"):  # a vanishing g2 overflows to +inf: no bound there, as np.inf below
        cap = np.minimum(cap, np.where(g2 > 0, np.sqrt(big_r / np.where(g2 > 0, g2, 1.0)), np.inf))
    if rates.joint_u is not None:
        du = np.abs(rates.joint_u)
        with np.errstate(divide="ignore"):
            cap = np.minimum(cap, np.min((bounds.joint_velocity / du) ** 2, axis=1))
    cap = np.minimum(cap, linear[2])
    # the tool's and the linear ü intervals must overlap: lo − hi is convex in x and negative at 0,
    # so the admissible x form [0, x̄]; bisection for x̄ on the whole grid at once
    lo_x, hi_x = np.zeros_like(cap), cap.copy()
    lo, hi = _interval(hi_x, tool, linear)
    ok = lo <= hi
    lo_x[ok] = hi_x[ok]
    for _ in range(60):
        mid = 0.5 * (lo_x + hi_x)
        lo, hi = _interval(mid, tool, linear)
        good = lo <= hi
        lo_x = np.where(good, mid, lo_x)
        hi_x = np.where(good, hi_x, mid)
    return lo_x


def constraints(rates: PathRates, bounds: Bounds):
    """The limits on the grid as the profile uses them: tool terms, linear terms, limit curve."""
    tool = _tool_terms(rates, bounds.acceleration)
    linear = _linear_terms(rates, bounds, tool)
    return tool, linear, velocity_limit_curve(rates, bounds, tool, linear)


def time_optimal_profile(rates: PathRates, bounds: Bounds, extra_cap=None, prepared=None) -> SpeedProfile:
    """The bang-bang profile from rest to rest (see the module docstring), x ≤ the limit curve everywhere
    and ≤ ``extra_cap`` (N+1,) if given; ``prepared`` is :func:`constraints` of the same rates and bounds."""
    u = np.asarray(rates.u, float)
    du = np.diff(u)
    tool, linear, cap = prepared if prepared is not None else constraints(rates, bounds)
    if extra_cap is not None:
        cap = np.minimum(cap, extra_cap)
    w2, beta, g2, big_r = (a.tolist() for a in tool)
    jr, je = linear[0].tolist(), linear[1].tolist()
    n = len(u) - 1
    big_k = [0.0] * (n + 1)  # largest controllable x (rest at the end)
    capl, dul = cap.tolist(), du.tolist()
    for j in range(n - 1, -1, -1):
        k_next, h2 = big_k[j + 1], 2.0 * dul[j]
        best = capl[j]
        # tool: (1 − cβ) x − c √(R − g² x²) ≤ K with c = 2Δu / |ω_u|²
        c = h2 / w2[j]
        m = 1.0 - c * beta[j]
        qa = m * m + c * c * g2[j]
        if m > 0:
            disc = c * c * (m * m * big_r[j] - g2[j] * k_next * k_next + c * c * g2[j] * big_r[j])
            if disc >= 0:
                best = min(best, (m * k_next + math.sqrt(disc)) / qa)
        else:
            # and not overshooting rest: (1 − cβ) x + c √(R − g² x²) ≥ 0, i.e. the braking is not forced
            best = min(best, c * math.sqrt(big_r[j] / qa))
        for r, e in zip(jr[j], je[j], strict=True):
            slope = 1.0 - h2 * r
            if not math.isfinite(e):
                continue
            if slope > 0:
                best = min(best, (k_next + h2 * e) / slope)
            else:
                best = min(best, h2 * e / -slope)
        big_k[j] = max(best, 0.0)
    x = [0.0] * (n + 1)
    acc = [0.0] * n
    for j in range(n):
        xj, h2 = x[j], 2.0 * dul[j]
        root = math.sqrt(max(big_r[j] - g2[j] * xj * xj, 0.0))
        hi = (-beta[j] * xj + root) / w2[j]
        for r, e in zip(jr[j], je[j], strict=True):
            hi = min(hi, e - r * xj)
        a = min(hi, (big_k[j + 1] - xj) / h2)
        nxt = min(max(xj + h2 * a, 0.0), big_k[j + 1])
        acc[j] = (nxt - xj) / h2
        x[j + 1] = nxt
    x[n] = 0.0
    acc[n - 1] = -x[n - 1] / (2.0 * dul[n - 1])
    return SpeedProfile(u=u, x=np.asarray(x), acc=np.asarray(acc))
