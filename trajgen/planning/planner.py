r"""``plan``: waypoint orientations → a timed C² spline → samples at the control rate.

The flow is one way: quaternions (or rotations) → sign-aligned points on S³ → waypoint times (given, or
from limits by :mod:`trajgen.planning.timing`) → the spline (:mod:`trajgen.splines.hermite_spline` by default) →
samples q, ω, α at t_k = k / rate (→ wrist joints, when a wrist is given).
"""

from __future__ import annotations

import numpy as np

from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat
from trajgen.planning.timing import (
    Limits,
    densify,
    rest_to_rest,
    sample_ratios,
    time_waypoints,
    trapezoid_lower_bound,
)
from trajgen.splines.hermite_spline import spherical_spline, waypoint_knots
from trajgen.splines.orientation_spline import OrientationSpline, sample_times

METHODS = ("hermite5", "paper")
#: where plan_spline checks the limits when no control rate is given (Hz)
CHECK_RATE_HZ = 1000.0


def _boundary(q, omega, alpha):
    """Ambient tangent velocity and covariant acceleration on S³ from world-frame ω, α (None → None)."""
    if omega is None and alpha is None:
        return None, None
    w = np.zeros(3) if omega is None else np.asarray(omega, float)
    a = np.zeros(3) if alpha is None else np.asarray(alpha, float)
    if w.shape != (3,) or a.shape != (3,) or not (np.all(np.isfinite(w)) and np.all(np.isfinite(a))):
        raise InputError("boundary angular velocity and acceleration must be finite 3-vectors (rad/s, rad/s²)")
    qd, qdd = quat.derivatives_from_rates(q, w, a)
    return qd, qdd - np.dot(q, qdd) * q


def _dwell_holds(n, dwell):
    """Validated {waypoint index: seconds > 0} from ``dwell``."""
    holds = {}
    for i, d in (dwell or {}).items():
        if not isinstance(i, (int, np.integer)) or not 0 <= i < n:
            raise InputError(f"dwell names waypoint {i!r}, but the waypoints are numbered 0 to {n - 1}")
        d = float(d)
        if d < 0 or not np.isfinite(d):
            raise InputError(f"waypoint {i}: dwell must be a non-negative number of seconds, got {d}")
        if d > 0:
            holds[int(i)] = d
    return holds


#: untimed steps longer than this are split on the curve so the time law can cruise (see timing.densify)
MAX_STEP = np.radians(10.0)


def waypoint_times(q, limits, *, wrist=None, dwell=None):
    """Points and times for untimed waypoints from ``limits``; dwells (index → seconds) hold still.

    Between dwells the motion is a rest-to-rest piece, timed by :func:`trajgen.planning.timing.time_waypoints` after
    :func:`trajgen.planning.timing.densify`. Returns ``(points, times, info)``; ``info["waypoint_index"]`` gives the
    positions of the waypoints among the returned points (a held waypoint twice: arrival and departure).
    """
    holds = _dwell_holds(len(q), dwell)
    cuts = sorted(holds)
    starts, ends = [0, *cuts], [*cuts, len(q) - 1]
    max_step = max(MAX_STEP, float(quat.rotation_angle(q[:-1], q[1:]).sum()) / (3 * len(q)))
    pts, times, index = [], [], []
    info = {"pieces": []}
    offset, count, bound = 0.0, 0, 0.0
    for k, (lo, hi) in enumerate(zip(starts, ends, strict=True)):
        if k > 0:  # the piece starts again at the held waypoint, ``hold`` seconds later: a dwell
            offset += holds[lo]
        if hi > lo:
            dense, orig = densify(q[lo:hi + 1], max_step)
            t, piece_info = time_waypoints(dense, limits, wrist=wrist)
            info["pieces"].append(piece_info)
        else:
            dense, orig, t = q[lo:lo + 1], np.zeros(1, dtype=int), np.zeros(1)
        index.extend(count + np.asarray(orig, dtype=int))
        bound += trapezoid_lower_bound(float(quat.rotation_angle(q[lo:hi], q[lo + 1:hi + 1]).sum()), limits)
        pts.append(dense)
        times.append(offset + t)
        offset = float(times[-1][-1])
        count += len(dense)
    pts, times = np.concatenate(pts), np.concatenate(times)
    # the bound is for the waypoints' own rotation angles (the shortest path through them) plus the holds
    total_bound = bound + sum(holds.values())
    info["waypoint_index"] = [int(i) for i in index]
    info["duration_s"] = float(times[-1])
    info["lower_bound_s"] = float(total_bound)
    info["ratio_to_lower_bound"] = float(times[-1] / total_bound) if total_bound > 0 else float("nan")
    return pts, times, info


def plan(quats, times=None, *, rate, max_angular_velocity=None, max_angular_acceleration=None,
         wrist=None, method=None, scalar_first=True, normalize=False, dwell=None,
         start_velocity=None, start_acceleration=None, end_velocity=None, end_acceleration=None):
    """Plan a trajectory through orientation waypoints and sample it at ``rate`` Hz.

    Parameters
    ----------
    quats : (N, 4) quaternions (scalar-first unless ``scalar_first=False``), (N, 3, 3) rotation matrices, or
        a scipy ``Rotation``. Signs are aligned for the shortest rotation between neighbours
        (:func:`trajgen.geometry.quaternion.align_signs`).
    times : (N,) waypoint times in seconds (strictly increasing, ≥ 0; a repeated waypoint with a later time
        is a dwell), or None to time the motion from the limits.
    rate : control rate in Hz.
    max_angular_velocity, max_angular_acceleration : limits in rad/s and rad/s², required without times.
    wrist : a :class:`trajgen.robot.wrist.Wrist`; adds joint columns, and without times its joint speed and
        acceleration limits are respected too.
    method : "hermite5" (default, stable and C² in time) or "paper" (Luo & Wang's recursion).
    dwell : without times, {waypoint index: seconds} to hold still at those waypoints.
    start_velocity, ... : boundary ω and α (world frame) for timed waypoints; default rest to rest.

    Returns
    -------
    Trajectory with t (k / rate, from 0 through the last waypoint time), q, ω, α (world frame) and, with a
    wrist, joint angles, rates and accelerations. ``info`` has the waypoint times, duration and, for timed
    from limits, the trapezoid lower bound; ``spline`` is the continuous :class:`OrientationSpline`.
    """
    spline = plan_spline(quats, times, rate=rate, max_angular_velocity=max_angular_velocity,
                         max_angular_acceleration=max_angular_acceleration, wrist=wrist, method=method,
                         scalar_first=scalar_first, normalize=normalize, dwell=dwell,
                         start_velocity=start_velocity, start_acceleration=start_acceleration,
                         end_velocity=end_velocity, end_acceleration=end_acceleration)
    traj = spline.sample(rate)
    traj.info = dict(spline.info)
    if wrist is not None:
        from trajgen.robot.kinematics import annotate

        traj = annotate(traj, wrist)
    return traj


def plan_spline(quats, times=None, *, rate=None, max_angular_velocity=None, max_angular_acceleration=None,
                wrist=None, method=None, scalar_first=True, normalize=False, dwell=None,
                start_velocity=None, start_acceleration=None, end_velocity=None, end_acceleration=None):
    """The continuous :class:`~trajgen.splines.orientation_spline.OrientationSpline` that :func:`plan` samples.

    Same arguments as :func:`plan`; ``rate`` is optional here. Timed from limits, the limits are enforced on
    the samples at ``rate`` (default: checked at :data:`CHECK_RATE_HZ`), where a trajectory will be sampled.
    """
    if rate is not None and (not np.isfinite(rate) or rate <= 0):
        raise InputError(f"rate must be a positive number of Hz, got {rate}")
    method = method or "hermite5"
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}: use one of {', '.join(METHODS)}")
    q = quat.align_signs(quat.as_quaternions(quats, scalar_first=scalar_first, normalize=normalize))
    if len(q) < 2:
        raise InputError(f"need at least two waypoints, got {len(q)}")
    v0, a0 = _boundary(q[0], start_velocity, start_acceleration)
    v1, a1 = _boundary(q[-1], end_velocity, end_acceleration)
    velocity, acceleration = (v0, v1), (a0, a1)
    info = {"method": method}
    if rate is not None:
        info["rate_hz"] = float(rate)
    limits = None
    if times is None:
        if max_angular_velocity is None or max_angular_acceleration is None:
            raise InputError("waypoints have no times: give max_angular_velocity and max_angular_acceleration "
                             "(limits: {angular_velocity: ..., angular_acceleration: ...}) or a time for each")
        if any(x is not None for x in (*velocity, *acceleration)):
            raise InputError("boundary angular velocity/acceleration apply to timed waypoints; "
                             "a plan from limits goes from rest to rest")
        same = quat.rotation_angle(q[:-1], q[1:]) < 1e-9
        if same.any():
            i = int(np.argmax(same)) + 1
            raise InputError(f"waypoint {i} repeats waypoint {i - 1} with no time in between: remove it, "
                             "or hold there with dwell={%d: seconds}" % (i - 1))
        limits = Limits(float(max_angular_velocity), float(max_angular_acceleration))
        q, times, timing = waypoint_times(q, limits, wrist=wrist, dwell=dwell)
        velocity, acceleration = rest_to_rest(4).values()
    elif dwell:
        raise InputError("dwell is for untimed waypoints: with times, repeat the waypoint with a later time")
    spline = spherical_spline(q, times, velocity=velocity, acceleration=acceleration, method=method)
    knots = spline.knots[waypoint_knots(spline)]
    if limits is not None:
        spline = _enforce_on_samples(spline, q, limits, rate or CHECK_RATE_HZ, wrist, method)
        timing["duration_s"] = float(spline.knots[-1])
        bound = timing["lower_bound_s"]
        timing["ratio_to_lower_bound"] = float(spline.knots[-1] / bound) if bound > 0 else float("nan")
        info["timing"] = timing
        # the search may have added knots on the curve; report the waypoints' own times
        knots = spline.knots[waypoint_knots(spline)][timing["waypoint_index"]]
    info.update(waypoint_times=knots.tolist(), duration_s=float(spline.knots[-1]), spline_info=spline.info)
    return OrientationSpline(spline, info)


def _enforce_on_samples(spline, q, limits, rate, wrist, method, rounds=8):
    """Re-check the limits on the control-rate samples and slow the motion down where the search grid missed.

    The motion pieces are rest to rest, so stretching their durations by a common factor leaves each piece's
    curve unchanged and divides ω by the factor and α by its square; dwells keep their length.
    """
    knots = spline.knots[waypoint_knots(spline)]
    dwell = np.zeros(len(knots) - 1, dtype=bool)
    dwell[spline.info.get("dwells", [])] = True  # segment i holds when waypoints i and i+1 repeat
    h = np.diff(knots)
    for k in range(rounds):
        ratio = float(sample_ratios(spline, sample_times(spline.knots[-1], rate), limits, wrist).max())
        if ratio <= 1.0:
            return spline
        # the samples move along the stretched curve, so aim a little below the limit, more each round
        h = np.where(dwell, h, h * ratio * (1 + 1e-6 * 4**k))
        spline = spherical_spline(q, np.concatenate([[spline.knots[0]], spline.knots[0] + np.cumsum(h)]),
                                  method=method, **rest_to_rest(4))
    raise InputError(f"could not meet the limits on the {rate:g} Hz samples (still {ratio:.6f}× over "
                     "after rescaling); raise the limits or the rate")
