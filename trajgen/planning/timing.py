r"""Timing from limits: a C² time law along the geometric path, close to the time-optimal one.

Limits are data (:class:`Limits`): the world-frame angular speed |ω| ≤ ω_max, acceleration |α| ≤ α_max and,
optionally, jerk |dα/dt| ≤ j_max; with a wrist each joint's speed, acceleration and (if set) jerk.

The duration must be a function of the path, not of rounding: the same move from any frame, or with its
input moved by one ulp, takes the same time. So nothing below picks between alternatives by comparing
numbers that rounding can reorder with a jump in the result: every candidate is continuous in the input,
and the result is their minimum, which is continuous too.

Method:

0. **The jerk limit.** Without one, the control rate implies j = 0.09 α_max · rate (joints alike), so that
   α changes by at most :data:`ALPHA_STEP` of its limit between two samples (:func:`control_rate_limits`);
   every law below is jerk-limited. A single step without a wrist is the closed-form double-S along its
   geodesic (:mod:`trajgen.planning.geodesic_move`); everything else comes here.
1. **The path.** Points are added, evenly in angle, on the C² spline through the waypoints so that no step
   exceeds :data:`MAX_STEP` (:func:`densify`); the geometric C² curve γ(u) is the spherical quintic spline
   through all of them with chord-length knots u (radians on S³) and free ends (γ′ ≠ 0 there). Its parameter
   is then nearly proportional to the rotation angle.
2. **The optimal speed profile** u̇*(u) under the limits, on a grid of :data:`GRID` points per segment
   (:func:`trajgen.planning.speed_profile.time_optimal_profile`): bang-bang, as toppra's.
3. **A C² law** u(t): the bang-bang law averaged over a window of τ seconds
   (:class:`trajgen.planning.time_law.TimeLaw`), piecewise cubic in t, exactly C², rest to rest, its jerk
   (max ü* − min ü*)/τ. Along a geodesic the profile is a trapezoid and its τ-average is a double-S, the
   jerk-limited optimum, when the trapezoid's peaks are the double-S's v′, a′ and τ = a′/j: the three
   moving averages of Biagiotti & Melchiorri (lengths Φ/v′, v′/a′, a′/j), the profile applying the first
   two. The candidates (:func:`_targets`): the full limits, and the double-S peaks for the path's total
   angle with the cruise kept a little longer than τ (else the window would see acceleration and braking at
   once, twice the jerk), each with the windows :data:`WINDOWS` × its jerk time a′/j (joints: the largest
   θ̈_max / θ⃛_max); longer windows serve paths whose profile switches straight from accelerating to
   braking. Grid points are added where these profiles switch on a geodesic (:func:`_with_switches`), so
   that their cruise has its exact length.
4. **Lowered where the average breaks a limit.** An average mixes speeds from both sides of a dip of the
   limit curve; where the law exceeds a limit by ρ_k at a check time (both sides of every joint of its cubic
   pieces, and between: :data:`CHECK_FRACTIONS`) the profile is lowered on the stretch of path the window
   covered, by a factor tapering continuously to 1 beyond it (:func:`_lowering`), and solved again
   (:data:`LOCAL` rounds). Each round is a feasible law once slowed by its own ratio

   .. math::  ρ = \max_t \max\Bigl(\frac{|ω|}{ω_{max}}, \sqrt{\frac{|α|}{α_{max}}},
              \sqrt[3]{\frac{|\dot α|}{j_{max}}}, \text{and the joints alike}\Bigr)

   (slowing the whole law, t ↦ ρ t, makes it just touch its limits): the fastest round of the fastest
   candidate is the result. :func:`trajgen.planning.planner.plan` re-checks it on the control-rate samples.

The duration is reported against the trapezoid bound and, with a jerk limit, the double-S bound for the
waypoints' total rotation angle (:mod:`trajgen.planning.double_s`), and against the bang-bang profile's own
time on the same path (``time_optimal``), the floor that no C² law reaches.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat
from trajgen.geometry import sphere
from trajgen.io.validation import is_real, shown
from trajgen.planning.double_s import double_s, trapezoid_duration
from trajgen.planning.retimed import RetimedSpline
from trajgen.planning.speed_profile import Bounds, PathRates, constraints, time_optimal_profile
from trajgen.planning.time_law import TimeLaw

#: grid points per path segment for the speed profile, and at least this many on the whole path
GRID = 6
MIN_GRID = 240
#: longest step between path points (rad of rotation), see :func:`densify`
MAX_STEP = np.radians(10.0)
#: relative change of the path rates across a grid interval that calls for a finer grid, and how often
ROUGH = 0.3
REFINE = 6
#: relative excess of a limit at an interval's right end that calls for a finer grid
ROUGH_LIMIT = 0.1
#: the candidate windows τ as factors of the targets' jerk time: 1 is the double-S's own; longer ones serve
#: paths whose profile switches straight from accelerating to braking (a jump of 2a in ü*)
WINDOWS = (1.0, 1.26, 1.59, 2.0)
#: the double-S target's cruise is kept this share longer than the window (see :func:`_targets`)
CRUISE_MARGIN = 0.01
#: rounds of lowering the profile where its average breaks a limit
LOCAL = 8
#: the profile x is lowered by ρ^-LOWER_POWER where the averaged law exceeds a limit by ρ
LOWER_POWER = 1.0
#: (check time, grid point) pairs taken at a time by :func:`_lowering`
PAIRS = 1 << 18
#: without a jerk limit, α may change by at most this share of its limit between two control samples
ALPHA_STEP = 0.1
#: the implied jerk limit keeps this share of that step (jerk peaks between samples are not sampled)
ALPHA_STEP_MARGIN = 0.9
#: the control rate assumed by :func:`time_path` when no jerk limit and no rate are given (Hz)
DEFAULT_RATE_HZ = 1000.0


#: the units of each limit, for messages
LIMIT_UNITS = {"max_angular_velocity": "(rad/s)", "max_angular_acceleration": "(rad/s²)",
               "max_angular_jerk": "(rad/s³)"}
#: the limits that can be timed in float64: time scales like 1/ω, 1/√α and 1/∛j, and slowing a law by k divides
#: the jerk by k³, so a limit L is used up to its cube and that of 1/L: both must be normal float64 numbers
#: (L³ ≥ the smallest normal, 2.2e-308; (1/L)³ likewise), else they over- or underflow to inf or 0
LIMIT_RANGE = (float(np.finfo(float).tiny) ** (1 / 3), float(np.finfo(float).tiny) ** (-1 / 3))


def positive_number(value, name, unit):
    """``value`` as a positive finite float, or an InputError naming it (numpy scalars accepted, bools not)."""
    if not is_real(value) or not np.isfinite(float(value)) or float(value) <= 0:
        raise InputError(f"{name} must be a positive number {unit}, got {shown(value)}")
    return float(value)


@dataclasses.dataclass(frozen=True)
class Limits:
    """Kinematic limits of a timed orientation trajectory (rad/s, rad/s², rad/s³; jerk None = unlimited),
    each within ``LIMIT_RANGE``."""

    max_angular_velocity: float
    max_angular_acceleration: float
    max_angular_jerk: float | None = None

    def __post_init__(self):
        lo, hi = LIMIT_RANGE
        for name, unit in LIMIT_UNITS.items():
            value = getattr(self, name)
            if name == "max_angular_jerk" and value is None:
                continue
            if not lo <= positive_number(value, name, unit) <= hi:
                raise InputError(f"{name} = {value:g} {unit} cannot be timed in float64 (its cube over- or "
                                 f"underflows): give a limit from {lo:.3g} to {hi:.3g}")


def trapezoid_lower_bound(total_angle, limits: Limits) -> float:
    """Duration of the fastest rest-to-rest motion through ``total_angle`` rad under |ω|, |α| limits."""
    return trapezoid_duration(total_angle, limits.max_angular_velocity, limits.max_angular_acceleration)


def lower_bound(total_angle, limits: Limits) -> float:
    """The double-S bound with a jerk limit, else the trapezoid bound."""
    if limits.max_angular_jerk is None:
        return trapezoid_lower_bound(total_angle, limits)
    return double_s(total_angle, limits.max_angular_velocity, limits.max_angular_acceleration,
                    limits.max_angular_jerk).duration


# ------------------------------------------------------------------------------------------ rates on samples
def peak_rates(spline, t, wrist=None, chunk=1 << 16, each=None) -> dict:
    """The largest of each of :func:`sample_rates` over the times ``t`` (shapes (1,) and (1, 3)), computed
    ``chunk`` samples at a time so that memory stays bounded however long the motion (the joint path stays
    on one branch from chunk to chunk). ``each(t_chunk, rates)``, when given, sees every chunk's rates."""
    out, previous = {}, None
    for lo in range(0, len(t), chunk):
        rates = sample_rates(spline, t[lo:lo + chunk], wrist, previous=previous, keep_joints=True)
        previous = rates.pop("joints", None)
        if each is not None:
            each(t[lo:lo + chunk], rates)
        for name, r in rates.items():
            m = r.max(axis=0, keepdims=True)
            out[name] = m if name not in out else np.maximum(out[name], m)
    return out


def sample_rates(spline, t, wrist=None, order=3, previous=None, keep_joints=False) -> dict:
    """|ω|, |α|, |dα/dt| (N,) and with a wrist |θ̇|, |θ̈|, |θ⃛| (N, 3) at times t (order 2: no jerks).

    The joint path starts nearest ``previous`` (default: the wrist's home); with ``keep_joints`` the result
    also holds ``"joints"``, the last joint angles, for a next call to continue on the same branch."""
    res = spline.derivatives(t, order)
    q = res[0]
    omega, alpha = quat.angular_velocity(q, res[1]), quat.angular_acceleration(q, res[2])
    out = {"angular_velocity": _row_norms(omega), "angular_acceleration": _row_norms(alpha)}
    jerk = quat.angular_jerk(q, res[1], res[2], res[3]) if order >= 3 else None
    if jerk is not None:
        out["angular_jerk"] = _row_norms(jerk)
    if wrist is not None:
        from trajgen.robot.kinematics import inverse_kinematics, joint_rates

        joints = inverse_kinematics(wrist, q, previous)
        rates = joint_rates(wrist, joints, omega, alpha, jerk)
        for name, r in zip(("joint_velocity", "joint_acceleration", "joint_jerk"), rates, strict=False):
            out[name] = np.abs(r)
        if keep_joints:
            out["joints"] = joints[-1]
    return out


def trajectory_peaks(traj) -> dict:
    """The maxima of :func:`sample_rates` read off a sampled :class:`~trajgen.samples.trajectory.Trajectory` (its ω,
    α, jerk and, when it has them, joint rates), shaped as :func:`peak_rates` gives them: the same numbers
    with no second evaluation of the spline (and no per-sample norms: the largest squared norm is taken)."""
    out = {name: np.sqrt([_largest_square_norm(v)]) for name, v in
           (("angular_velocity", traj.omega), ("angular_acceleration", traj.alpha), ("angular_jerk", traj.jerk))
           if v is not None}
    for name, v in (("joint_velocity", traj.joint_velocity), ("joint_acceleration", traj.joint_acceleration),
                    ("joint_jerk", traj.joint_jerk)):
        if v is not None:
            out[name] = np.maximum(v.max(axis=0), -v.min(axis=0))[None]
    return out


def _row_norms(v) -> np.ndarray:
    """|v_i| of (N, 3) rows, √((x² + y²) + z²) a column at a time (no (N, 3) temporary of squares)."""
    x, y, z = v.T
    s = x * x
    s += y * y
    s += z * z
    return np.sqrt(s, out=s)


def _largest_square_norm(v, chunk=1 << 16) -> float:
    """max_i |v_i|² of (N, 3) rows, a cache-sized chunk of columns at a time."""
    largest = 0.0
    for lo in range(0, len(v), chunk):
        x, y, z = v[lo:lo + chunk].T
        s = x * x
        s += y * y
        s += z * z
        largest = np.maximum(largest, s.max())  # a NaN stays a NaN (Python's max would drop it)
    return float(largest)


def peaks(rates: dict) -> dict:
    """The info keys ``peak_angular_velocity`` … ``peak_joint_jerk`` (joints per joint, lists)."""
    out = {}
    for name, r in rates.items():
        m = r.max(axis=0)
        out[f"peak_{name}"] = m.tolist() if np.ndim(m) else float(m)
    return out


#: the root a slow-down by k divides a rate of each power by (k, k², k³): the functions, not r ** (1/3),
#: which numpy computes by pow(), several times slower
_ROOTS = {1: lambda r: r, 2: np.sqrt, 3: np.cbrt}


def limit_ratio(rates: dict, limits: Limits | None, wrist=None) -> np.ndarray:
    """Per sample, the factor by which the motion must be slowed to touch its limits (see the module docstring)."""
    ratio = np.zeros(len(rates["angular_velocity"]))
    for name, limit, power in _limit_pairs(rates, limits, wrist):
        r = rates[name] / np.asarray(limit, float)
        if r.ndim > 1:
            r = r.max(axis=1)
        ratio = np.maximum(ratio, _ROOTS[power](r))
    return ratio


def _sampled_ratio(spline, t, limits: Limits | None, wrist=None, chunk=1 << 16) -> np.ndarray:
    """:func:`limit_ratio` of the rates at the times ``t``, ``chunk`` samples at a time: the rates of a few
    million samples are several (N, 4) arrays each, slower to fill than to compute, and the ratio is all that
    is kept (the joint path stays on one branch from chunk to chunk, as in :func:`peak_rates`)."""
    out, previous = np.empty(len(t)), None
    for lo in range(0, len(t), chunk):
        rates = sample_rates(spline, t[lo:lo + chunk], wrist, previous=previous, keep_joints=True)
        previous = rates.pop("joints", None)
        out[lo:lo + chunk] = limit_ratio(rates, limits, wrist)
    return out


def beyond_limits(rates: dict, limits: Limits | None, wrist=None) -> np.ndarray:
    """Per sample, whether any rate exceeds its limit, compared directly: :func:`limit_ratio`'s root rounds a
    rate one ulp over its limit to a ratio of exactly 1."""
    beyond = np.zeros(len(rates["angular_velocity"]), dtype=bool)
    for name, limit, _ in _limit_pairs(rates, limits, wrist):
        over = rates[name] > np.asarray(limit, float)
        beyond |= over.any(axis=1) if over.ndim > 1 else over
    return beyond


def _limit_pairs(rates, limits, wrist):
    """(rate name, limit, power: how the rate scales with a slow-down) of the limits set and sampled."""
    pairs = []
    if limits is not None:
        pairs += [("angular_velocity", limits.max_angular_velocity, 1),
                  ("angular_acceleration", limits.max_angular_acceleration, 2),
                  ("angular_jerk", limits.max_angular_jerk, 3)]
    if wrist is not None:
        pairs += [("joint_velocity", wrist.max_joint_velocity, 1),
                  ("joint_acceleration", wrist.max_joint_acceleration, 2),
                  ("joint_jerk", getattr(wrist, "max_joint_jerk", None), 3)]
    return [(name, limit, power) for name, limit, power in pairs if limit is not None and name in rates]


def violations(rates: dict, given: dict, wrist=None) -> dict:
    """{limit name: {"peak", "limit"}} for every limit the samples exceed (relative slack 1e-9).

    ``given`` maps the tool limits' names (``max_angular_velocity`` …) to their values or None (unchecked).
    """
    out = {}
    pairs = [(key, key.removeprefix("max_"), given.get(key)) for key in
             ("max_angular_velocity", "max_angular_acceleration", "max_angular_jerk")]
    if wrist is not None:
        pairs += [(f"max_{name}", name, getattr(wrist, f"max_{name}", None))
                  for name in ("joint_velocity", "joint_acceleration", "joint_jerk")]
    for key, name, limit in pairs:
        if limit is None or name not in rates:
            continue
        peak = rates[name].max(axis=0)
        if np.any(peak > np.asarray(limit) * (1 + 1e-9)):
            out[key] = {"peak": np.asarray(peak).tolist(), "limit": np.asarray(limit, float).tolist()}
    return out


# ------------------------------------------------------------------------------------------ the path
def geometric_path(points, method="hermite5"):
    """The C² path through ``points`` with chord-length knots and free ends (γ′ ≠ 0 at both ends).

    The ambient spline's own end derivatives (not-a-knot quintic; below six points the natural cubic) are
    given as boundary data, so the curve is the free interpolant and never stops along the way.
    """
    from scipy.interpolate import make_interp_spline

    from trajgen.splines.hermite_spline import spherical_spline

    z = np.asarray(points, float)
    u = np.concatenate([[0.0], np.cumsum(sphere.distance(z[:-1], z[1:]))])  # the spline's own untimed knots
    degree, bc = (5, None) if len(z) >= 6 else (3, "natural")
    ambient = make_interp_spline(u, z, k=degree, bc_type=bc)
    ends = u[[0, -1]]
    pd, pdd = ambient(ends, 1), ambient(ends, 2)
    v = sphere.project_tangent(z[[0, -1]], pd)
    a = sphere.project_tangent(z[[0, -1]], pdd) - 2.0 * sphere.dot(z[[0, -1]], pd)[:, None] * v
    return spherical_spline(z, None, velocity=(v[0], v[1]), acceleration=(a[0], a[1]), method=method), u


def densify(q, max_step=MAX_STEP, per_segment=64):
    """Points on the C² spline through ``q`` so that no step is longer than ``max_step``, evenly spaced in
    rotation angle between consecutive waypoints.

    The source curve is the spline with chord-length knots resting at its end knots (the interior follows the
    data as the free spline would; free ends of a not-a-knot spline on few uneven points overshoot). Spacing
    by angle (arc length, integrated on ``per_segment`` points per segment and inverted by interpolation),
    not by the spline's parameter, keeps the chords of the new points even, so the chord-length spline
    through them follows the same curve, and its parameter u is nearly proportional to the rotation angle:
    along a geodesic the averaged law is then the double-S of the angle. Returns the points and the indices
    of the original waypoints among them.
    """
    from trajgen.splines.hermite_spline import spherical_spline

    q = np.asarray(q, float)
    angles = quat.rotation_angle(q[:-1], q[1:])
    pieces = np.maximum(1, np.ceil(angles / max_step - 1e-9).astype(int))
    original = np.concatenate([[0], np.cumsum(pieces)])
    if np.all(pieces == 1):
        return q, original
    source = spherical_spline(q, None)
    knots = np.concatenate([[0.0], np.cumsum(sphere.distance(q[:-1], q[1:]))])
    frac = np.linspace(0.0, 1.0, per_segment + 1)
    u = np.concatenate([knots[:-1, None] + np.diff(knots)[:, None] * frac[None, :-1], knots[-1:, None]], axis=None)
    x, xd = source.derivatives(u, 1)
    speed = np.linalg.norm(quat.angular_velocity(x, xd), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(u))])
    at_knots = arc[::per_segment]
    seg = np.repeat(np.arange(len(pieces)), pieces)
    within = np.concatenate([np.arange(k) / k for k in pieces])
    targets = at_knots[seg] + within * np.diff(at_knots)[seg]
    dense = np.vstack([source.evaluate(np.interp(targets, arc, u)), q[-1:]])
    dense[original] = q  # the waypoints themselves, exactly
    return dense, original


def path_rates(path, u, wrist=None) -> PathRates:
    """ω_u, α_u (and the joints' θ_u, θ_uu) of the path on the grid u."""
    q, g1, g2 = path.derivatives(u, 2)
    omega_u, alpha_u = quat.angular_velocity(q, g1), quat.angular_acceleration(q, g2)
    if wrist is None:
        return PathRates(u, omega_u, alpha_u)
    from trajgen.robot.kinematics import inverse_kinematics, joint_rates

    ju, juu = joint_rates(wrist, inverse_kinematics(wrist, q), omega_u, alpha_u)
    return PathRates(u, omega_u, alpha_u, ju, juu)


def _grid(knots, per_segment):
    frac = np.linspace(0.0, 1.0, per_segment, endpoint=False)
    inner = (knots[:-1, None] + np.diff(knots)[:, None] * frac[None, :]).ravel()
    return np.concatenate([inner, knots[-1:]])


def _rough(rates: PathRates) -> np.ndarray:
    """Grid intervals across which ω_u or α_u change by more than :data:`ROUGH` of their size."""
    w, a = rates.omega_u, rates.alpha_u
    wn = np.linalg.norm(w, axis=1)
    dw = np.linalg.norm(np.diff(w, axis=0), axis=1)
    da = np.linalg.norm(np.diff(a, axis=0), axis=1)
    size_a = np.maximum(np.linalg.norm(a, axis=1), wn * wn)
    return (dw > ROUGH * np.minimum(wn[:-1], wn[1:])) | (da > ROUGH * np.maximum(size_a[:-1], size_a[1:]))


def _right_end_excess(rates: PathRates, profile, bounds: Bounds) -> np.ndarray:
    """Intervals whose ü breaks the acceleration limits at their right end (the profile imposes them at the
    left end), by more than :data:`ROUGH_LIMIT`."""
    x, acc = profile.x[1:, None], profile.acc[:, None]
    tool = np.linalg.norm(rates.alpha_u[1:] * x + rates.omega_u[1:] * acc, axis=1) / bounds.max_angular_acceleration
    if rates.joint_u is not None:
        joint = np.abs(rates.joint_uu[1:] * x + rates.joint_u[1:] * acc) / bounds.max_joint_acceleration
        tool = np.maximum(tool, joint.max(axis=1))
    return tool > 1 + ROUGH_LIMIT


def refined_profile(path, knots, bounds: Bounds, wrist=None):
    """Path rates and the optimal profile on :data:`GRID` points per segment (:data:`MIN_GRID` in all), halving intervals where the path
    rates change fast or where the profile breaks a limit at an interval's right end (sharp turns, where the
    path slows almost to a stop), at most :data:`REFINE` times."""
    u = _grid(knots, max(GRID, -(-MIN_GRID // (len(knots) - 1))))
    rates = path_rates(path, u, wrist)
    for _ in range(REFINE):
        rough = np.flatnonzero(_rough(rates))
        if not len(rough):
            break
        u = np.union1d(u, 0.5 * (u[rough] + u[rough + 1]))
        rates = path_rates(path, u, wrist)
    profile = time_optimal_profile(rates, bounds)
    for _ in range(REFINE):
        bad = np.flatnonzero(_right_end_excess(rates, profile, bounds))
        if not len(bad):
            break
        u = np.union1d(u, 0.5 * (u[bad] + u[bad + 1]))
        rates = path_rates(path, u, wrist)
        profile = time_optimal_profile(rates, bounds)
    return rates, profile


# ------------------------------------------------------------------------------------------ the search
def _bounds(limits: Limits, wrist, sv, sa) -> Bounds:
    jv = None if wrist is None else np.asarray(wrist.max_joint_velocity, float) * sv
    ja = None if wrist is None else np.asarray(wrist.max_joint_acceleration, float) * sa
    return Bounds(limits.max_angular_velocity * sv, limits.max_angular_acceleration * sa, jv, ja)


def _window_guess(limits: Limits, wrist, sa) -> float:
    """τ for the jerk limits: the double-S jerk time of the tool; the joints' ramp time a_k / j_k."""
    tau = 0.0
    if limits.max_angular_jerk is not None:
        tau = limits.max_angular_acceleration * sa / limits.max_angular_jerk
    if wrist is not None and getattr(wrist, "max_joint_jerk", None) is not None:
        tau = max(tau, float(np.max(np.asarray(wrist.max_joint_acceleration, float) * sa / wrist.max_joint_jerk)))
    return tau


def control_rate_limits(limits: Limits, wrist, rate):
    r"""The limits and wrist with the jerk limits that the control rate implies where none is given.

    A C² law without a jerk limit may still ramp its acceleration in a few microseconds: bang-bang at the
    servo. Between two samples h = 1/rate apart, |α(t + h) − α(t)| ≤ h max|dα/dt|, so the jerk limit

    .. math::  j = \text{ALPHA\_STEP\_MARGIN} · \text{ALPHA\_STEP} · α_{max} · \text{rate}

    keeps every sampled step of α within :data:`ALPHA_STEP` of its limit (the margin covers jerk peaks that
    fall between samples); the joints likewise with θ̈_max. Returns ``(limits, wrist, implied)``, ``implied``
    naming the jerk limits added (empty when all were given).
    """
    share = ALPHA_STEP_MARGIN * ALPHA_STEP * float(rate)
    implied = {}
    if limits.max_angular_jerk is None:
        implied["max_angular_jerk"] = share * limits.max_angular_acceleration
        limits = dataclasses.replace(limits, max_angular_jerk=implied["max_angular_jerk"])
    if wrist is not None and getattr(wrist, "max_joint_jerk", None) is None:
        jerk = share * np.asarray(wrist.max_joint_acceleration, float)
        implied["max_joint_jerk"] = jerk.tolist()
        wrist = dataclasses.replace(wrist, max_joint_jerk=jerk)
    return limits, wrist, implied


def _targets(total, limits: Limits, wrist):
    r"""The speed profiles to average: ``(bounds, window, switches)`` with the window τ (before the factors
    :data:`WINDOWS`) and the angles along the path where the bang-bang law switches on a geodesic.

    Two targets: the full limits, and the double-S optimum's peaks v′, a′ for the path's total angle Φ (exact
    along a geodesic, τ = a′/j). The double-S trapezoid cruises for Φ/v′ − v′/a′, which is exactly τ when the
    move never reaches v_max (and nearly so just beyond): the averaging window would then see the
    acceleration and the braking at once for a sliver of time, with twice the jerk. So v′ is lowered to keep
    the cruise at least (1 + :data:`CRUISE_MARGIN`) τ: v′ ≤ the positive root of v²/a′ + (1 + m) τ v = Φ, at a
    cost of about m τ²/T² of the duration. Every quantity is continuous in Φ and the limits (the double-S
    peaks are continuous across its cases), so the candidates are too."""
    v, a = limits.max_angular_velocity, limits.max_angular_acceleration
    full = _bounds(limits, wrist, 1.0, 1.0)
    ramp = min(v * v / (2.0 * a), total / 2.0)
    out = [(full, _window_guess(limits, wrist, 1.0), (ramp, total - ramp))]
    ds = double_s(total, v, a, limits.max_angular_jerk)
    sa = ds.peak_acceleration / a
    tau = _window_guess(limits, wrist, sa)
    aa, reach = ds.peak_acceleration, (1.0 + CRUISE_MARGIN) * tau
    sv = min(ds.peak_velocity, 0.5 * aa * (math.sqrt(reach * reach + 4.0 * total / aa) - reach)) / v
    if sv < 1 or sa < 1:  # else the same bounds again: the same laws
        ramp = (sv * v) ** 2 / (2.0 * aa)
        out.append((_bounds(limits, wrist, sv, sa), tau, (ramp, total - ramp)))
    return out


def _with_switches(path, rates: PathRates, angles, wrist=None) -> PathRates:
    """The grid with points added where the path's angle (∫|ω_u| du) reaches ``angles``: a bang-bang law
    that switches there (as on a geodesic) then switches at a grid point, and its cruise has its exact
    length. Points within 1e-9 of the path's length from a grid point are not added (they would make an
    empty interval); the rest move continuously with the path."""
    u = rates.u
    arc = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(u) * (np.linalg.norm(rates.omega_u[1:], axis=1)
                                                             + np.linalg.norm(rates.omega_u[:-1], axis=1)))])
    new = np.interp(np.clip(angles, 0.0, arc[-1]), arc, u)
    gap = np.min(np.abs(new[:, None] - u[None, :]), axis=1)
    new = np.unique(new[gap > 1e-9 * (u[-1] - u[0])])
    if not len(new):
        return rates
    grid = np.union1d(u, new)
    return path_rates(path, grid, wrist)


def _lowering(u, lo, hi, ratio):
    """Per grid point, the factor min_k (1 − w_k (1 − ρ_k^-p)), p = :data:`LOWER_POWER`, over the check times k
    that exceed their limits (ρ_k > 1); w_k = 1 on the stretch [lo_k, hi_k] of path that time's window
    averaged, tapering linearly to 0 over half the stretch's length beyond it. A continuous function of the
    check times' rates and stretches, so the law does not jump when one crosses its limit or a stretch end
    crosses a grid point.

    As 1 − x rounds monotonically, the factor is 1 − D with D = max_k w_k g_k, g_k = 1 − ρ_k^-p, each product
    as rounded. On its own stretch a check time's product is g_k itself (w = 1 exactly): those maxima are
    painted at once (:func:`_largest_over_ranges`). A taper's products are below g_k, so a taper can deepen D
    only where g_k exceeds the stretches' D: the tapers with g_k at most the least of it over their grid
    points (:func:`_least_over_ranges`) are left out, the others' products are taken point by point. The
    products are the same floating-point operations whichever is left out: the same bits as taking them all.
    """
    keep = ratio > 1.0
    lo, hi, gain = lo[keep], hi[keep], 1.0 - ratio[keep] ** -LOWER_POWER
    taper = np.maximum(0.5 * (hi - lo), 1e-12 * (u[-1] - u[0]))
    # the grid points of each check time: [first, start) tapers up, [start, stop) its stretch, [stop, last) down
    first, last = np.searchsorted(u, lo - taper, side="right"), np.searchsorted(u, hi + taper, side="left")
    start, stop = np.searchsorted(u, lo, side="left"), np.searchsorted(u, hi, side="right")
    depth = _largest_over_ranges(len(u), start, stop, gain)
    a, b = np.concatenate([first, stop]), np.concatenate([start, last])
    owner = np.tile(np.arange(len(lo)), 2)
    live = b > a
    a, b, owner = a[live], b[live], owner[live]
    live = gain[owner] > _least_over_ranges(depth, a, b)
    a, b, owner = a[live], b[live], owner[live]
    # the tapers' (check time, grid point) pairs, a few hundred thousand at a time: millions of them at once
    # are slower to lay out in memory than to compute
    ends = np.cumsum(b - a)
    cuts = np.searchsorted(ends, np.arange(PAIRS, ends[-1] if len(ends) else 0, PAIRS)).tolist()
    for s in map(slice, [0, *cuts], [*cuts, len(a)]):
        count = b[s] - a[s]
        idx = np.arange(count.sum()) + np.repeat(a[s] - (np.cumsum(count) - count), count)
        k = np.repeat(owner[s], count)
        near = u[idx]
        w = np.clip(1.0 - np.maximum(np.maximum(lo[k] - near, near - hi[k]), 0.0) / taper[k], 0.0, 1.0)
        np.maximum.at(depth, idx, w * gain[k])
    return 1.0 - depth


def _levels(length):
    """⌊log₂ length⌋ of positive integer lengths."""
    return np.frexp(length)[1] - 1


def _largest_over_ranges(n, start, stop, value):
    """Per index 0 … n−1, the largest ``value`` of the ranges [start_k, stop_k) that hold it (0 where none).

    Each range is the union of two blocks of 2^L indices, L = ⌊log₂ length⌋, one at each end; a block's value
    is then handed down to the two halves of 2^(L−1) below it, level by level: O(n log(longest) + ranges)."""
    some = stop > start
    start, stop, value = start[some], stop[some], value[some]
    if not len(start):
        return np.zeros(n)
    level = _levels(stop - start)
    blocks = np.zeros((level.max() + 1, n))
    flat = blocks.reshape(-1)  # flat indices: ufunc.at on one axis is the fast one
    np.maximum.at(flat, level * n + start, value)
    np.maximum.at(flat, level * n + stop - (1 << level), value)
    for k in range(len(blocks) - 1, 0, -1):
        half = 1 << (k - 1)
        np.maximum(blocks[k - 1], blocks[k], out=blocks[k - 1])
        np.maximum(blocks[k - 1, half:], blocks[k, :n - half], out=blocks[k - 1, half:])
    return blocks[0]


def _least_over_ranges(values, start, stop):
    """min(values[start_k:stop_k]) of non-empty ranges: the two blocks of 2^L, L = ⌊log₂ length⌋, at each end
    of a range cover it, and the minima of all blocks of 2^L are a table built level by level."""
    if not len(start):
        return np.zeros(0)
    level, n = _levels(stop - start), len(values)
    table = np.empty((level.max() + 1, n))
    table[0] = values
    for k in range(1, len(table)):
        half = 1 << (k - 1)
        table[k] = table[k - 1]  # blocks running past the end: never read
        np.minimum(table[k - 1, :-half], table[k - 1, half:], out=table[k, :-half])
    flat = table.reshape(-1)
    return np.minimum(flat[level * n + start], flat[level * n + stop - (1 << level)])


#: where a law's limits are checked: these fractions of every interval between its breakpoints (the law's
#: jerk jumps at each, so both one-sided limits; the path's own rates vary inside)
CHECK_FRACTIONS = (1e-9, 0.5, 1.0 - 1e-9)


def _check_times(law: TimeLaw) -> np.ndarray:
    """Times at which :func:`time_path` checks a law: near both sides of every breakpoint and between them."""
    b = law.breakpoints()
    return (b[:-1, None] + np.diff(b)[:, None] * np.asarray(CHECK_FRACTIONS)[None, :]).ravel()


def time_path(points, limits: Limits, *, wrist=None, method="hermite5", extra_u=None):
    """The retimed motion through ``points`` (aligned, already densified), rest to rest, within ``limits``.

    ``limits`` (and the wrist) must carry their jerk limits: :func:`control_rate_limits` supplies them where
    none were given. The duration is the least of the candidate laws of :func:`_targets` × :data:`WINDOWS`,
    a fixed set each continuous in the path, so it is continuous in the input too. Returns
    ``(RetimedSpline, info)``; the spline's ``knots`` are the times of ``points``. ``extra_u``: as for
    :func:`time_geometric`.
    """
    if limits.max_angular_jerk is None:
        limits, wrist, _ = control_rate_limits(limits, wrist, DEFAULT_RATE_HZ)
    exact, point_u = geometric_path(points, method)
    return time_geometric(exact, point_u, limits, wrist=wrist, extra_u=extra_u)


def time_geometric(exact, point_u, limits: Limits, *, wrist=None, extra_u=None):
    """The retimed motion along any C² path γ(u) (``derivatives(u, order)``, u over ``point_u``, the knots
    the grid starts from), rest to rest, within ``limits``, which carry their jerk limits (as for
    :func:`time_path`). Returns ``(RetimedSpline, info)``.

    ``extra_u`` are points of the path (values of u) checked in every round besides the law's own check
    times, at the times each law passes them: where the samples of an earlier plan of this path went over a
    limit between those check times, so that the search lowers the law there rather than the whole law
    being slowed afterwards."""
    # the candidates evaluate the path many times: through its fast evaluator when it has one
    path = exact.fast() if hasattr(exact, "fast") else exact
    full = _bounds(limits, wrist, 1.0, 1.0)
    rates, _ = refined_profile(path, point_u, full, wrist)
    total = float(np.trapezoid(np.linalg.norm(rates.omega_u, axis=1), rates.u))
    targets = _targets(total, limits, wrist)
    rates = _with_switches(path, rates, np.concatenate([t[2] for t in targets]), wrist)
    u = rates.u
    prepared_full = constraints(rates, full)
    optimum = time_optimal_profile(rates, full, prepared=prepared_full)

    def follow(bounds, prepared, start, tau):
        """The fastest of the τ-averaged laws, each slowed by its ρ, as the profile is lowered where the
        average breaks a limit (:data:`LOCAL` rounds): every round is a feasible law, and a lowering can cost
        more than the uniform slow-down it saves (a cap inside a ramp adds a plateau)."""
        profile, extra, best = start, None, None
        for round_ in range(LOCAL):
            law = TimeLaw.from_profile(profile, tau)
            spline = RetimedSpline(path, law, point_u)
            t = _check_times(law)
            if extra_u is not None and len(extra_u):
                t = np.sort(np.concatenate([t, law.inverse(extra_u)]), kind="stable")  # two sorted runs: merged
            ratio = _sampled_ratio(spline, t, limits, wrist)
            rho = float(ratio.max())
            if best is None or spline.duration * rho < best[0].duration:
                best = (spline.scaled(rho), rho)
            if not rho > 1.0 or round_ == LOCAL - 1:
                break  # nothing to lower (further rounds would give this same law), or no round left
            # a sample at t averages the bang-bang law over [t − τ, t]: lower it on that stretch of path
            over = ratio > 1.0
            lo, hi = law.bang_bang(t[over] - tau, 0)[0], law.bang_bang(t[over], 0)[0]
            # capped only where lowered: elsewhere the caps stay, and the new profile, solved under caps no
            # higher than before, stays below this one anyway (the passes then redo only what changed)
            factor = _lowering(u, lo, hi, ratio[over])
            lowered = np.where(factor < 1.0, profile.x * factor, np.inf)
            extra = lowered if extra is None else np.minimum(extra, lowered)
            profile = time_optimal_profile(rates, bounds, extra, prepared, previous=profile)
        return best

    tried = []
    for bounds, tau, _ in targets:
        prepared = prepared_full if bounds is full else constraints(rates, bounds)
        start = optimum if bounds is full else time_optimal_profile(rates, bounds, prepared=prepared)
        tried += [follow(bounds, prepared, start, f * tau) for f in WINDOWS]
    best, best_ratio = min(tried, key=lambda c: c[0].duration)
    best = RetimedSpline(exact, best.law, point_u)
    info = {"time_optimal": optimum.duration, "window": best.law.window * best.law.scale,
            "path_angle": total, "search_ratio": best_ratio, "grid_points": len(u)}
    return best, info
