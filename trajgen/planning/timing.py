r"""Waypoint times from limits: the fastest rest-to-rest timing we find that keeps the limits everywhere.

Limits are data (:class:`Limits`): the world-frame angular speed |ω| ≤ ω_max and acceleration
|α| ≤ α_max, and, when a wrist is given, each joint's speed and acceleration.

Method (our own code; a path-parametrisation solver such as toppra would return a time law with
bang-bang, discontinuous acceleration, while we want the curve to stay exactly C² in time):
the path is the C² quintic spline through the waypoints, and only the segment durations h_i are free.
Under a uniform time scaling t ↦ k t the geometric curve is unchanged while ω scales by 1/k and α by
1/k², so the limit ratio of a segment,

.. math::  ρ_i = \max_{t ∈ \text{seg } i} \max\Bigl(\frac{|ω|}{ω_{max}}, \sqrt{\frac{|α|}{α_{max}}},
            \frac{|\dot θ_j|}{\dot θ_{j,max}}, \sqrt{\frac{|\ddot θ_j|}{\ddot θ_{j,max}}}\Bigr),

is exactly the factor by which the whole motion would have to be slowed for that segment to just touch its
limit. Starting from chord-length durations, each h_i is multiplied by ρ_i (damped) so that every
segment approaches its own limit; after each round the whole timing is scaled by max ρ, which makes it
feasible exactly, and the shortest feasible timing is kept. The limit ratios are evaluated on a dense grid
in every segment; :func:`trajgen.planning.planner.plan` re-checks them on the final control-rate samples.

The duration is reported against the trapezoid lower bound for the same total rotation angle Φ (a
rest-to-rest motion along a geodesic with bang-coast-bang speed):
T* = Φ/ω_max + ω_max/α_max if Φ ≥ ω_max²/α_max, else 2√(Φ/α_max). A curved path cannot reach it.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat

#: grid points per segment where the limits are checked while searching
GRID = 12
ROUNDS = 16


@dataclasses.dataclass(frozen=True)
class Limits:
    """Kinematic limits of a timed orientation trajectory (rad/s, rad/s²)."""

    max_angular_velocity: float
    max_angular_acceleration: float

    def __post_init__(self):
        for name in ("max_angular_velocity", "max_angular_acceleration"):
            value = getattr(self, name)
            if value is None or not np.isfinite(value) or value <= 0:
                raise InputError(f"{name} must be a positive number (rad/s or rad/s²), got {value}")


def rest_to_rest(dim):
    """Boundary data for a spline that starts and ends at rest, imposed through the whole spline.

    Given as data (zeros) rather than left free, the ambient quintic spline is clamped at both ends, so
    the acceleration builds up over several segments: peak jerk of the demo motion 143 rad/s³ instead of
    358 with rest imposed at the end knots only (4 % longer). A plan from limits designs its own time law
    from rest, so this is the natural spline for it; with given times the end knots alone are set to rest
    (see :func:`trajgen.splines.hermite_spline.knot_derivatives`), so the interior follows the data.
    """
    zero = np.zeros(dim)
    return {"velocity": (zero, zero), "acceleration": (zero, zero)}


def trapezoid_lower_bound(total_angle, limits: Limits) -> float:
    """Duration of the fastest rest-to-rest motion through ``total_angle`` rad under the limits."""
    w, a = limits.max_angular_velocity, limits.max_angular_acceleration
    if total_angle >= w * w / a:
        return total_angle / w + w / a
    return 2.0 * np.sqrt(total_angle / a)


def _grid(knots, per_segment):
    frac = np.linspace(0.0, 1.0, per_segment + 1)
    h = np.diff(knots)
    return (knots[:-1, None] + h[:, None] * frac[None, :]).ravel(), np.repeat(np.arange(len(h)), per_segment + 1)


def sample_ratios(spline, t, limits: Limits, wrist=None):
    """The limit ratio at each time t: max(|ω|/ω_max, √(|α|/α_max)) and, with a wrist, the joints' too."""
    q, qd, qdd = spline.derivatives(t, 2)
    omega, alpha = quat.angular_velocity(q, qd), quat.angular_acceleration(q, qdd)
    ratio = np.maximum(np.linalg.norm(omega, axis=1) / limits.max_angular_velocity,
                       np.sqrt(np.linalg.norm(alpha, axis=1) / limits.max_angular_acceleration))
    if wrist is not None:
        from trajgen.robot.kinematics import inverse_kinematics, joint_rates

        jv, ja = joint_rates(wrist, inverse_kinematics(wrist, q), omega, alpha)
        ratio = np.maximum(ratio, np.max(np.abs(jv) / np.asarray(wrist.max_joint_velocity, float), axis=1))
        ratio = np.maximum(ratio, np.sqrt(np.max(np.abs(ja) / np.asarray(wrist.max_joint_acceleration, float), axis=1)))
    return ratio


def limit_ratios(spline, limits: Limits, wrist=None, per_segment=GRID):
    """ρ_i of every segment (see the module docstring) on a grid of ``per_segment`` + 1 points each."""
    from trajgen.splines.hermite_spline import waypoint_knots

    t, seg = _grid(spline.knots, per_segment)
    way = waypoint_knots(spline)
    out = np.zeros(len(way) - 1)
    # per waypoint segment: the knots the construction inserted belong to the segment they split
    np.maximum.at(out, np.searchsorted(way, seg, side="right") - 1, sample_ratios(spline, t, limits, wrist))
    return out


def profile_durations(q, angles, limits: Limits, headroom=0.8):
    """First guess of the segment durations from a speed profile along the rotation angle.

    Knot speeds are capped by ω_max and by the curvature κ of the chord-length spline through the points
    (the normal part of α is v²κ ≤ α_max), then limited by a forward and a backward pass
    v_{i+1}² ≤ v_i² + 2 a Δs with a = ``headroom`` · α_max (rest at both ends), as for a point mass on the
    path; h_i = 2Δs_i / (v_i + v_{i+1}).
    """
    from trajgen.splines.hermite_spline import spherical_spline, waypoint_knots

    w, a = limits.max_angular_velocity, limits.max_angular_acceleration
    n = len(q)
    cap = np.full(n, w)
    if n > 2:
        spline = spherical_spline(q, None)
        x, xd, xdd = spline.derivatives(spline.knots[waypoint_knots(spline)], 2)
        om, al = quat.angular_velocity(x, xd), quat.angular_acceleration(x, xdd)
        speed = np.linalg.norm(om, axis=1)
        kappa = np.linalg.norm(np.cross(om, al), axis=1) / np.maximum(speed, 1e-12) ** 3
        cap = np.minimum(cap, np.sqrt(headroom * a / np.maximum(kappa, 1e-12)))
    v = cap.copy()
    v[0] = v[-1] = 0.0
    acc = headroom * a
    for i in range(n - 1):
        v[i + 1] = min(v[i + 1], np.sqrt(v[i] ** 2 + 2 * acc * angles[i]))
    for i in range(n - 2, -1, -1):
        v[i] = min(v[i], np.sqrt(v[i + 1] ** 2 + 2 * acc * angles[i]))
    mean = 0.5 * (v[:-1] + v[1:])
    h = np.where(mean > 0, angles / np.maximum(mean, 1e-300), 2 * np.sqrt(angles / acc))
    return np.maximum(h, 1e-9 * max(h.max(), 1e-9))


def densify(q, max_step):
    """Insert points on the chord-length spline so that no step is longer than ``max_step`` (rad of rotation).

    A rest-to-rest quintic segment reaches only 1/1.875 of its peak speed on average, so a long segment
    between two waypoints cannot cruise at the speed limit; extra knots on the same curve let the time law
    accelerate, cruise and brake. Returns the points and the indices of the original waypoints among them.
    """
    from trajgen.splines.hermite_spline import spherical_spline, waypoint_knots

    q = np.asarray(q, float)
    angles = quat.rotation_angle(q[:-1], q[1:])
    pieces = np.maximum(1, np.ceil(angles / max_step - 1e-9).astype(int))
    original = np.concatenate([[0], np.cumsum(pieces)])
    if np.all(pieces == 1):
        return q, original
    spline = spherical_spline(q, None)
    frac = np.concatenate([np.arange(k) / k for k in pieces])
    seg = np.repeat(np.arange(len(pieces)), pieces)
    knots = spline.knots[waypoint_knots(spline)]
    u = knots[seg] + frac * np.diff(knots)[seg]
    dense = np.vstack([spline.evaluate(u), q[-1:]])
    dense[original] = q  # the waypoints themselves, exactly
    return dense, original


def time_waypoints(quats, limits: Limits, *, wrist=None, build=None):
    """Times (N,) from 0 for aligned quaternions ``quats`` (N, 4), rest to rest, within ``limits``.

    ``build(times)`` makes the spline for candidate times (default: the rest-to-rest quintic spline).
    Returns ``(times, info)`` with the duration, the trapezoid lower bound and the rounds used.
    """
    from trajgen.splines.hermite_spline import spherical_spline

    q = np.asarray(quats, float)
    if build is None:
        def build(times):
            return spherical_spline(q, times, **rest_to_rest(q.shape[1]))

    angles = quat.rotation_angle(q[:-1], q[1:])
    total = float(angles.sum())
    h = profile_durations(q, angles, limits)
    best = None
    for _ in range(ROUNDS):
        times = np.concatenate([[0.0], np.cumsum(h)])
        rho = limit_ratios(build(times), limits, wrist)
        scale = float(rho.max())
        feasible = h * scale
        if best is None or feasible.sum() < best.sum():
            best = feasible.copy()
        # each segment towards its own limit, damped so neighbours settle together
        h = h * np.clip(rho, 0.25, 4.0) ** 0.7
    times = np.concatenate([[0.0], np.cumsum(best)])
    # the search evaluated a grid; the kept timing is feasible on it by construction (scaled by max ρ)
    bound = trapezoid_lower_bound(total, limits)
    info = {"duration_s": float(times[-1]), "lower_bound_s": float(bound),
            "ratio_to_lower_bound": float(times[-1] / bound) if bound > 0 else float("nan"),
            "total_angle_rad": total}
    return times, info
