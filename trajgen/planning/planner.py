r"""``plan``: waypoint orientations → a timed C² spline → samples at the control rate.

The flow is one way: quaternions (or rotations) → sign-aligned points on S³ → waypoint times (given, or
from limits by :mod:`trajgen.planning.timing`) → the spline (:mod:`trajgen.splines.hermite_spline` by default) →
samples q, ω, α at t_k = k / rate (→ wrist joints, when a wrist is given). Timed from limits, the spline is a
geometric path with a C² time law (:class:`trajgen.planning.retimed.RetimedSpline`).
"""

from __future__ import annotations

import numpy as np

from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat
from trajgen.planning.retimed import MotionChain
from trajgen.planning.timing import (
    Limits,
    densify,
    limit_ratio,
    lower_bound,
    peak_rates,
    peaks,
    time_path,
    trajectory_peaks,
    trapezoid_lower_bound,
    violations,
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


def _untimed_pieces(q, limits, wrist, dwell, method):
    """Rest-to-rest retimed pieces between dwells, the holds (before, between, after) and the waypoints'
    positions among the knots of the chained motion (a held waypoint twice: arrival and departure).

    Each piece is timed by :func:`trajgen.planning.timing.time_path` on the points of
    :func:`trajgen.planning.timing.densify`.
    """
    n = len(q)
    holds = _dwell_holds(n, dwell)
    cuts = sorted(i for i in holds if 0 < i < n - 1)
    bounds = [0, *cuts, n - 1]
    pieces, infos, index = [], [], []
    count = 0
    if holds.get(0, 0) > 0:
        index.append(0)
        count = 1
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        dense, orig = densify(q[lo:hi + 1])
        piece, piece_info = time_path(dense, limits, wrist=wrist, method=method)
        piece_info["waypoints"] = [lo, hi]
        pieces.append(piece)
        infos.append(piece_info)
        index.extend(count + np.asarray(orig, dtype=int))
        count += len(dense)
    if holds.get(n - 1, 0) > 0:
        index.append(count)
    gaps = [holds.get(0, 0.0), *(holds[c] for c in cuts), holds.get(n - 1, 0.0)]
    return pieces, gaps, [int(i) for i in index], infos


def _chain(pieces, holds):
    """One piece as itself; otherwise the chain with its holds."""
    return pieces[0] if len(pieces) == 1 and not any(holds) else MotionChain(pieces, holds)


def plan(quats, times=None, *, rate, max_angular_velocity=None, max_angular_acceleration=None,
         max_angular_jerk=None, wrist=None, method=None, scalar_first=True, normalize=False, dwell=None,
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
    max_angular_velocity, max_angular_acceleration, max_angular_jerk : tool limits in rad/s, rad/s², rad/s³.
        Without times the first two are required and the motion is timed to respect all given limits (and
        the wrist's) on the samples at ``rate``. **With times the limits cannot change the motion**: they
        are checked on the samples, and every one exceeded is reported in ``info["limit_violations"]``
        ({name: {"peak", "limit"}}; ``trajgen plan`` prints a warning line). To have the limits respected,
        leave out ``times``.
    wrist : a :class:`trajgen.robot.wrist.Wrist`; adds joint columns; its joint speed, acceleration and jerk
        limits are respected without times and checked (reported like the tool limits) with times.
    method : "hermite5" (default, stable and C² in time) or "paper" (Luo & Wang's recursion).
    dwell : without times, {waypoint index: seconds} to hold still at those waypoints.
    start_velocity, ... : boundary ω and α (world frame) for timed waypoints; default rest to rest.

    Returns
    -------
    Trajectory with t (k / rate, from 0 through the last waypoint time), q, ω, α (world frame) and, with a
    wrist, joint angles and rates. ``info`` has the waypoint times, the duration, the peaks on the samples
    (``peak_angular_velocity``, ``peak_angular_acceleration``, ``peak_angular_jerk`` and with a wrist
    ``peak_joint_velocity/acceleration/jerk`` per joint) and, timed from limits, ``info["timing"]``: the
    bounds (trapezoid; double-S with a jerk limit) and the bang-bang optimum on the same path, with ratios;
    ``spline`` is the continuous :class:`OrientationSpline`.

    Examples
    --------
    >>> import numpy as np, trajgen
    >>> from scipy.spatial.transform import Rotation
    >>> waypoints = Rotation.from_rotvec([[0, 0, 0], [0, 0, np.pi / 2], [np.pi / 2, 0, 0]])
    >>> traj = trajgen.plan(waypoints, [0.0, 1.0, 2.0], rate=100)
    >>> traj.q.shape, float(traj.t[-1])
    ((201, 4), 2.0)
    >>> bool(np.abs(traj.omega[[0, -1]]).max() < 1e-12)  # rest to rest
    True

    Without times, the motion is timed from the limits, which hold on the samples:

    >>> fast = trajgen.plan(waypoints, rate=100, max_angular_velocity=1.0, max_angular_acceleration=4.0)
    >>> bool(fast.info["peak_angular_velocity"] <= 1.0 and fast.info["peak_angular_acceleration"] <= 4.0)
    True
    """
    spline, checked = _planned(
        quats, times, rate=rate, max_angular_velocity=max_angular_velocity,
        max_angular_acceleration=max_angular_acceleration, max_angular_jerk=max_angular_jerk, wrist=wrist,
        method=method, scalar_first=scalar_first, normalize=normalize, dwell=dwell, start_velocity=start_velocity,
        start_acceleration=start_acceleration, end_velocity=end_velocity, end_acceleration=end_acceleration)
    traj = spline.sample(rate)
    traj.info = dict(spline.info)
    if wrist is not None:
        from trajgen.robot.kinematics import annotate

        traj = annotate(traj, wrist)
    if checked is not None:
        # timed: the limits are checked on these very samples, not on a second evaluation of the spline
        _report_rates(spline.info, trajectory_peaks(traj), checked, wrist)
        traj.info.update(spline.info)
    return traj


def plan_spline(quats, times=None, *, rate=None, max_angular_velocity=None, max_angular_acceleration=None,
                max_angular_jerk=None, wrist=None, method=None, scalar_first=True, normalize=False, dwell=None,
                start_velocity=None, start_acceleration=None, end_velocity=None, end_acceleration=None):
    """The continuous :class:`~trajgen.splines.orientation_spline.OrientationSpline` that :func:`plan` samples.

    Same arguments as :func:`plan`; ``rate`` is optional here. The limits are enforced (without times) or
    checked (with times) on the samples at ``rate`` (default :data:`~trajgen.planning.planner.CHECK_RATE_HZ`), where a trajectory
    will be sampled; the peaks in ``info`` are those samples'.

    Examples
    --------
    >>> import numpy as np, trajgen
    >>> from scipy.spatial.transform import Rotation
    >>> waypoints = Rotation.from_rotvec([[0, 0, 0], [0, 0, np.pi / 2], [np.pi / 2, 0, 0]])
    >>> spline = trajgen.plan_spline(waypoints, [0.0, 1.0, 2.0])
    >>> bool(np.allclose(spline(1.0).as_rotvec(), [0, 0, np.pi / 2], atol=1e-12))  # the waypoint at its time
    True
    >>> bool(np.abs(spline(0.0, 1)).max() < 1e-12)  # ω (world frame) at the start: at rest
    True
    """
    spline, checked = _planned(
        quats, times, rate=rate, max_angular_velocity=max_angular_velocity,
        max_angular_acceleration=max_angular_acceleration, max_angular_jerk=max_angular_jerk, wrist=wrist,
        method=method, scalar_first=scalar_first, normalize=normalize, dwell=dwell, start_velocity=start_velocity,
        start_acceleration=start_acceleration, end_velocity=end_velocity, end_acceleration=end_acceleration)
    if checked is not None:
        # through the fitted evaluator the samples will use: the peaks are those of what is sampled, and the
        # exact recursion at every check sample would cost several times the whole plan
        t = sample_times(spline.duration, rate or CHECK_RATE_HZ)
        _report_rates(spline.info, peak_rates(spline.evaluator, t, wrist), checked, wrist)
    return spline


def _report_rates(info, rates, checked, wrist):
    """The peaks of the sampled rates into ``info``, and the limits given with times that they exceed."""
    over = violations(rates, checked, wrist)
    if over:
        info["limit_violations"] = over
    info.update(peaks(rates))


def _planned(quats, times, *, rate, max_angular_velocity, max_angular_acceleration, max_angular_jerk, wrist,
             method, scalar_first, normalize, dwell, start_velocity, start_acceleration, end_velocity,
             end_acceleration):
    """The spline of :func:`plan_spline` and, for timed waypoints, the limits still to check on its samples
    (None when timed from limits: those were enforced on the samples and their peaks are in ``info``)."""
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
    info = {"method": method}
    if rate is not None:
        info["rate"] = float(rate)
    check_rate = rate or CHECK_RATE_HZ
    given = {"max_angular_velocity": max_angular_velocity, "max_angular_acceleration": max_angular_acceleration,
             "max_angular_jerk": max_angular_jerk}
    info["limits"] = {k: float(v) for k, v in given.items() if v is not None}
    if times is None:
        if max_angular_velocity is None or max_angular_acceleration is None:
            raise InputError("waypoints have no times: give max_angular_velocity and max_angular_acceleration "
                             "(limits: {max_angular_velocity: ..., max_angular_acceleration: ...}) or a time for each")
        if any(x is not None for x in (v0, v1, a0, a1)):
            raise InputError("boundary angular velocity/acceleration apply to timed waypoints; "
                             "a plan from limits goes from rest to rest")
        same = quat.rotation_angle(q[:-1], q[1:]) < 1e-9
        if same.any():
            i = int(np.argmax(same)) + 1
            raise InputError(f"waypoint {i} repeats waypoint {i - 1} with no time in between: remove it, "
                             "or hold there with dwell={%d: seconds}" % (i - 1))
        limits = Limits(float(max_angular_velocity), float(max_angular_acceleration),
                        None if max_angular_jerk is None else float(max_angular_jerk))
        pieces, holds, index, piece_infos = _untimed_pieces(q, limits, wrist, dwell, method)
        spline, fast, rates = _enforce_on_samples(pieces, holds, limits, check_rate, wrist)
        info["timing"] = _timing_report(q, spline, holds, limits, piece_infos, index)
        info.update(peaks(rates))
        knots, checked = spline.knots[index], None
    else:
        if dwell:
            raise InputError("dwell is for untimed waypoints: with times, repeat the waypoint with a later time")
        checked = _checked_limits(given)
        spline = spherical_spline(q, times, velocity=(v0, v1), acceleration=(a0, a1), method=method)
        fast = None
        knots = spline.knots[waypoint_knots(spline)]  # the construction may insert knots between waypoints
    info.update(waypoint_times=knots.tolist(), duration=float(spline.knots[-1]), spline_info=spline.info)
    return OrientationSpline(spline, info, fast=fast), checked


def _checked_limits(given):
    """The limits given with times, validated (positive and finite) before they are checked."""
    for name, value in given.items():
        if value is not None and (not np.isfinite(value) or value <= 0):
            raise InputError(f"{name} must be a positive number (rad/s, rad/s² or rad/s³), got {value}")
    return given


def _timing_report(q, spline, holds, limits, piece_infos, index):
    """Duration against the bounds for the waypoints' own rotation angles (plus the holds) and the optimum."""
    angles = quat.rotation_angle(q[:-1], q[1:])
    held = float(sum(holds))
    # each rest-to-rest piece is bounded by its own total angle
    bounds_trap, bounds_ds = [], []
    for info in piece_infos:
        lo, hi = info["waypoints"]
        total = float(angles[lo:hi].sum())
        bounds_trap.append(trapezoid_lower_bound(total, limits))
        bounds_ds.append(lower_bound(total, limits))
    duration = float(spline.knots[-1])
    trap = sum(bounds_trap) + held
    report = {"duration": duration, "lower_bound": trap, "ratio_to_lower_bound": duration / trap,
              "time_optimal": sum(i["time_optimal"] for i in piece_infos) + held,
              "total_angle": float(angles.sum()), "waypoint_index": index,
              "pieces": piece_infos}
    report["ratio_to_time_optimal"] = duration / report["time_optimal"]
    if limits.max_angular_jerk is not None:
        ds = sum(bounds_ds) + held
        report.update(double_s_bound=ds, ratio_to_double_s=duration / ds)
    return report


def _enforce_on_samples(pieces, holds, limits, rate, wrist, rounds=8):
    """Re-check the limits on the control-rate samples and slow down the pieces where the search grid missed.

    Each piece is rest to rest, so slowing its time law by a factor k keeps its path and divides ω, α and
    the jerk by k, k² and k³; holds keep their length. Returns the motion, its fitted fast form (what the
    samples are taken through) and the peaks of its sampled rates (:func:`~trajgen.planning.timing.peak_rates`).
    """
    for k in range(rounds):
        motion = _chain(pieces, holds)
        t = sample_times(motion.knots[-1], rate)
        # the samples are taken through the fast evaluator, as OrientationSpline.sample takes them
        fast = motion.fast()
        over = np.zeros(len(pieces))

        def most_over(tc, rates, motion=motion, over=over):
            """Per piece, the largest limit ratio of its samples (in chunks: memory stays bounded)."""
            which = motion.piece_of(tc) if isinstance(motion, MotionChain) else np.zeros(len(tc), dtype=int)
            np.maximum.at(over, which, limit_ratio(rates, limits, wrist))

        rates = peak_rates(fast, t, wrist, each=most_over)
        if over.max() <= 1.0:
            return motion, fast, rates
        # the samples move along the stretched law, so aim a little below the limit, more each round
        pieces = [p.scaled(r * (1 + 1e-6 * 4**k)) if r > 1.0 else p for p, r in zip(pieces, over, strict=True)]
    raise InputError(f"could not meet the limits on the {rate:g} Hz samples (still {over.max():.6f}× over "
                     "after rescaling); raise the limits or the rate")
