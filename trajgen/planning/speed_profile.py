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
from typing import NamedTuple

import numpy as np

#: |ω_u| below this fraction of its largest value counts as zero (no speed bound, no ü bound from ω)
TINY = 1e-12
#: the smallest |ω_u|, as a fraction of its median, that the speed bound believes (see velocity_limit_curve)
CRAWL = 0.1
#: a pass steps its last changes one interval at a time once no more than this many are left: a step of the
#: whole set at once costs about as much as that many single steps
FEW = 16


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

    max_angular_velocity: float
    max_angular_acceleration: float
    max_joint_velocity: np.ndarray | None = None
    max_joint_acceleration: np.ndarray | None = None


@dataclasses.dataclass(frozen=True)
class SpeedProfile:
    """x_j = u̇² at the grid points and the constant ü_j on each interval (bang-bang)."""

    u: np.ndarray
    x: np.ndarray
    acc: np.ndarray
    #: the passes' caps, controllable K and x as lists, for a next solve with other caps (see time_optimal_profile)
    passes: tuple | None = dataclasses.field(default=None, repr=False, compare=False)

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
    crawl = _crawl_terms(tool, bounds.max_angular_acceleration, len(rates.u))
    if rates.joint_u is None:
        return crawl
    joints = _joint_terms(rates, bounds.max_joint_acceleration)
    return (np.hstack([joints[0], crawl[0]]), np.hstack([joints[1], crawl[1]]), joints[2])


def velocity_limit_curve(rates: PathRates, bounds: Bounds, tool, linear) -> np.ndarray:
    """The largest x at each grid point where some ü satisfies every limit (speed, acceleration)."""
    w2, _, g2, big_r = tool
    # where the path almost stops in space (a sharp turn: ω_u → 0) u̇ would grow without bound and the grid
    # could not follow; the speed bound uses at least :data:`CRAWL` of the typical |ω_u|
    cap = bounds.max_angular_velocity**2 / np.maximum(w2, CRAWL**2 * np.median(w2))
    with np.errstate(over="ignore"):  # a vanishing g2 overflows to +inf: no bound there, as np.inf below
        cap = np.minimum(cap, np.where(g2 > 0, np.sqrt(big_r / np.where(g2 > 0, g2, 1.0)), np.inf))
    if rates.joint_u is not None:
        du = np.abs(rates.joint_u)
        with np.errstate(divide="ignore"):
            cap = np.minimum(cap, np.min((bounds.max_joint_velocity / du) ** 2, axis=1))
    cap = np.minimum(cap, linear[2])
    # the tool's and the linear ü intervals must overlap: lo − hi is convex in x and negative at 0,
    # so the admissible x form [0, x̄]: x̄ is the cap where they overlap there, else found by bisection, at
    # once on those grid points (each one's own numbers: the same bits as on the whole grid)
    lo, hi = _interval(cap, tool, linear)
    bad = np.flatnonzero(~(lo <= hi))
    if not len(bad):
        return cap
    tool, linear = tuple(a[bad] for a in tool), (linear[0][bad], linear[1][bad], None)
    lo_x, hi_x = np.zeros(len(bad)), cap[bad]
    for _ in range(60):
        mid = 0.5 * (lo_x + hi_x)
        lo, hi = _interval(mid, tool, linear)
        good = lo <= hi
        lo_x = np.where(good, mid, lo_x)
        hi_x = np.where(good, hi_x, mid)
    cap = cap.copy()
    cap[bad] = lo_x
    return cap


class Sweep(NamedTuple):
    """Per-interval constants of the backward and forward passes (:func:`_sweep_terms`) over the N intervals:
    the K-free bound ``static`` (N,); ``back``, the 7 + 2L arrays (N,) rising (1 or 0), m, m² + c² g², c², m² R,
    g², c² g² R of the tool bound, then h e and 1 − h r of each linear bound (K + h e) / (1 − h r); ``fore``, the
    5 + 2L arrays |ω_u|², β, g², R, 2Δu, then e and r of each linear bound e − r x. A linear bound that does
    not apply to an interval is (K + ∞) / 1 backward and ∞ − 0 x forward: it never binds. The passes step
    many intervals at once on these arrays, or their entries at those intervals (:func:`_brake`,
    :func:`_accelerate`), and a few one at a time on their numbers (:func:`_brake_one`,
    :func:`_accelerate_one`)."""

    static: np.ndarray
    back: tuple
    fore: tuple


class Constraints(NamedTuple):
    """The limits on the grid as the profile uses them: tool terms, linear terms, limit curve, and the
    per-interval constants of the two passes (:func:`_sweep_terms`)."""

    tool: tuple
    linear: tuple
    cap: np.ndarray
    sweep: Sweep


def constraints(rates: PathRates, bounds: Bounds) -> Constraints:
    """The limits on the grid as the profile uses them (see :class:`Constraints`)."""
    tool = _tool_terms(rates, bounds.max_angular_acceleration)
    linear = _linear_terms(rates, bounds, tool)
    cap = velocity_limit_curve(rates, bounds, tool, linear)
    return Constraints(tool, linear, cap, _sweep_terms(np.asarray(rates.u, float), tool, linear))


def _sweep_terms(u, tool, linear):
    """What the backward and forward passes need of each interval j, computed once for all calls with the same
    constraints.

    Backward, with h = 2Δu_j, c = h / |ω_u|², m = 1 − cβ: the tool bound (m K + √disc) / (m² + c² g²) with
    disc = c² (m² R − g² K² + c² g² R) where m > 0, else the K-free c √(R / (m² + c² g²)); each finite linear
    term (K + h e) / (1 − h r) where 1 − h r > 0, else the K-free h e / (h r − 1). The K-free ones are folded
    into one ``static`` bound. Forward: the linear upper bounds e − r x of the finite terms.
    """
    w2, beta, g2, big_r = (a[:-1] for a in tool)
    r, e = linear[0][:-1], linear[1][:-1]
    h2 = 2.0 * np.diff(u)
    c = h2 / w2
    m = 1.0 - c * beta
    qa = m * m + c * c * g2
    cc = c * c
    rising = m > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        static = np.where(rising, np.inf, c * np.sqrt(big_r / qa))
        slope = 1.0 - h2[:, None] * r
        he = h2[:, None] * e
        finite = np.isfinite(e)
        static = np.minimum(static, np.where(finite & (slope <= 0), he / -slope, np.inf).min(axis=1))
    applies = finite & (slope > 0)
    he, slope = np.where(applies, he, np.inf), np.where(applies, slope, 1.0)
    e, r = np.where(finite, e, np.inf), np.where(finite, r, 0.0)
    back = (rising.astype(float), m, qa, cc, m * m * big_r, g2, c * c * g2 * big_r, *_interleaved(he, slope))
    return Sweep(static, back, (w2, beta, g2, big_r, h2, *_interleaved(e, r)))


def _interleaved(a, b):
    """The columns a_0, b_0, a_1, b_1, … of two (N, L) arrays, each as a contiguous (N,) array."""
    return [np.ascontiguousarray(col) for col in np.stack([a, b], axis=2).reshape(len(a), -1).T]


def _brake(terms, k_next, best):
    """K_j from K_{j+1} on some intervals, their ``back`` terms ``terms`` and caps ``best``: the least of the
    cap and the K-dependent bounds, at least 0."""
    rising, m, qa, cc, mmr, g2, ccgr = terms[:7]
    with np.errstate(invalid="ignore", divide="ignore"):  # disc < 0 or m ≤ 0: no tool bound (masked below)
        disc = cc * (mmr - g2 * k_next * k_next + ccgr)
        t = (m * k_next + np.sqrt(disc)) / qa
    best = np.where((rising != 0) & (disc >= 0) & (t < best), t, best)
    for he, slope in zip(terms[7::2], terms[8::2], strict=True):
        t = (k_next + he) / slope
        best = np.where(t < best, t, best)
    return np.where(best < 0.0, 0.0, best)


def _accelerate(terms, xj, k_next):
    """x_{j+1} from x_j on some intervals, their ``fore`` terms ``terms``: the largest admissible ü, held
    within [0, K_{j+1}]."""
    w2, beta, g2, big_r, h2 = terms[:5]
    root = big_r - g2 * xj * xj
    hi = (-beta * xj + np.sqrt(np.where(root < 0.0, 0.0, root))) / w2
    for e, r in zip(terms[5::2], terms[6::2], strict=True):
        t = e - r * xj
        hi = np.where(t < hi, t, hi)
    a = (k_next - xj) / h2
    a = np.where(a < hi, a, hi)
    nxt = xj + h2 * a
    nxt = np.where(nxt < 0.0, 0.0, nxt)
    return np.where(k_next < nxt, k_next, nxt)


def _backward(capl, sweep, reuse=None):
    """The largest controllable x_j from rest at the end (see the module docstring), K_n = 0.

    K_j = F_j(K_{j+1}) has one solution, and any K with K_j = F_j(K_{j+1}) at every j is it. So the pass
    starts from a guess (cap; with ``reuse`` = ``(caps, K)`` of an earlier pass with the same sweep, that K)
    and applies F_j at once on every interval whose K_{j+1} changed in the step before (at first: all, or
    where the cap changed), until nothing changes. Each step moves a change one interval down, so the steps
    are as many as the longest stretch of braking, each on the intervals still changing; the last few
    changes are followed one interval at a time (:func:`_brake_down`). Every K_j is computed by the same
    operations from the same K_{j+1} as in a loop down the grid: the same bits."""
    n = len(capl) - 1
    if reuse is None:
        big_k = capl.copy()
        big_k[n] = 0.0
        new = _brake(sweep.back, big_k[1:], capl[:-1])  # every interval once, on the arrays as they are
        todo = np.flatnonzero(new != big_k[:-1])
        big_k[:-1] = new
        todo = todo[todo > 0] - 1
    else:
        big_k = reuse[1].copy()
        todo = np.flatnonzero(capl[:-1] != reuse[0][:-1])
    while len(todo) > FEW:
        new = _brake([a[todo] for a in sweep.back], big_k[todo + 1], capl[todo])
        moved = new != big_k[todo]
        big_k[todo] = new
        todo = todo[moved]
        todo = todo[todo > 0] - 1
    _brake_down(todo.tolist(), big_k, capl, sweep)
    return big_k


def _forward(big_k, sweep, reuse=None):
    """The largest admissible ü at every step, within the controllable set, from x_0 = 0.

    As :func:`_backward`, upwards: x_{j+1} depends only on x_j and K_{j+1}, so from a guess (K; with
    ``reuse`` = ``(K, x)`` of an earlier pass with the same sweep, that x) every interval whose x_j or
    K_{j+1} changed is stepped at once until nothing changes, the last few one at a time
    (:func:`_accelerate_up`): the same bits as a loop up the grid."""
    n = len(big_k) - 1
    if reuse is None:
        x = big_k.copy()
        x[0] = 0.0
        new = _accelerate(sweep.fore, x[:-1], big_k[1:])  # every interval once, on the arrays as they are
        todo = np.flatnonzero(new != x[1:]) + 1
        x[1:] = new
        todo = todo[todo < n]
    else:
        x = reuse[1].copy()
        todo = np.flatnonzero(big_k[1:] != reuse[0][1:])
    while len(todo) > FEW:
        new = _accelerate([a[todo] for a in sweep.fore], x[todo], big_k[todo + 1])
        moved = new != x[todo + 1]
        x[todo + 1] = new
        todo = todo[moved] + 1
        todo = todo[todo < n]
    _accelerate_up(todo.tolist(), x, big_k, sweep)
    return x


def _brake_down(todo, big_k, capl, sweep):
    """Step the intervals ``todo`` of :func:`_backward` one at a time, in place: down from the highest while
    K changes (taking up those of ``todo`` on the way), then from the next one below."""
    pending = sorted(set(todo))
    while pending:
        j = pending.pop()
        while j >= 0:
            if pending and pending[-1] == j:
                pending.pop()
            k = _brake_one([a.item(j) for a in sweep.back], big_k.item(j + 1), capl.item(j))
            moved = k != big_k.item(j)
            big_k[j] = k
            if not moved:
                break
            j -= 1


def _accelerate_up(todo, x, big_k, sweep):
    """Step the intervals ``todo`` of :func:`_forward` one at a time, in place: up from the lowest while x
    changes (taking up those of ``todo`` on the way), then from the next one above."""
    pending, n = sorted(set(todo), reverse=True), len(x) - 1
    while pending:
        j = pending.pop()
        while j < n:
            if pending and pending[-1] == j:
                pending.pop()
            nxt = _accelerate_one([a.item(j) for a in sweep.fore], x.item(j), big_k.item(j + 1))
            moved = nxt != x.item(j + 1)
            x[j + 1] = nxt
            if not moved:
                break
            j += 1


def _brake_one(terms, k_next, best):
    """:func:`_brake` of one interval (its ``back`` numbers and cap), in Python floats: the same operations."""
    rising, m, qa, cc, mmr, g2, ccgr, *linear = terms
    disc = cc * (mmr - g2 * k_next * k_next + ccgr)
    if rising and disc >= 0:
        t = (m * k_next + math.sqrt(disc)) / qa
        if t < best:
            best = t
    for he, slope in zip(linear[::2], linear[1::2], strict=True):
        t = (k_next + he) / slope
        if t < best:
            best = t
    return 0.0 if best < 0.0 else best


def _accelerate_one(terms, xj, k_next):
    """:func:`_accelerate` of one interval (its ``fore`` numbers), in Python floats: the same operations."""
    w2, beta, g2, big_r, h2, *linear = terms
    root = big_r - g2 * xj * xj
    hi = (-beta * xj + math.sqrt(0.0 if root < 0.0 else root)) / w2
    for e, r in zip(linear[::2], linear[1::2], strict=True):
        t = e - r * xj
        if t < hi:
            hi = t
    a = (k_next - xj) / h2
    if not a < hi:
        a = hi
    nxt = xj + h2 * a
    if nxt < 0.0:
        nxt = 0.0
    return k_next if k_next < nxt else nxt


def time_optimal_profile(rates: PathRates, bounds: Bounds, extra_cap=None, prepared=None,
                         previous: SpeedProfile | None = None) -> SpeedProfile:
    """The bang-bang profile from rest to rest (see the module docstring), x ≤ the limit curve everywhere
    and ≤ ``extra_cap`` (N+1,) if given; ``prepared`` is :func:`constraints` of the same rates and bounds.
    ``previous``, a profile from the same ``prepared``, lets the passes recompute only what a change of
    ``extra_cap`` reaches (same result)."""
    u = np.asarray(rates.u, float)
    prepared = prepared if prepared is not None else constraints(rates, bounds)
    cap = prepared.cap if extra_cap is None else np.minimum(prepared.cap, extra_cap)
    capl = np.concatenate([np.minimum(cap[:-1], prepared.sweep.static), cap[-1:]])
    reuse = previous is not None and previous.passes is not None
    big_k = _backward(capl, prepared.sweep, previous.passes[:2] if reuse else None)
    xl = _forward(big_k, prepared.sweep, previous.passes[1:] if reuse else None)
    x = xl.copy()
    x[-1] = 0.0
    h2 = 2.0 * np.diff(u)
    acc = (x[1:] - x[:-1]) / h2
    acc[-1] = -x[-2] / h2[-1]
    return SpeedProfile(u=u, x=x, acc=acc, passes=(capl, big_k, xl))
